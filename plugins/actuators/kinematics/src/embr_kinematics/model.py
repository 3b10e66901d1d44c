"""A kinematic chain prepared for solving: its joints, their EMBR-convention frames, DOFs and limits,
and batched forward kinematics along the path from the skeleton's root.

Degrees of freedom are rotations about the joint's EMBR-convention axes (see the character's
``embr_frames``), relative to the character's rest pose, composed X, then Z, then Y (the original
engine's order: twist last). A joint's local rotation is

    L = L_rest · C · Rx(x) · Rz(z) · Ry(y) · C⁻¹

so the angles (x, z, y) = (0, 0, 0) are the rest pose and the configured limits box them in.
Everything works on rotation matrices with a leading batch dimension (B, …).
"""

from __future__ import annotations

import numpy as np

from embr_kernel.core import quaternion
from embr_kernel.core.character import Character, KinematicChain

# DOF order inside the composition, as (axis index into X, Y, Z): X, then Z, then Y.
ORDER = (0, 2, 1)
ALL = slice(None)  # every joint of the chain at once


def axis_rotation(axis: int, angle: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) about coordinate ``axis`` by ``angle`` radians."""
    c, s = np.cos(angle), np.sin(angle)
    m = np.zeros(np.shape(angle) + (3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    m[..., axis, axis] = 1.0
    m[..., i, i] = c
    m[..., j, j] = c
    m[..., i, j] = -s
    m[..., j, i] = s
    return m


def dof_matrix(angles: np.ndarray, trig: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """Rx(x) · Rz(z) · Ry(y) for angles (..., 3) given as (x, y, z), written out; ``trig``: their
    (cos, sin) where the caller has them already."""
    c, s = (np.cos(angles), np.sin(angles)) if trig is None else trig
    cx, cy, cz, sx, sy, sz = c[..., 0], c[..., 1], c[..., 2], s[..., 0], s[..., 1], s[..., 2]
    czcy, czsy = cz * cy, cz * sy
    m = np.empty(np.shape(angles)[:-1] + (3, 3))
    m[..., 0, 0], m[..., 0, 1], m[..., 0, 2] = czcy, -sz, czsy
    m[..., 1, 0], m[..., 1, 1], m[..., 1, 2] = cx * sz * cy + sx * sy, cx * cz, cx * sz * sy - sx * cy
    m[..., 2, 0], m[..., 2, 1], m[..., 2, 2] = sx * sz * cy - cx * sy, sx * cz, sx * sz * sy + cx * cy
    return m


def dof_axes(trig: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """(..., 3, 3) whose columns are the X, Y and Z DOF axes in the joint's unturned frame: X
    itself, Y after Rx · Rz, Z after Rx (the Jacobian's axes: each turns those after it)."""
    c, s = trig
    cx, cz, sx, sz = c[..., 0], c[..., 2], s[..., 0], s[..., 2]
    m = np.zeros(np.shape(c)[:-1] + (3, 3))
    m[..., 0, 0] = 1.0
    m[..., 0, 1], m[..., 1, 1], m[..., 2, 1] = -sz, cx * cz, sx * cz
    m[..., 1, 2], m[..., 2, 2] = -sx, cx
    return m


def dof_angles(m: np.ndarray) -> np.ndarray:
    """(x, y, z) with Rx(x) · Rz(z) · Ry(y) = m (..., 3, 3)."""
    z = np.arcsin(np.clip(-m[..., 0, 1], -1.0, 1.0))
    x = np.arctan2(m[..., 2, 1], m[..., 1, 1])
    y = np.arctan2(m[..., 0, 2], m[..., 0, 0])
    return np.stack([x, y, z], axis=-1)


_LEVI_CIVITA = np.zeros((3, 3, 3))
_LEVI_CIVITA[0, 1, 2] = _LEVI_CIVITA[1, 2, 0] = _LEVI_CIVITA[2, 0, 1] = 1.0
_LEVI_CIVITA[0, 2, 1] = _LEVI_CIVITA[2, 1, 0] = _LEVI_CIVITA[1, 0, 2] = -1.0
_CROSS = _LEVI_CIVITA.reshape(3, 9).T


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b over the last axis as one matmul of the outer product (numpy's cross costs more in
    set-up than in work at these sizes)."""
    a, b = np.broadcast_arrays(a, b)
    return (a[..., :, None] * b[..., None, :]).reshape(a.shape[:-1] + (9,)) @ _CROSS


def normalised(v: np.ndarray, fallback: np.ndarray | None = None) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    if fallback is None:
        fallback = np.zeros_like(v)
        fallback[..., 0] = 1.0
    return np.where(n > 1e-9, v / np.where(n > 1e-9, n, 1.0), fallback)


def frame_from(primary: np.ndarray, secondary: np.ndarray) -> np.ndarray:
    """An orthonormal frame (columns) whose first axis is ``primary`` and whose second lies in the
    plane of ``primary`` and ``secondary`` (falls back to any perpendicular if they are parallel)."""
    a = normalised(primary)
    b = secondary - np.sum(secondary * a, axis=-1, keepdims=True) * a
    helper = np.where(np.abs(a[..., :1]) < 0.9, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    b = normalised(b, normalised(cross(a, helper)))
    return np.stack([a, b, cross(a, b)], axis=-1)


class ChainModel:
    """One kinematic chain of a character, with the path from the skeleton's root to its end."""

    def __init__(self, character: Character, chain: KinematicChain):
        skeleton = character.skeleton
        self.character, self.chain = character, chain
        self.joints = np.array(chain.joints)
        top = chain.joints[0]
        self.ancestors = (
            np.array(skeleton.chain(int(np.flatnonzero(skeleton.parents < 0)[0]), top)[:-1])
            if skeleton.parents[top] >= 0
            else np.array([], dtype=int)
        )
        self.path = np.concatenate([self.ancestors, self.joints]).astype(int)  # root … end effector
        self.parents_in_path = np.array([-1] + list(range(len(self.path) - 1)))
        rest = character.rest_pose()
        self.rest_local = quaternion.to_matrix(rest.rotation[self.path])  # (P, 3, 3)
        self.translation = rest.translation[self.path]  # (P, 3)
        self.frames = quaternion.to_matrix(np.array([character.embr_frame(j) for j in self.path]))  # C
        self.frames_t = np.swapaxes(self.frames, -1, -2)
        self.rest_frames = self.rest_local @ self.frames  # L_rest · C: a DOF frame before its turn
        self.limits = chain.limits
        self.free = chain.limits.free  # (n, 3) over the chain's joints
        self.lower, self.upper, self.gain = chain.limits.lower, chain.limits.upper, chain.limits.gain
        self.low, self.high = np.where(self.free, self.lower, 0.0), np.where(self.free, self.upper, 0.0)  # locked: 0
        self.offset = len(self.ancestors)  # index of the chain's first joint in the path

    def index(self, joint: int) -> int:
        """Position of skeleton joint ``joint`` in the path."""
        where = np.flatnonzero(self.path == joint)
        if not len(where):
            raise ValueError(f"joint {self.character.skeleton.joint_names[joint]} is not on the chain's path")
        return int(where[0])

    # -- local rotations <-> DOF angles -------------------------------------------------------------
    # ``k`` is the joint's index in the chain, or ``ALL`` for every chain joint at once (B, n, …).
    def _at(self, k: int | slice) -> int | slice:
        return slice(self.offset, None) if isinstance(k, slice) else self.offset + k

    def local_from_angles(self, k: int | slice, angles: np.ndarray, trig=None) -> np.ndarray:
        """Local rotation matrices (B, [n,] 3, 3) of chain joint(s) k for DOF angles (B, [n,] 3)."""
        p = self._at(k)
        return self.rest_frames[p] @ dof_matrix(angles, trig) @ self.frames_t[p]

    def angles_from_local(self, k: int | slice, local: np.ndarray) -> np.ndarray:
        """DOF angles (B, [n,] 3) of local rotations: of the two Euler solutions, the one the limits
        (and locked axes) fit best."""
        p = self._at(k)
        c = self.frames[p]
        first = dof_angles(np.swapaxes(self.rest_frames[p], -1, -2) @ local @ c)
        if not np.any(self.violation(k, first) > 1e-9):
            return first
        second = first + np.array([np.pi, np.pi, 0.0])
        second[..., 2] = np.pi - first[..., 2]
        second = (second + np.pi) % (2 * np.pi) - np.pi
        return np.where((self.violation(k, second) < self.violation(k, first) - 1e-9)[..., None], second, first)

    def violation(self, k: int | slice, angles: np.ndarray) -> np.ndarray:
        """How far (radians, summed) angles lie outside the joint's limits (locked: outside 0)."""
        return np.sum(np.maximum(self.low[k] - angles, 0) + np.maximum(angles - self.high[k], 0), axis=-1)

    def clamp(self, k: int | slice, angles: np.ndarray) -> np.ndarray:
        """Angles inside the joint's limits; locked DOFs at 0 (the rest pose)."""
        return np.clip(angles, self.low[k], self.high[k])

    # -- forward kinematics along the path ----------------------------------------------------------
    def world(
        self,
        local: np.ndarray,
        translation: np.ndarray | None = None,
        prefix: tuple[np.ndarray, np.ndarray] | None = None,
        start: int = 1,
    ) -> tuple[np.ndarray, np.ndarray]:
        """World rotations (B, P, 3, 3) and positions (B, P, 3) along the path from local
        rotation matrices (B, P, 3, 3). ``prefix``: a previous result whose entries before
        ``start`` still hold (the joints above the ones that changed)."""
        batch = local.shape[0]
        translation = self.translation if translation is None else translation
        if prefix is None:
            rotation = np.empty_like(local)
            position = np.empty((batch, len(self.path), 3))
            rotation[:, 0] = local[:, 0]
            position[:, 0] = translation[..., 0, :]
            start = 1
        else:
            rotation, position = prefix[0].copy(), prefix[1].copy()
        start = max(start, 1)
        for p in range(start, len(self.path)):
            rotation[:, p] = rotation[:, p - 1] @ local[:, p]
        # each bone's offset turned by its parent's world rotation, summed down the path
        steps = (rotation[:, start - 1 : -1] @ translation[..., start:, :, None])[..., 0]
        position[:, start:] = position[:, start - 1 : start] + np.cumsum(steps, axis=1)
        return rotation, position

    def path_locals(self, rotation: np.ndarray) -> np.ndarray:
        """(B, P, 3, 3) local rotation matrices of the path, from full local quaternions (B, J, 4)."""
        return quaternion.to_matrix(rotation[:, self.path])

    def embr_world(self, world_rotation: np.ndarray, p: int) -> np.ndarray:
        """World EMBR-convention frames (B, 3, 3) of path joint ``p``: R_world · C."""
        return world_rotation[:, p] @ self.frames[p]
