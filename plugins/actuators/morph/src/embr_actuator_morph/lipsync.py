"""The lip-sync actuator: a speech's viseme curves (``LIPSYNC``), sampled every frame.

The curves are stretched over the key pose's span, as a clip over its ``ANIMATION``'s, and
interpolated linearly between their samples, the first of which is the pose current when the mouth
begins (so it opens from wherever it was, as a key pose's ramp would); only the morphs the
character has are driven (its other visemes are left to the pose beneath). A frame costs a
bisection and one row blend.
"""

from __future__ import annotations

import bisect

import numpy as np

from embr_kernel import Channel, Pose
from embr_kernel.contracts.actuator import ActuatorRequest
from embr_kernel.core.description import Lipsync


class CurveSampler:
    """The curves' columns ``columns`` for the pose's morphs ``indices``, at u × their length."""

    channel = Channel.MORPH
    kinematic = False
    depth = 0

    def __init__(self, lipsync: Lipsync, indices: np.ndarray, columns: np.ndarray, warp=None):
        curves = lipsync.curves
        self.indices, self.warp = indices, warp
        self.times = [float(t) for t in curves.times]  # bisect on a list: no array call per frame
        self.weights = np.ascontiguousarray(curves.weights[:, columns], dtype=float)
        self.length = self.times[-1] if self.times else 0.0

    def begin(self, pose: Pose) -> None:
        self.weights = self.weights.copy()
        self.weights[0] = pose[self.channel][self.indices]

    def sample(self, u: float, pose: Pose) -> np.ndarray:
        if self.warp is not None:
            u = float(self.warp(u))
        t, times = u * self.length, self.times
        i = bisect.bisect_right(times, t) - 1
        if i < 0:
            return self.weights[0]
        if i >= len(times) - 1:
            return self.weights[-1]
        f = (t - times[i]) / (times[i + 1] - times[i])
        low = self.weights[i]
        return low + (self.weights[i + 1] - low) * f


def create(request: ActuatorRequest) -> list[CurveSampler]:
    """One sampler per LIPSYNC of the key (on the morphs the character has), none when it has none."""
    names = request.character.layout.morph_names
    made = []
    for key in request.keys:
        for lipsync in key.constraints:
            pairs = [(names.index(m), v) for v, m in enumerate(lipsync.curves.morphs) if m in names]
            if pairs and len(lipsync.curves.times):
                indices, columns = (np.array(p) for p in zip(*pairs, strict=True))
                made.append(CurveSampler(lipsync, indices, columns, key.warp))
    return made
