"""Time warps: reshaping an element's normalised time u ∈ [0, 1] (EMBRScript ``TIME_WARP``).

The original's profiles (``../reference``: parsed there, never applied) are cubic Hermite curves
through control values (p0, p1, p2, p3) = (−σ, 0, 1, 1 + 1/σ) for ``EXP;σ`` and
(−σ, 0, 1, 1 + σ) with tension 1/(3σ) for ``TAN;σ``, evaluated in the correct Hermite form

    f(u) = h00(u)·p1 + h10(u)·m0 + h01(u)·p2 + h11(u)·m1
    m0 = ((p1 − p0) + (p2 − p1))·(1 − T)/2,   m1 = ((p2 − p1) + (p3 − p2))·(1 − T)/2

so f(0) = 0 and f(1) = 1: ``EXP;3`` starts fast and ends slowly (a stroke's start), ``EXP;0.33`` the
reverse, ``EXP;1`` is linear, ``TAN;σ`` eases both ends alike. Any other profile is the identity.
Steep profiles (m0² + m1² > 9, e.g. ``EXP;10``) would make time run past 1 and back; their tangents
are scaled down to that bound (Fritsch–Carlson), so warped time always moves forward.
"""

from __future__ import annotations

import numpy as np


def tangents(profile: str, sigma: float) -> tuple[float, float]:
    """(m0, m1) of a profile: the curve's slopes at u = 0 and u = 1."""
    profile = profile.upper()
    if profile == "EXP" and sigma > 0:
        p0, p3, tension = -sigma, 1.0 + 1.0 / sigma, 0.0
    elif profile == "TAN" and sigma > 0:
        p0, p3, tension = -sigma, 1.0 + sigma, 1.0 / (3.0 * sigma)
    else:
        return 1.0, 1.0
    p1, p2 = 0.0, 1.0
    m0 = ((p1 - p0) + (p2 - p1)) * (1.0 - tension) / 2.0
    m1 = ((p2 - p1) + (p3 - p2)) * (1.0 - tension) / 2.0
    length = np.hypot(m0, m1)
    if length > 3.0:  # keep the curve monotone
        m0, m1 = m0 * 3.0 / length, m1 * 3.0 / length
    return float(m0), float(m1)


class TimeWarp:
    """A warp profile as a function of u (scalars or arrays), clamped to [0, 1] outside."""

    def __init__(self, profile: str = "", sigma: float = 1.0):
        self.profile, self.sigma = profile.upper(), float(sigma)
        self.m0, self.m1 = tangents(profile, sigma)

    @classmethod
    def of(cls, warp) -> TimeWarp | None:
        """From the description's :class:`~embr_kernel.core.description.TimeWarp` (None stays None)."""
        return None if warp is None else cls(warp.profile, warp.value)

    def __call__(self, u):
        u = np.clip(u, 0.0, 1.0)
        u2, u3 = u * u, u * u * u
        h10 = u3 - 2.0 * u2 + u
        h01 = -2.0 * u3 + 3.0 * u2
        h11 = u3 - u2
        return h10 * self.m0 + h01 + h11 * self.m1

    def __repr__(self) -> str:
        return f"TimeWarp({self.profile!r}, {self.sigma})"
