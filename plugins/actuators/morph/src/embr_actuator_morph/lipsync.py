"""The lip-sync actuator: a speech's viseme curves (``LIPSYNC``), sampled every frame.

The curves are laid on the face's own morphs once, when the actuator is made (EMBR's visemes →
the character's morphs, :func:`embr_kernel.core.visemes.viseme_map`: its ``Phon*``, ARKit or VRM
shapes), stretched over the key pose's span, as a clip over its ``ANIMATION``'s, and interpolated
linearly between their samples, the first of which is the pose current when the mouth begins (so
it opens from wherever it was, as a key pose's ramp would). Only the morphs the face has are
driven. A frame costs a bisection and one row blend.
"""

from __future__ import annotations

import bisect

import numpy as np

from embr_kernel import Channel, Pose
from embr_kernel.contracts.actuator import ActuatorRequest
from embr_kernel.core.visemes import viseme_map


class CurveSampler:
    """Morph weights ``table[k]`` (for the pose's morphs ``indices``) at ``times[k]``, at u × their length."""

    channel = Channel.MORPH
    kinematic = False
    depth = 0

    def __init__(self, times: np.ndarray, table: np.ndarray, indices: np.ndarray, warp=None):
        self.indices, self.warp = indices, warp
        self.times = [float(t) for t in times]  # bisect on a list: no array call per frame
        self.table = np.ascontiguousarray(table, dtype=float)
        self.length = self.times[-1]

    def begin(self, pose: Pose) -> None:
        self.table = self.table.copy()
        self.table[0] = pose[self.channel][self.indices]

    def sample(self, u: float, pose: Pose) -> np.ndarray:
        if self.warp is not None:
            u = float(self.warp(u))
        t, times = u * self.length, self.times
        i = bisect.bisect_right(times, t) - 1
        if i < 0:
            return self.table[0]
        if i >= len(times) - 1:
            return self.table[-1]
        f = (t - times[i]) / (times[i + 1] - times[i])
        low = self.table[i]
        return low + (self.table[i + 1] - low) * f


def create(request: ActuatorRequest) -> list[CurveSampler]:
    """One sampler per LIPSYNC of the key, on the morphs of the face its visemes move (none: none);
    LIPSYNCs on the same curves (one per feedback id the key carries) make one."""
    character = request.character
    names = list(character.layout.morph_names)
    _, moves = viseme_map(names, getattr(character, "visemes", None))
    made, seen = [], set()
    for key in request.keys:
        for lipsync in key.constraints:
            curves = lipsync.curves
            if id(curves) in seen:
                continue
            seen.add(id(curves))
            driven = sorted({m for v in curves.morphs for m in moves.get(v, {})}, key=names.index)
            if not driven or not len(curves.times):
                continue
            onto = np.zeros((len(curves.morphs), len(driven)))  # viseme × morph
            for v, viseme in enumerate(curves.morphs):
                for morph, weight in moves.get(viseme, {}).items():
                    onto[v, driven.index(morph)] = weight
            table = np.clip(curves.weights @ onto, 0.0, 1.0)
            made.append(CurveSampler(curves.times, table, np.array([names.index(m) for m in driven]), key.warp))
    return made
