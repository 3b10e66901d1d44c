"""Compiled inner loops over joints: forward kinematics, key sampling and layer blending, and the
check of what plugins hand over each frame.

Compiled with numba where installed (:mod:`.compiled`); otherwise vectorised numpy with the same
results to rounding. Conventions are the kernel's (``conventions.py``): quaternions x, y, z, w;
p = p_parent + R_parent · p_local, R = R_parent · R_local; joints ordered parents first.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from embr_kernel.core import compiled as compiling
from embr_kernel.core import quaternion
from embr_kernel.core.compiled import BACKEND, qmul, qrot, slerp1

__all__ = ["BACKEND", "between_keys", "first_unfit", "forward_kinematics", "post_multiply"]
_CALLS = {"_core_loop": ("_fk_loop",)}  # loops that call other loops


def _kernel(name: str) -> Callable[..., Any] | None:
    """The compiled form of this module's loop ``name`` (None without numba)."""
    return compiling.loop(globals(), name, _CALLS.get(name, ()))


def _fk_loop(parents, rotation, translation, position, world):
    for frame in range(rotation.shape[0]):
        for j in range(rotation.shape[1]):
            p = parents[j]
            x, y, z, w = rotation[frame, j, 0], rotation[frame, j, 1], rotation[frame, j, 2], rotation[frame, j, 3]
            tx, ty, tz = translation[frame, j, 0], translation[frame, j, 1], translation[frame, j, 2]
            if p < 0:
                world[frame, j, 0], world[frame, j, 1], world[frame, j, 2], world[frame, j, 3] = x, y, z, w
                position[frame, j, 0], position[frame, j, 1], position[frame, j, 2] = tx, ty, tz
                continue
            px, py, pz, pw = world[frame, p, 0], world[frame, p, 1], world[frame, p, 2], world[frame, p, 3]
            rx, ry, rz, rw = qmul(px, py, pz, pw, x, y, z, w)
            world[frame, j, 0], world[frame, j, 1], world[frame, j, 2], world[frame, j, 3] = rx, ry, rz, rw
            ox, oy, oz = qrot(px, py, pz, pw, tx, ty, tz)
            position[frame, j, 0] = position[frame, p, 0] + ox
            position[frame, j, 1] = position[frame, p, 1] + oy
            position[frame, j, 2] = position[frame, p, 2] + oz


def forward_kinematics(parents: np.ndarray, rotation: np.ndarray, translation: np.ndarray):
    """World positions (..., J, 3) and rotations (..., J, 4) from local rotations (..., J, 4) and
    translations (broadcast to (..., J, 3)); ``parents`` (J,) with parents before children."""
    rotation = np.asarray(rotation, dtype=np.float64)
    shape = rotation.shape[:-1]
    flat = np.ascontiguousarray(rotation.reshape(-1, shape[-1], 4))
    moved = np.ascontiguousarray(np.broadcast_to(translation, shape + (3,)).reshape(-1, shape[-1], 3), dtype=np.float64)
    position = np.empty(flat.shape[:-1] + (3,))
    world = np.empty_like(flat)
    compiled = _kernel("_fk_loop")
    if compiled is not None:
        compiled(np.asarray(parents, dtype=np.int64), flat, moved, position, world)
    else:
        _fk_numpy(np.asarray(parents), flat, moved, position, world)
    return position.reshape(shape + (3,)), world.reshape(shape + (4,))


def _fk_numpy(parents, rotation, translation, position, world):
    for j, p in enumerate(parents):
        if p < 0:
            world[:, j], position[:, j] = rotation[:, j], translation[:, j]
        else:
            world[:, j] = quaternion.multiply(world[:, p], rotation[:, j])
            position[:, j] = position[:, p] + quaternion.rotate(world[:, p], translation[:, j])


# -- sampling keyed tracks and blending layers -----------------------------------------------------------


def _core_loop(parents, times, keys, weights, translation, t, position, world, local):
    layers, count, joints = keys.shape[0], keys.shape[1], keys.shape[2]
    i = 0
    while i < count - 2 and times[i + 1] <= t:
        i += 1
    span = times[i + 1] - times[i]
    a = (t - times[i]) / span if span > 0 else 0.0
    a = min(max(a, 0.0), 1.0)
    for j in range(joints):
        sx = sy = sz = sw = 0.0
        for layer in range(layers):
            x0, y0, z0, w0 = keys[layer, i, j, 0], keys[layer, i, j, 1], keys[layer, i, j, 2], keys[layer, i, j, 3]
            x1, y1, z1, w1 = (
                keys[layer, i + 1, j, 0],
                keys[layer, i + 1, j, 1],
                keys[layer, i + 1, j, 2],
                keys[layer, i + 1, j, 3],
            )
            if x0 * x1 + y0 * y1 + z0 * z1 + w0 * w1 < 0.0:
                x1, y1, z1, w1 = -x1, -y1, -z1, -w1
            x, y, z, w = x0 + (x1 - x0) * a, y0 + (y1 - y0) * a, z0 + (z1 - z0) * a, w0 + (w1 - w0) * a
            if layer > 0 and x * sx + y * sy + z * sz + w * sw < 0.0:
                x, y, z, w = -x, -y, -z, -w
            norm = (x * x + y * y + z * z + w * w) ** 0.5
            f = weights[layer] / norm
            sx, sy, sz, sw = sx + x * f, sy + y * f, sz + z * f, sw + w * f
        norm = (sx * sx + sy * sy + sz * sz + sw * sw) ** 0.5
        local[0, j, 0], local[0, j, 1], local[0, j, 2], local[0, j, 3] = sx / norm, sy / norm, sz / norm, sw / norm
    _fk_loop(parents, local, translation, position, world)


class CoreFrame:
    """One character-frame of keyed-clip playback: sample every rotation track of every layer at
    ``t`` (normalised linear interpolation between keys), blend the layers by weight, then local →
    model. ``keys`` (L, K, J, 4) at ``times`` (K,); returns (positions (J, 3), rotations (J, 4))."""

    def __init__(self, parents, times, keys, weights, translation):
        self.parents = np.asarray(parents, dtype=np.int64)
        self.times = np.asarray(times, dtype=np.float64)
        self.keys = np.ascontiguousarray(keys, dtype=np.float64)
        self.weights = np.asarray(weights, dtype=np.float64)
        joints = self.keys.shape[2]
        self.translation = np.ascontiguousarray(np.broadcast_to(translation, (1, joints, 3)), dtype=np.float64)
        self.position = np.empty((1, joints, 3))
        self.world = np.empty((1, joints, 4))
        self.local = np.empty((1, joints, 4))

    def __call__(self, t: float):
        compiled = _kernel("_core_loop")
        if compiled is not None:
            compiled(
                self.parents,
                self.times,
                self.keys,
                self.weights,
                self.translation,
                float(t),
                self.position,
                self.world,
                self.local,
            )
            return self.position[0], self.world[0]
        return self._numpy(t)

    def _numpy(self, t: float):
        i = int(np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.times) - 2))
        a = float(np.clip((t - self.times[i]) / (self.times[i + 1] - self.times[i]), 0.0, 1.0))
        first, second = self.keys[:, i], quaternion.align(self.keys[:, i], self.keys[:, i + 1])
        sampled = quaternion.normalize(first + (second - first) * a)  # (L, J, 4)
        sampled = quaternion.align(sampled[:1], sampled)
        blended = quaternion.normalize(np.einsum("l,ljc->jc", self.weights, sampled))
        position, world = forward_kinematics(self.parents, blended, self.translation[0])
        return position, world


# -- key-pose interpolation between two keys ---------------------------------------------------------------


def _between_loop(q0, q1, a, b, tau, method, out):
    for j in range(q0.shape[0]):
        if method == 0:  # linear
            x0, y0, z0, w0 = q0[j, 0], q0[j, 1], q0[j, 2], q0[j, 3]
            x1, y1, z1, w1 = q1[j, 0], q1[j, 1], q1[j, 2], q1[j, 3]
            x, y, z, w = x0 + (x1 - x0) * tau, y0 + (y1 - y0) * tau, z0 + (z1 - z0) * tau, w0 + (w1 - w0) * tau
            norm = (x * x + y * y + z * z + w * w) ** 0.5
            out[j, 0], out[j, 1], out[j, 2], out[j, 3] = x / norm, y / norm, z / norm, w / norm
            continue
        x, y, z, w = slerp1(q0[j, 0], q0[j, 1], q0[j, 2], q0[j, 3], q1[j, 0], q1[j, 1], q1[j, 2], q1[j, 3], tau, True)
        if method == 2:  # squad: the inner interpolations along the arcs as given
            bx, by, bz, bw = slerp1(a[j, 0], a[j, 1], a[j, 2], a[j, 3], b[j, 0], b[j, 1], b[j, 2], b[j, 3], tau, False)
            x, y, z, w = slerp1(x, y, z, w, bx, by, bz, bw, 2.0 * tau * (1.0 - tau), False)
        out[j, 0], out[j, 1], out[j, 2], out[j, 3] = x, y, z, w


METHOD_CODES = {"linear": 0, "slerp": 1, "squad": 2}


def between_keys(q0, q1, a, b, tau: float, method: str) -> np.ndarray:
    """Rotations (n, 4) a fraction ``tau`` from keys ``q0`` to ``q1`` (each (n, 4), q1 on q0's
    hemisphere): ``linear`` (normalised), ``slerp``, or ``squad`` with controls ``a`` (after q0)
    and ``b`` (before q1)."""
    compiled = _kernel("_between_loop")
    if compiled is not None:
        out = np.empty_like(q0)
        compiled(q0, q1, a if a is not None else q0, b if b is not None else q1, float(tau), METHOD_CODES[method], out)
        return out
    if method == "linear":
        return quaternion.normalize((1.0 - tau) * q0 + tau * q1)
    along = quaternion.slerp(q0, q1, tau)
    if method == "slerp":
        return along
    bent = quaternion.slerp(a, b, tau, shortest=False)
    return quaternion.slerp(along, bent, 2.0 * tau * (1.0 - tau), shortest=False)


# -- behaviours' rotation layers -----------------------------------------------------------------------


def _offset_loop(rotation, indices, offsets, weights):
    for k in range(indices.shape[0]):
        j = indices[k]
        x, y, z, w = offsets[k, 0], offsets[k, 1], offsets[k, 2], offsets[k, 3]
        if weights[k] < 1.0:
            x, y, z, w = slerp1(0.0, 0.0, 0.0, 1.0, x, y, z, w, weights[k], True)
        rotation[j, 0], rotation[j, 1], rotation[j, 2], rotation[j, 3] = qmul(
            rotation[j, 0], rotation[j, 1], rotation[j, 2], rotation[j, 3], x, y, z, w
        )


def post_multiply(rotation: np.ndarray, indices: np.ndarray, offsets: np.ndarray, weights: np.ndarray) -> None:
    """In place: ``rotation[indices[k]] ← rotation[indices[k]] · slerp(1, offsets[k], weights[k])``
    (entries listed twice are turned twice, in order)."""
    compiled = _kernel("_offset_loop")
    if compiled is not None:
        compiled(
            rotation,
            np.ascontiguousarray(indices, dtype=np.intp),
            np.ascontiguousarray(offsets, dtype=float),
            np.ascontiguousarray(weights, dtype=float),
        )
        return
    identity = np.broadcast_to([0.0, 0.0, 0.0, 1.0], offsets.shape)
    scaled = offsets if np.all(weights >= 1.0) else quaternion.slerp(identity, offsets, np.minimum(weights, 1.0))
    if len(np.unique(indices)) == len(indices):
        rotation[indices] = quaternion.multiply(rotation[indices], scaled)
    else:  # an entry listed twice: in order
        for k, j in enumerate(indices):
            rotation[j] = quaternion.multiply(rotation[j], scaled[k])


# -- the plugin boundary's check of what a plugin hands over (per contribution and layer, every frame) --


def _unfit_loop(values, width, indices, size, min_norm2):
    for k in range(indices.shape[0]):
        if indices[k] < 0 or indices[k] >= size:
            return k
    flat = values.ravel()  # C-contiguous: a view
    for k in range(flat.shape[0] // width):
        norm2 = 0.0
        for c in range(width):
            v = flat[k * width + c]
            if not math.isfinite(v):
                return k
            norm2 += v * v
        if norm2 < min_norm2:
            return k
    return -1


def first_unfit(values: np.ndarray, indices: np.ndarray, size: int, min_norm: float = 0.0) -> int:
    """The first entry k of ``values`` ((K,) or (K, W) floats, for the ``intp`` ``indices`` of a
    ``size``-entry channel, or none) that is unfit for a pose — ``indices[k]`` outside it, a NaN or
    infinity in row k, or row k shorter than ``min_norm`` — else -1. One compiled call, not the
    handful of numpy reductions it replaces: it runs for every contribution and layer of a frame."""
    if not (isinstance(values, np.ndarray) and values.dtype == np.float64 and values.flags.c_contiguous):
        values = np.ascontiguousarray(values, dtype=np.float64)
    width = values.shape[1] if values.ndim == 2 else 1
    compiled = _kernel("_unfit_loop")
    if compiled is not None:
        return compiled(values, width, indices, size, min_norm * min_norm)
    inside = (indices >= 0) & (indices < size)
    if not inside.all():
        return int(np.argmin(inside))
    rows = values.reshape(-1, width)
    fit = np.isfinite(rows).all(axis=1)
    if min_norm > 0.0:
        with np.errstate(over="ignore"):  # a huge finite row is long enough
            fit &= np.einsum("ij,ij->i", rows, rows) >= min_norm * min_norm
    return -1 if fit.all() else int(np.argmin(fit))
