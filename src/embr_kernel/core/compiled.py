"""The compiling of inner loops, and the quaternion loops over small arrays that
:mod:`.quaternion` uses where numpy's per-call overhead dominates.

With numba installed (``pip install embr-kernel[fast]``, part of the repository's requirements)
a loop runs compiled, a few microseconds per pose; without it, :func:`loop` gives None and callers
take their vectorised numpy form, with the same results to rounding. ``BACKEND`` says which.
Quaternions are x, y, z, w (``conventions.py``). The scalar helpers ``qmul``, ``qrot`` and
``slerp1`` are compiled inline into every loop that calls them (here and in :mod:`.kernels`).
"""

from __future__ import annotations

import importlib.util
from collections.abc import Callable
from typing import Any

import numpy as np

BACKEND = "numba" if importlib.util.find_spec("numba") is not None else "numpy"
HELPERS = ("qmul", "qrot", "slerp1")
_compiled: dict[tuple[str, str], Callable[..., Any] | None] = {}
_inline: dict[str, Callable[..., Any]] = {}  # helper name → its compiled form, shared by every module's loops


def loop(namespace: dict[str, Any], name: str, calls: tuple[str, ...] = ()) -> Callable[..., Any] | None:
    """The compiled form of the loop ``namespace[name]`` (None without numba), compiled on first
    use — numba is imported only then, so commands that never touch a pose start fast; ``calls``:
    loops of the same namespace it calls."""
    key = (namespace["__name__"], name)
    if key not in _compiled:
        if BACKEND != "numba":
            _compiled[key] = None
        else:
            import numba

            for helper in HELPERS:  # the loops call these: compiled inline into them
                if helper in namespace:
                    if helper not in _inline:
                        _inline[helper] = numba.njit(inline="always")(_PLAIN[helper])
                    namespace[helper] = _inline[helper]
            for called in calls:
                namespace[called] = loop(namespace, called)
            _compiled[key] = numba.njit(cache=True, nogil=True)(namespace[name])
    return _compiled[key]


# -- scalar quaternion helpers (compiled inline into the loops) ----------------------------------------------


def qmul(ax, ay, az, aw, bx, by, bz, bw):
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


def qrot(x, y, z, w, vx, vy, vz):
    tx, ty, tz = 2.0 * (y * vz - z * vy), 2.0 * (z * vx - x * vz), 2.0 * (x * vy - y * vx)
    return (vx + w * tx + y * tz - z * ty, vy + w * ty + z * tx - x * tz, vz + w * tz + x * ty - y * tx)


def slerp1(ax, ay, az, aw, bx, by, bz, bw, t, shortest):
    dot = ax * bx + ay * by + az * bz + aw * bw
    if shortest and dot < 0.0:
        bx, by, bz, bw, dot = -bx, -by, -bz, -bw, -dot
    dot = min(max(dot, -1.0), 1.0)
    angle = np.arccos(dot)
    s = np.sin(angle)
    if s < 1e-6:
        wa, wb = 1.0 - t, t
    else:
        wa, wb = np.sin((1.0 - t) * angle) / s, np.sin(t * angle) / s
    x, y, z, w = wa * ax + wb * bx, wa * ay + wb * by, wa * az + wb * bz, wa * aw + wb * bw
    norm = (x * x + y * y + z * z + w * w) ** 0.5
    if norm < 1e-12:
        return 0.0, 0.0, 0.0, 1.0
    return x / norm, y / norm, z / norm, w / norm


_PLAIN: dict[str, Callable[..., tuple[float, ...]]] = {
    "qmul": qmul,
    "qrot": qrot,
    "slerp1": slerp1,
}  # their Python forms, compiled once each


# -- quaternion products of small arrays (numpy's per-call overhead dominates below ~100 rows) ---------


def _multiply_loop(a, b, out):
    for k in range(a.shape[0]):
        out[k, 0], out[k, 1], out[k, 2], out[k, 3] = qmul(
            a[k, 0], a[k, 1], a[k, 2], a[k, 3], b[k, 0], b[k, 1], b[k, 2], b[k, 3]
        )


def _rotate_loop(q, v, out):
    for k in range(q.shape[0]):
        out[k, 0], out[k, 1], out[k, 2] = qrot(q[k, 0], q[k, 1], q[k, 2], q[k, 3], v[k, 0], v[k, 1], v[k, 2])


def _rows(name: str, shape: tuple[int, ...], *arrays: object) -> np.ndarray | None:
    """Loop ``name`` run over the rows of ``arrays`` into a new array of ``shape``; None without numba."""
    compiled = loop(globals(), name)
    if compiled is None:
        return None
    out = np.empty(shape)
    compiled(*(np.ascontiguousarray(x) if isinstance(x, np.ndarray) else x for x in arrays), out)
    return out


def rows_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    """Row-wise Hamilton products of two (N, 4) float arrays, compiled; None without numba."""
    return _rows("_multiply_loop", a.shape, a, b)


def rows_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray | None:
    """Vectors (N, 3) rotated by unit quaternions (N, 4), compiled; None without numba."""
    return _rows("_rotate_loop", v.shape, q, v)


def _slerp_loop(a, b, t, shortest, out):
    for k in range(a.shape[0]):
        out[k, 0], out[k, 1], out[k, 2], out[k, 3] = slerp1(
            a[k, 0], a[k, 1], a[k, 2], a[k, 3], b[k, 0], b[k, 1], b[k, 2], b[k, 3], t[k], shortest
        )


def rows_slerp(a: np.ndarray, b: np.ndarray, t: np.ndarray, shortest: bool) -> np.ndarray | None:
    """Row-wise slerp of (N, 4) arrays by fractions ``t`` (N,), compiled; None without numba."""
    return _rows("_slerp_loop", a.shape, a, b, np.asarray(t, dtype=float), shortest)
