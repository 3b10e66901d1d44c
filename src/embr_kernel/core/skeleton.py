"""Skeletons and forward kinematics, vectorised over joints (and frames).

Joints are stored parents-first (``parents[i] < i``, ``-1`` for a root).
Forward kinematics composes 4×4 transforms by pointer jumping: each step
multiplies every joint's partial product by its current ancestor's and then
points past it, so a skeleton of depth D takes ⌈log₂(D+1)⌉ vectorised steps
(5 for the 17 levels of the default character) instead of D, and never a
Python loop over joints. Positions are in agent space (:mod:`embr_kernel.core.conventions`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import attrs
import numpy as np

from embr_kernel.core import kernels, quaternion
from embr_kernel.core.errors import UnknownNameError
from embr_kernel.core.names import name_tuple

_CHUNK = 32  # frames per forward-kinematics step on long tracks


def _jumps(parents: np.ndarray) -> tuple[np.ndarray, ...]:
    """The ancestor pointers of each pointer-jumping step; index J is an identity sentinel."""
    count = len(parents)
    pointer = np.where(parents < 0, count, parents)
    pointer = np.append(pointer, count)
    jumps = []
    while np.any(pointer[:count] != count):
        jumps.append(pointer)
        pointer = pointer[pointer]
    return tuple(jumps)


def _levels(parents: np.ndarray) -> tuple[np.ndarray, ...]:
    depth = np.zeros(len(parents), dtype=int)
    for i, p in enumerate(parents):  # once per skeleton, not per frame
        depth[i] = depth[p] + 1 if p >= 0 else 0
    return tuple(np.flatnonzero(depth == d) for d in range(depth.max(initial=-1) + 1))


@attrs.frozen(eq=False)
class Skeleton:
    joint_names: tuple[str, ...] = attrs.field(converter=name_tuple)
    parents: np.ndarray = attrs.field(converter=lambda p: np.asarray(p, dtype=np.intp))
    #: Rest (bind) local rotations (J, 4) and translations (J, 3).
    rest_rotation: np.ndarray = attrs.field(converter=lambda a: np.asarray(a, dtype=float))
    rest_translation: np.ndarray = attrs.field(converter=lambda a: np.asarray(a, dtype=float))
    levels: tuple[np.ndarray, ...] = attrs.field(init=False, repr=False)
    _jumps: tuple[np.ndarray, ...] = attrs.field(init=False, repr=False)
    _index: dict[str, int] = attrs.field(init=False, repr=False)

    def __attrs_post_init__(self) -> None:
        count = len(self.joint_names)
        if len(set(self.joint_names)) != count:
            raise ValueError("a skeleton's joint names must be unique")
        if self.parents.shape != (count,) or np.any(self.parents >= np.arange(count)) or np.any(self.parents < -1):
            raise ValueError("joints must be listed parents first (parents[i] < i, -1 for a root)")
        if self.rest_rotation.shape != (count, 4) or self.rest_translation.shape != (count, 3):
            raise ValueError(f"rest pose arrays must be ({count}, 4) and ({count}, 3)")
        object.__setattr__(self, "levels", _levels(self.parents))
        object.__setattr__(self, "_jumps", _jumps(self.parents))
        object.__setattr__(self, "_index", {n: i for i, n in enumerate(self.joint_names)})

    def __len__(self) -> int:
        return len(self.joint_names)

    def index(self, name: str) -> int:
        try:
            return self._index[name]
        except KeyError:
            raise UnknownNameError("joint", name, self.joint_names) from None

    def indices(self, names: Iterable[str]) -> np.ndarray:
        return np.array([self.index(n) for n in names], dtype=np.intp)

    def world_matrices(self, rotation: np.ndarray, translation: np.ndarray | None = None) -> np.ndarray:
        """World (agent-space) 4×4 transforms (..., J, 4, 4) from local rotations
        (..., J, 4) and translations (..., J, 3) (default: rest)."""
        rotation = np.asarray(rotation, dtype=float)
        if translation is None:
            translation = self.rest_translation
        batch = rotation.shape[:-2]
        if len(batch) == 1 and batch[0] > _CHUNK:  # long tracks: chunks that stay in cache
            translation = np.broadcast_to(translation, rotation.shape[:-1] + (3,))
            return np.concatenate(
                [
                    self.world_matrices(rotation[i : i + _CHUNK], translation[i : i + _CHUNK])
                    for i in range(0, batch[0], _CHUNK)
                ]
            )
        count = len(self.joint_names)
        transform = np.zeros(batch + (count + 1, 4, 4))
        transform[..., :count, :3, :3] = quaternion.to_matrix(rotation)
        transform[..., :count, :3, 3] = translation
        transform[..., :, 3, 3] = 1.0
        transform[..., count, :3, :3] = np.eye(3)  # the sentinel every root points to
        for pointer in self._jumps:
            transform = transform[..., pointer, :, :] @ transform
        return transform[..., :count, :, :]

    def world(self, rotation: np.ndarray, translation: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """World (agent-space) positions (..., J, 3) and rotations (..., J, 4, w ≥ 0)."""
        if kernels.BACKEND == "numba":  # a compiled loop over joints: a few µs per pose
            position, world = kernels.forward_kinematics(
                self.parents, rotation, self.rest_translation if translation is None else translation
            )
            return position, np.where(world[..., 3:] < 0, -world, world)
        world = self.world_matrices(rotation, translation)
        return world[..., :3, 3].copy(), quaternion.from_matrix(world[..., :3, :3])

    def rest_world(self) -> tuple[np.ndarray, np.ndarray]:
        return self.world(self.rest_rotation, self.rest_translation)

    def local_from_world(self, world_rotation: np.ndarray) -> np.ndarray:
        """Local rotations that give ``world_rotation`` (..., J, 4)."""
        local = np.array(world_rotation, dtype=float)
        has_parent = self.parents >= 0
        parents = self.parents[has_parent]
        local[..., has_parent, :] = quaternion.multiply(
            quaternion.conjugate(world_rotation[..., parents, :]), world_rotation[..., has_parent, :]
        )
        return local

    def descendants(self, joint: int) -> np.ndarray:
        """``joint`` and every joint below it."""
        inside = np.zeros(len(self), dtype=bool)
        inside[joint] = True
        for i in range(joint + 1, len(self)):
            inside[i] = self.parents[i] >= 0 and inside[self.parents[i]]
        return np.flatnonzero(inside)

    def chain(self, top: int, bottom: int) -> list[int]:
        """Joints from ``top`` down to ``bottom`` (inclusive); ValueError if
        ``bottom`` is not below ``top``."""
        path = [bottom]
        while path[-1] != top:
            parent = int(self.parents[path[-1]])
            if parent < 0:
                raise ValueError(f"{self.joint_names[bottom]} is not below {self.joint_names[top]}")
            path.append(parent)
        return path[::-1]

    def subset_order(self, names: Sequence[str]) -> list[str]:
        """``names`` sorted parents first, as in this skeleton."""
        return sorted(names, key=self.index)
