"""Vectorised quaternion helpers (x, y, z, w; see :mod:`embr_kernel.conventions`).

Every function works on arrays of shape ``(..., 4)`` at once; none loops over
joints in Python.
"""

from __future__ import annotations

import numpy as np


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
