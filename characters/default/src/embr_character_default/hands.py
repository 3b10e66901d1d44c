"""Hand shapes: the stored poses ``hands_*`` the original scripts use, on both hands.

The figures are the project's own table (:mod:`.hand_shapes`), measured once from the original's
hand-shape BVHs by ``builder/measure_hands.py``; the right hand mirrors the left.
"""

from __future__ import annotations

from embr_kernel.core.animation import StoredPose
from embr_kernel.core.character import Character

from .hand_shapes import JOINTS, SHAPES
from .posing import both_sides, stored_pose

__all__ = ["JOINTS", "SHAPES", "hand_shape", "table"]


def table(name: str) -> dict[str, tuple[float, float, float]]:
    """A shape as EMBR-frame rotations (degrees) of the left hand's finger joints."""
    return {f"{joint}.Left": angles for joint, angles in zip(JOINTS, SHAPES[name], strict=True)}


def hand_shape(character: Character, name: str) -> StoredPose:
    """The shape ``name`` on both hands, over the bind pose."""
    return stored_pose(character, name, both_sides(table(name)))
