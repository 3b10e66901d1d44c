"""Key-pose interpolation in quaternion space: Kochanek–Bartels squad (the paper's appendix),
slerp, or normalised linear blending, for many joints at once.

``RotationKeys(times, rotations)`` holds K keys of n joints (``rotations`` (K, n, 4), ``times``
increasing in [0, 1]; equal rotations at consecutive times are a hold) and ``sample(u)`` gives the
(n, 4) rotations at u; a time warp per interval reshapes its normalised time τ (so every key is
still reached at its time). Methods:

``squad``
    Squad(q_i, q_i+1, a_i, b_i+1, τ) = Slerp(Slerp(q_i, q_i+1, τ), Slerp(a_i, b_i+1, τ), 2τ(1 − τ))
    with the outgoing and incoming tangents of Kochanek–Bartels (tension t, continuity c, bias b):

        TS_i = (1−t)(1+c)(1+b)/2 · L_i−1 + (1−t)(1−c)(1−b)/2 · L_i     (outgoing)
        TD_i = (1−t)(1−c)(1+b)/2 · L_i−1 + (1−t)(1+c)(1−b)/2 · L_i     (incoming)

    where L_i = log(q_i⁻¹ q_i+1), scaled for unequal key intervals (Kochanek and Bartels' own
    adjustment, which the original omitted), and the control quaternions
    a_i = q_i · exp((TS_i − L_i)/2), b_i = q_i · exp((L_i−1 − TD_i)/2) give the spline those
    tangents at the keys. t = c = b = 0 is Shoemake's Catmull–Rom-like squad. Where a joint does not
    move over a neighbouring interval (a hold, the first or the last key) its tangent is zero: it
    comes to rest at the key and leaves it from rest, and a hold holds exactly.
``slerp``
    Spherical linear interpolation between neighbouring keys.
``linear``
    Normalised linear blending between neighbouring keys.

The default (None) is the original's: slerp for two keys, squad for more.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np

from embr_kernel.core import kernels, quaternion

METHODS = ("linear", "slerp", "squad")


class RotationKeys:
    def __init__(
        self,
        times,
        rotations,
        method: str | None = None,
        tcb: tuple[float, float, float] | np.ndarray = (0.0, 0.0, 0.0),
        warps: Iterable[Callable[[float], float] | None] | None = None,
    ):
        """``tcb``: tension, continuity and bias for every key, or (K, 3), one triple per key;
        ``warps``: per interval (K − 1), a time warp of its normalised time τ, or None."""
        times = np.asarray(times, dtype=float)
        q = np.array(rotations, dtype=float)
        if q.ndim != 3 or q.shape[-1] != 4 or len(times) != len(q) or len(q) == 0:
            raise ValueError(f"expected K times and (K, n, 4) rotations, got {times.shape} and {q.shape}")
        if np.any(np.diff(times) <= 0):
            raise ValueError(f"key times must increase, got {times.tolist()}")
        if method is not None and method not in METHODS:
            raise ValueError(f"interpolation '{method}': expected one of {', '.join(METHODS)}")
        for k in range(1, len(q)):  # each key on the hemisphere of the previous: shortest turns
            q[k] = quaternion.align(q[k - 1], q[k])
        self.times, self.keys = times, q
        self.warps: list[Callable[[float], float] | None] = list(warps) if warps is not None else [None] * (len(q) - 1)
        self.method = method or ("slerp" if len(q) <= 2 else "squad")
        if self.method == "squad" and len(q) > 1:
            tcb = np.broadcast_to(np.asarray(tcb, dtype=float), (len(q), 3))  # one for all keys, or one each
            self.outgoing, self.incoming = _controls(times, q, *(tcb[:, i, None, None] for i in range(3)))

    def sample(self, u: float) -> np.ndarray:
        times, q = self.times, self.keys
        if u <= times[0] or len(q) == 1:
            return q[0].copy()
        if u >= times[-1]:
            return q[-1].copy()
        i = int(np.searchsorted(times, u, side="right")) - 1
        tau = (u - times[i]) / (times[i + 1] - times[i])
        warp = self.warps[i]
        if warp is not None:
            tau = float(warp(tau))
        if self.method == "squad":
            return kernels.between_keys(q[i], q[i + 1], self.outgoing[i], self.incoming[i + 1], tau, "squad")
        return kernels.between_keys(q[i], q[i + 1], None, None, tau, self.method)


def _controls(
    times: np.ndarray,
    q: np.ndarray,
    tension: float | np.ndarray,
    continuity: float | np.ndarray,
    bias: float | np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """(a, b): per key, the control quaternion after it (outgoing) and before it (incoming); the
    parameters are one for all keys or broadcast against (K, n, 3), one per key."""
    count = len(q)
    steps = quaternion.log(quaternion.multiply(quaternion.conjugate(q[:-1]), q[1:]))  # L_i, (K-1, n, 3)
    zero = np.zeros_like(steps[:1])
    before = np.concatenate([zero, steps])  # L_{i-1} per key (0 at the first)
    after = np.concatenate([steps, zero])  # L_i per key (0 at the last)
    t, c, b = tension, continuity, bias
    outgoing = (1 - t) * (1 + c) * (1 + b) / 2 * before + (1 - t) * (1 - c) * (1 - b) / 2 * after
    incoming = (1 - t) * (1 - c) * (1 + b) / 2 * before + (1 - t) * (1 + c) * (1 - b) / 2 * after
    gaps = np.diff(times)
    previous = np.concatenate([[0.0], gaps])
    following = np.concatenate([gaps, [0.0]])
    inner = np.zeros(count, dtype=bool)
    inner[1:-1] = True
    total = np.where(inner, previous + following, 1.0)
    outgoing = outgoing * np.where(inner, 2.0 * following / total, 1.0)[:, None, None]
    incoming = incoming * np.where(inner, 2.0 * previous / total, 1.0)[:, None, None]
    still = (np.linalg.norm(before, axis=-1) < 1e-9) | (np.linalg.norm(after, axis=-1) < 1e-9)
    outgoing = np.where(still[..., None], 0.0, outgoing)
    incoming = np.where(still[..., None], 0.0, incoming)
    a = quaternion.multiply(q, quaternion.exp((outgoing - after) / 2.0))
    b_ = quaternion.multiply(q, quaternion.exp((before - incoming) / 2.0))
    return a, b_
