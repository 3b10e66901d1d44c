"""Vectorised quaternion helpers (x, y, z, w; see :mod:`embr_kernel.conventions`).

Every function works on arrays of shape ``(..., 4)`` at once; none loops over
joints in Python.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation


def normalize(q: np.ndarray) -> np.ndarray:
    """Unit quaternions; a zero quaternion becomes the identity."""
    q = np.asarray(q, dtype=float)
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    identity = np.zeros_like(q)
    identity[..., 3] = 1.0
    return np.divide(q, norm, out=identity, where=norm > 1e-12)


def align(reference: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``q`` with each sign flipped onto the hemisphere of ``reference``
    (so that blends take the shortest path)."""
    dot = np.sum(reference * q, axis=-1, keepdims=True)
    return np.where(dot < 0.0, -q, q)


def slerp(a: np.ndarray, b: np.ndarray, t: float | np.ndarray) -> np.ndarray:
    """Spherical linear interpolation from ``a`` (t = 0) to ``b`` (t = 1),
    along the shorter arc. ``t`` is a scalar or broadcasts against ``a[..., :1]``."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    t = np.asarray(t, dtype=float)
    if t.ndim:
        t = t[..., None]
    b = align(a, b)
    cos = np.clip(np.sum(a * b, axis=-1, keepdims=True), -1.0, 1.0)
    angle = np.arccos(cos)
    sin = np.sin(angle)
    close = sin < 1e-6  # nearly equal: linear interpolation is exact enough
    safe = np.where(close, 1.0, sin)
    wa = np.where(close, 1.0 - t, np.sin((1.0 - t) * angle) / safe)
    wb = np.where(close, t, np.sin(t * angle) / safe)
    return normalize(wa * a + wb * b)


def multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a · b`` (apply ``b`` first, then ``a``)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack([
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ], axis=-1)


def conjugate(q: np.ndarray) -> np.ndarray:
    """The inverse of a unit quaternion."""
    q = np.array(q, dtype=float)
    q[..., :3] *= -1.0
    return q


def rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Vectors ``v`` (..., 3) rotated by unit quaternions ``q`` (..., 4)."""
    q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
    axis, w = q[..., :3], q[..., 3:]
    t = 2.0 * np.cross(axis, v)
    return v + w * t + np.cross(axis, t)


def between(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The shortest rotation taking direction ``u`` onto direction ``v``."""
    u = np.asarray(u, dtype=float) / np.linalg.norm(u, axis=-1, keepdims=True)
    v = np.asarray(v, dtype=float) / np.linalg.norm(v, axis=-1, keepdims=True)
    w = 1.0 + np.sum(u * v, axis=-1, keepdims=True)
    axis = np.cross(u, v)
    opposite = w[..., 0] < 1e-9
    if np.any(opposite):  # 180°: any axis perpendicular to u
        helper = np.where(np.abs(u[..., :1]) < 0.9, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
        axis = np.where(opposite[..., None], np.cross(u, helper), axis)
    return normalize(np.concatenate([axis, w], axis=-1))


def from_matrix(m: np.ndarray) -> np.ndarray:
    """Unit quaternions from rotation matrices (..., 3, 3): each component's
    magnitude from the diagonal, its sign from the off-diagonal (branchless)."""
    m = np.asarray(m, dtype=float)
    m00, m11, m22 = m[..., 0, 0], m[..., 1, 1], m[..., 2, 2]
    q = np.empty(m.shape[:-2] + (4,))
    q[..., 0] = np.copysign(np.sqrt(np.maximum(0.0, 1.0 + m00 - m11 - m22)), m[..., 2, 1] - m[..., 1, 2])
    q[..., 1] = np.copysign(np.sqrt(np.maximum(0.0, 1.0 - m00 + m11 - m22)), m[..., 0, 2] - m[..., 2, 0])
    q[..., 2] = np.copysign(np.sqrt(np.maximum(0.0, 1.0 - m00 - m11 + m22)), m[..., 1, 0] - m[..., 0, 1])
    q[..., 3] = np.sqrt(np.maximum(0.0, 1.0 + m00 + m11 + m22))
    return normalize(q)


def to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of unit quaternions (..., 4)."""
    q = np.asarray(q, dtype=float)
    o = 2.0 * q[..., :, None] * q[..., None, :]  # o[i, j] = 2 q_i q_j
    m = np.empty(q.shape[:-1] + (3, 3))
    m[..., 0, 0] = 1.0 - o[..., 1, 1] - o[..., 2, 2]
    m[..., 1, 1] = 1.0 - o[..., 0, 0] - o[..., 2, 2]
    m[..., 2, 2] = 1.0 - o[..., 0, 0] - o[..., 1, 1]
    m[..., 0, 1] = o[..., 0, 1] - o[..., 2, 3]
    m[..., 1, 0] = o[..., 0, 1] + o[..., 2, 3]
    m[..., 0, 2] = o[..., 0, 2] + o[..., 1, 3]
    m[..., 2, 0] = o[..., 0, 2] - o[..., 1, 3]
    m[..., 1, 2] = o[..., 1, 2] - o[..., 0, 3]
    m[..., 2, 1] = o[..., 1, 2] + o[..., 0, 3]
    return m


def from_euler(order: str, angles: np.ndarray, degrees: bool = True) -> np.ndarray:
    """Quaternions from Euler angles (..., len(order)); ``order`` as scipy: upper
    case = intrinsic (BVH's channel order, e.g. ``"ZXY"``), lower case = extrinsic."""
    angles = np.asarray(angles, dtype=float)
    return Rotation.from_euler(order, angles.reshape(-1, len(order)), degrees=degrees).as_quat().reshape(
        angles.shape[:-1] + (4,))
