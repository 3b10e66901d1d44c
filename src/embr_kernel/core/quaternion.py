"""Vectorised quaternion helpers (x, y, z, w; see :mod:`embr_kernel.core.conventions`).

Every function works on arrays of shape ``(..., 4)`` at once; none loops over
joints in Python. Products and rotations of a few rows (what behaviours and IK
make per frame) go through compiled loops when numba is installed: for small
arrays numpy's per-call overhead is most of the cost.
"""

from __future__ import annotations

import numpy as np

from embr_kernel.core import compiled

_COMPILED_ROWS = 256  # up to this many rows, the compiled loops beat numpy's vectorised form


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


def slerp(a: np.ndarray, b: np.ndarray, t: float | np.ndarray, shortest: bool = True) -> np.ndarray:
    """Spherical linear interpolation from ``a`` (t = 0) to ``b`` (t = 1), along the
    shorter arc (``shortest=False``: along the arc between the 4-vectors as given, which
    squad's inner interpolations need to stay continuous). ``t`` is a scalar or
    broadcasts against ``a[..., :1]``."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    t = np.asarray(t, dtype=float)
    if (
        a.ndim == 2
        and a.shape == b.shape
        and len(a) <= _COMPILED_ROWS
        and compiled.BACKEND == "numba"
        and t.shape in ((), (len(a),))
    ):
        out = compiled.rows_slerp(a, b, np.broadcast_to(t, (len(a),)), shortest)
        if out is not None:
            return out
    if t.ndim:
        t = t[..., None]
    if shortest:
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
    if a.ndim == 2 and a.shape == b.shape and len(a) <= _COMPILED_ROWS and compiled.BACKEND == "numba":
        out = compiled.rows_multiply(a, b)
        if out is not None:
            return out
    ax, ay, az, aw = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bx, by, bz, bw = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    out = np.empty(a.shape if a.shape == b.shape else np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = aw * bx + ax * bw + ay * bz - az * by
    out[..., 1] = aw * by - ax * bz + ay * bw + az * bx
    out[..., 2] = aw * bz + ax * by - ay * bx + az * bw
    out[..., 3] = aw * bw - ax * bx - ay * by - az * bz
    return out


def conjugate(q: np.ndarray) -> np.ndarray:
    """The inverse of a unit quaternion."""
    q = np.array(q, dtype=float)
    q[..., :3] *= -1.0
    return q


def log(q: np.ndarray) -> np.ndarray:
    """The logarithms (..., 3) of unit quaternions: axis × half the angle."""
    q = np.asarray(q, dtype=float)
    v = q[..., :3]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    half = np.arctan2(s, q[..., 3:])
    return v * np.where(s > 1e-12, half / np.where(s > 1e-12, s, 1.0), 1.0)


def exp(v: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) from logarithms (..., 3): the inverse of :func:`log`."""
    v = np.asarray(v, dtype=float)
    half = np.linalg.norm(v, axis=-1, keepdims=True)
    scale = np.where(half > 1e-12, np.sin(half) / np.where(half > 1e-12, half, 1.0), 1.0)
    return np.concatenate([v * scale, np.cos(half)], axis=-1)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """np.cross for (..., 3) arrays, without its axis bookkeeping (a hot path for small arrays)."""
    out = np.empty(a.shape if a.shape == b.shape else np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Vectors ``v`` (..., 3) rotated by unit quaternions ``q`` (..., 4)."""
    q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
    if q.ndim == 2 and v.shape == (len(q), 3) and len(q) <= _COMPILED_ROWS and compiled.BACKEND == "numba":
        out = compiled.rows_rotate(q, v)
        if out is not None:
            return out
    axis, w = q[..., :3], q[..., 3:]
    t = 2.0 * _cross(axis, v)
    return v + w * t + _cross(axis, t)


def heading_and_lean(turn: np.ndarray, rest: np.ndarray) -> tuple[float, float]:
    """How far rotation ``turn`` is turned from ``rest`` about the vertical (positive to the left)
    and tilted forward, in radians, read off where it puts the character's forward direction: a
    root's rotation as ROOT_CONSTRAINT's HEADING and LEAN state it."""
    from embr_kernel.core.conventions import FORWARD

    f = rotate(multiply(turn, conjugate(rest)), FORWARD)
    return float(np.arctan2(f[0], -f[1])), float(np.arctan2(-f[2], np.hypot(f[0], f[1])))


def between(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The shortest rotation taking direction ``u`` onto direction ``v``."""
    u = np.asarray(u, dtype=float) / np.linalg.norm(u, axis=-1, keepdims=True)
    v = np.asarray(v, dtype=float) / np.linalg.norm(v, axis=-1, keepdims=True)
    w = 1.0 + np.sum(u * v, axis=-1, keepdims=True)
    axis = _cross(u, v)
    opposite = w[..., 0] < 1e-9
    if np.any(opposite):  # 180°: any axis perpendicular to u
        helper = np.where(np.abs(u[..., :1]) < 0.9, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
        axis = np.where(opposite[..., None], np.cross(u, helper), axis)
    return normalize(np.concatenate([axis, w], axis=-1))


def _matrix_to_outer() -> tuple[np.ndarray, np.ndarray]:
    """The affine map from a rotation matrix (9) to 4 q qᵀ (16), the inverse of the one below:
    its diagonal holds 4 q_k², its rows 4 q_k · q."""
    rows = {
        (0, 0): "+00-11-22",
        (1, 1): "-00+11-22",
        (2, 2): "-00-11+22",
        (3, 3): "+00+11+22",
        (0, 1): "+01+10",
        (0, 2): "+02+20",
        (1, 2): "+12+21",
        (0, 3): "+21-12",
        (1, 3): "+02-20",
        (2, 3): "+10-01",
    }
    mapping, constant = np.zeros((9, 16)), np.zeros(16)
    for (i, j), terms in rows.items():
        for at in range(0, len(terms), 3):
            sign, row, column = terms[at], int(terms[at + 1]), int(terms[at + 2])
            for a, b in {(i, j), (j, i)}:
                mapping[3 * row + column, 4 * a + b] += 1.0 if sign == "+" else -1.0
        if i == j:
            constant[4 * i + i] = 1.0
    return mapping, constant


_MATRIX_TO_OUTER, _OUTER_CONSTANT = _matrix_to_outer()
_FOUR = np.arange(4)


def from_matrix(m: np.ndarray) -> np.ndarray:
    """Unit quaternions (w ≥ 0) from rotation matrices (..., 3, 3), by Shepperd's method: 4 q qᵀ
    is linear in the matrix, and its row of the largest component is q scaled, exact even for
    half-turns (w = 0), where reading signs off the small entries would be noise."""
    m = np.asarray(m, dtype=float)
    outer = m.reshape(m.shape[:-2] + (9,)) @ _MATRIX_TO_OUTER + _OUTER_CONSTANT  # (..., 16)
    row = 4 * np.argmax(outer[..., ::5], axis=-1)[..., None] + _FOUR  # the diagonal is every fifth
    q = np.take_along_axis(outer, row, axis=-1)
    q *= np.where(q[..., 3:] < 0, -1.0, 1.0) / np.sqrt(np.sum(q * q, axis=-1, keepdims=True))
    return q


def _outer_to_matrix() -> np.ndarray:
    """The linear map from a quaternion's outer product q qᵀ (16) to its rotation matrix minus
    the identity (9): every entry of the matrix is ±2 q_i q_j summed, so one matmul makes them all."""
    terms = {
        (0, 0): [(-1, 1, 1), (-1, 2, 2)],
        (1, 1): [(-1, 0, 0), (-1, 2, 2)],
        (2, 2): [(-1, 0, 0), (-1, 1, 1)],
        (0, 1): [(1, 0, 1), (-1, 2, 3)],
        (1, 0): [(1, 0, 1), (1, 2, 3)],
        (0, 2): [(1, 0, 2), (1, 1, 3)],
        (2, 0): [(1, 0, 2), (-1, 1, 3)],
        (1, 2): [(1, 1, 2), (-1, 0, 3)],
        (2, 1): [(1, 1, 2), (1, 0, 3)],
    }
    mapping = np.zeros((16, 9))
    for (row, column), products in terms.items():
        for sign, i, j in products:
            mapping[4 * i + j, 3 * row + column] += 2.0 * sign
    return mapping


_OUTER_TO_MATRIX = _outer_to_matrix()
_IDENTITY = np.eye(3).ravel()


def to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of unit quaternions (..., 4)."""
    q = np.asarray(q, dtype=float)
    outer = (q[..., :, None] * q[..., None, :]).reshape(q.shape[:-1] + (16,))
    return (outer @ _OUTER_TO_MATRIX + _IDENTITY).reshape(q.shape[:-1] + (3, 3))


def from_euler(order: str, angles: np.ndarray, degrees: bool = True) -> np.ndarray:
    """Quaternions from Euler angles (..., len(order)); ``order`` as scipy: upper
    case = intrinsic (BVH's channel order, e.g. ``"ZXY"``), lower case = extrinsic."""
    angles = np.asarray(angles, dtype=float)
    from scipy.spatial.transform import Rotation  # imported here: it costs a third of a second

    return (
        Rotation.from_euler(order, angles.reshape(-1, len(order)), degrees=degrees)
        .as_quat()
        .reshape(angles.shape[:-1] + (4,))
    )
