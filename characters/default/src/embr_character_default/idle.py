"""Idle clips written by the project, for the clip names the original scripts use
(``poseNeutral``, ``idle2``, ``idle3``, ``idle4``, ``idle6``), and the ``inspire`` morph clip the
configuration's compound ``breathing`` is made of (paper, Fig. 8).

Each idle clip is a list of (time in seconds, posture table over the neutral pose); samples in
between are interpolated by the engine. The clips start and end in the neutral pose so they loop.
"""

from __future__ import annotations

import numpy as np

from embr_kernel.core.animation import Clip
from embr_kernel.core.character import Character

from .posing import Table, both_sides, local_rotations
from .postures import NEUTRAL, neutral_rotations

KEYS: dict[str, list[tuple[float, Table]]] = {
    "poseNeutral": [(0.0, {}), (0.04, {})],
    # a slow weight shift with the head following
    "idle2": [
        (0.0, {}),
        (2.0, {"spine1": (0, 0, 3), "spine3": (0, 2, -2), "neck": (0, 4, 0), "head": (2, 6, 2)}),
        (4.0, {}),
        (6.0, {"spine1": (0, 0, -3), "spine3": (0, -2, 2), "neck": (0, -4, 0), "head": (2, -6, -2)}),
        (8.0, {}),
    ],
    # looking around
    "idle3": [
        (0.0, {}),
        (1.5, {"neck": (0, 12, 0), "head": (-2, 18, 0)}),
        (3.0, {"neck": (0, 12, 0), "head": (-2, 18, 0)}),
        (4.5, {"neck": (0, -10, 0), "head": (4, -16, 2)}),
        (6.0, {"neck": (0, -10, 0), "head": (4, -16, 2)}),
        (7.5, {}),
    ],
    # a small shrug and settle
    "idle4": [
        (0.0, {}),
        (1.0, both_sides({"lclavicle": (12, 0, 0), "lhumerus": (0, 6, 0)}) | {"head": (-3, 0, 4)}),
        (1.8, both_sides({"lclavicle": (12, 0, 0), "lhumerus": (0, 6, 0)}) | {"head": (-3, 0, 4)}),
        (3.0, {}),
        (5.0, {}),
    ],
    # hands brought together in front, then let go
    "idle6": [
        (0.0, {}),
        (1.5, both_sides({"lhumerus": (-4, 20, -18), "lradius": (0, -40, -60)})),
        (4.5, both_sides({"lhumerus": (-4, 22, -20), "lradius": (0, -40, -62)}) | {"head": (4, 0, 0)}),
        (6.0, {}),
    ],
}


def idle_clip(character: Character, name: str) -> Clip:
    keys = KEYS[name]
    neutral = neutral_rotations(character)
    names = sorted({j for _, table in keys for j in table} | set(NEUTRAL))
    joints = sorted(character.joint(n) for n in names)
    frames = []
    for _, table in keys:
        rotation = neutral.copy()
        for j, q in local_rotations(character, table, neutral).items():
            rotation[j] = q
        frames.append(rotation[joints])
    joint_names = [character.skeleton.joint_names[j] for j in joints]
    return Clip(name, [t for t, _ in keys], joint_names, np.array(frames), source="embr-character-default")


def inspire_clip(character: Character, name: str = "inspire") -> Clip:
    """The ``inspire`` morph from 0 to 1 over 1.4 s, easing in and out."""
    times = np.linspace(0.0, 1.4, 15)
    weight = 0.5 - 0.5 * np.cos(np.pi * times / times[-1])
    morph_names = ["inspire"]
    return Clip(name, times, morph_names=morph_names, morph=weight[:, None], source="embr-character-default")
