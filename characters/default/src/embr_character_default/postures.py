"""Body postures written by the project: the neutral standing rest pose (arms down) and the
stored poses the original scripts use (``default``, ``joy``, ``fear``, ``shy``, ``shame2``).

Tables are EMBR-frame rotations in degrees (see :mod:`.posing`) over the neutral pose; arm rows
are written for the left side and mirrored.
"""

from __future__ import annotations

import numpy as np

from embr_kernel.core.character import Character

from . import hands
from .posing import both_sides, local_rotations, stored_pose

#: From the avatar's A-pose (bind pose) to standing with the arms down, palms toward the thighs,
#: fingers relaxed, feet under the hips.
NEUTRAL = {
    **both_sides(
        {
            "lclavicle": (-4, 0, 0),
            "lhumerus": (-37, 0, 0),
            "lradius": (0, 0, 33),
            "lhand": (0, 0, 0),
            "femur.Left": (-6, 0, 0),
            "foot.Left": (6, 0, 0),
        }
    ),
    **both_sides(hands.table("hands_open-relaxed")),
}

#: Arms held out horizontally, palms down, from the A-pose: the rest pose of most motion capture
#: (a reference for retargeting with frames="rest").
TPOSE = both_sides({"lclavicle": (-8, 0, 0), "lhumerus": (56, 0, 0), "lradius": (0, 0, 43), "lhand": (0, 0, 0)})

POSTURES = {
    "default": {},
    "joy": {
        "spine3": (-4, 0, 0),
        "spine4": (-4, 0, 0),
        "neck": (-4, 0, 0),
        "head": (-8, 0, 0),
        **both_sides({"lclavicle": (6, 0, 0), "lhumerus": (22, 0, -15), "lradius": (0, -30, -35), "lhand": (10, 0, 0)}),
    },
    "fear": {
        "spine2": (6, 0, 0),
        "spine3": (6, 0, 0),
        "neck": (-12, 0, 0),
        "head": (10, 0, 0),
        **both_sides(
            {"lclavicle": (18, 0, -6), "lhumerus": (-4, 20, -35), "lradius": (0, -40, -110), "lhand": (-20, 0, 0)}
        ),
    },
    "shy": {
        "spine4": (4, 0, 0),
        "neck": (12, 0, 6),
        "head": (18, -8, 10),
        **both_sides(
            {"lclavicle": (8, 0, -8), "lhumerus": (-8, 25, -25), "lradius": (0, -30, -55), "lhand": (-10, 0, 0)}
        ),
    },
    "shame2": {
        "spine2": (6, 0, 0),
        "spine3": (8, 0, 0),
        "spine4": (6, 0, 0),
        "neck": (18, 0, 0),
        "head": (25, 0, 0),
        **both_sides({"lclavicle": (-6, 0, -10), "lhumerus": (-6, 15, -12), "lradius": (0, 0, -15)}),
    },
}


def neutral_rotations(character: Character) -> np.ndarray:
    """All local rotations of the neutral standing pose."""
    rotation = character.skeleton.rest_rotation.copy()
    for j, q in local_rotations(character, NEUTRAL, character.skeleton.rest_rotation).items():
        rotation[j] = q
    return rotation


def neutral(character: Character, name: str = "neutral"):
    return stored_pose(character, name, NEUTRAL)


def tpose(character: Character, name: str = "tpose"):
    return stored_pose(character, name, TPOSE)


def posture(character: Character, name: str):
    """A posture over the neutral pose; it covers every joint the neutral pose or the table turns."""
    table = {**{j: (0.0, 0.0, 0.0) for j in NEUTRAL}, **POSTURES[name]}
    return stored_pose(character, name, table, neutral_rotations(character))
