"""Hand shapes written by the project: the stored poses ``hands_*`` the original scripts use.

Each shape gives, per finger, its spread (degrees away from the middle finger) and the flexion of
its three joints (MCP, PIP, DIP; for the thumb: CMC, MCP, IP); positive flexion curls toward the
palm. The shapes apply to both hands.
"""

from __future__ import annotations

from embr_kernel.character import Character

from .posing import both_sides, stored_pose

FINGERS = ("thumb", "index", "middle", "ring", "little")
_JOINTS = {"thumb": ("1Cp", "1Mcp", "1Prox"), "index": ("2Mcp", "2Prox", "2Dist"),
           "middle": ("3Mcp", "3Prox", "3Dist"), "ring": ("4Mcp", "4Prox", "4Dist"),
           "little": ("5Mcp", "5Prox", "5Dist")}
#: Spread turns the first joint about the back-of-hand axis, away from the middle finger.
_SPREAD_SIGN = {"thumb": -1, "index": -1, "middle": 0, "ring": 1, "little": 1}

#: shape → finger → (spread, flexion of joint 1, 2, 3), degrees.
SHAPES = {
    "hands_open-straight": {f: (0, 0, 0, 0) for f in FINGERS},
    "hands_open-relaxed": {"thumb": (5, 10, 10, 10), "index": (2, 12, 18, 8), "middle": (0, 15, 22, 10),
                           "ring": (2, 18, 26, 12), "little": (4, 22, 30, 14)},
    "hands_open-spread": {"thumb": (35, 0, 0, 0), "index": (14, -5, 0, 0), "middle": (0, -5, 0, 0),
                          "ring": (12, -5, 0, 0), "little": (24, -5, 0, 0)},
    "hands_fist": {"thumb": (-10, 35, 45, 35), "index": (0, 85, 100, 60), "middle": (0, 88, 100, 60),
                   "ring": (0, 90, 100, 60), "little": (0, 92, 100, 60)},
    "hands_index": {"thumb": (-10, 35, 40, 30), "index": (0, 0, 0, 0), "middle": (0, 85, 100, 60),
                    "ring": (0, 88, 100, 60), "little": (0, 90, 100, 60)},
    "hands_purse": {"thumb": (-15, 40, 20, 15), "index": (-6, 45, 30, 15), "middle": (0, 45, 30, 15),
                    "ring": (-6, 45, 30, 15), "little": (-12, 45, 30, 15)},
    "hands_claw": {"thumb": (15, 20, 25, 40), "index": (8, 10, 70, 60), "middle": (0, 10, 70, 60),
                   "ring": (8, 10, 70, 60), "little": (14, 10, 70, 60)},
    "hands_ring": {"thumb": (0, 35, 25, 20), "index": (0, 45, 60, 30), "middle": (0, 5, 5, 0),
                   "ring": (4, 5, 5, 0), "little": (8, 5, 5, 0)},
    "hands_thumbUp": {"thumb": (10, 0, 0, 0), "index": (0, 85, 100, 60), "middle": (0, 88, 100, 60),
                      "ring": (0, 90, 100, 60), "little": (0, 92, 100, 60)},
}


def table(shape: dict[str, tuple[float, float, float, float]]) -> dict[str, tuple[float, float, float]]:
    """A shape as EMBR-frame rotations of the left hand's finger joints."""
    rows = {}
    for finger, (spread, *flexion) in shape.items():
        for k, (joint, bend) in enumerate(zip(_JOINTS[finger], flexion)):
            rows[f"{joint}.Left"] = (-bend, 0.0, _SPREAD_SIGN[finger] * spread if k == 0 else 0.0)
    return rows


def hand_shape(character: Character, name: str):
    return stored_pose(character, name, both_sides(table(SHAPES[name])))
