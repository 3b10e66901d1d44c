"""Writing poses in the original's joint-frame convention.

A pose here is a table ``{EMBR joint: (x, y, z)}``: rotations in degrees
about the joint's EMBR-convention axes (intrinsic X, then Y, then Z),
applied on top of a base pose. The convention (see the character's
``embr_frames``): +Y along the bone; for the spine and head +X is the
character's left and +Z forward; along the left arm and hand +Z is the back
of the hand, +X the thumb side. So on the left side +X lifts the arm
sideways, −Z lifts it forward and bends elbow and wrist forward, and −X curls
a finger; :func:`mirror` gives the right side (X kept, Y and Z negated).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from embr_kernel.core import quaternion
from embr_kernel.core.animation import StoredPose
from embr_kernel.core.character import Character

Table = Mapping[str, tuple[float, float, float]]


def mirror(table: Table) -> dict[str, tuple[float, float, float]]:
    """A left-side table for the right side (and the other way round)."""
    swaps = (
        (".Left", ".Right"),
        ("lclavicle", "rclavicle"),
        ("lhumerus", "rhumerus"),
        ("lradius", "rradius"),
        ("lhand", "rhand"),
        ("leye", "reye"),
        ("hip.Left", "hip.Right"),
    )
    out = {}
    for joint, (x, y, z) in table.items():
        other = joint
        for a, b in swaps:
            if a in joint:
                other = joint.replace(a, b)
                break
            if b in joint:
                other = joint.replace(b, a)
                break
        out[other] = (x, -y, -z)
    return out


def both_sides(table: Table) -> dict[str, tuple[float, float, float]]:
    """A table written for the left side, applied to both."""
    return {**table, **mirror(table)}


def local_rotations(character: Character, table: Table, base: np.ndarray) -> dict[int, np.ndarray]:
    """Joint index → local rotation: ``base`` turned by the table's EMBR-frame rotations."""
    joints = [character.joint(joint) for joint in table]
    if not joints:
        return {}
    c = np.array([character.embr_frame(j) for j in joints])
    delta = quaternion.from_euler("XYZ", np.array(list(table.values()), dtype=float))
    local_delta = quaternion.multiply(quaternion.multiply(c, delta), quaternion.conjugate(c))
    rotations = quaternion.normalize(quaternion.multiply(base[joints], local_delta))
    return dict(zip(joints, rotations, strict=True))


def stored_pose(character: Character, name: str, table: Table, base: np.ndarray | None = None) -> StoredPose:
    """The joints of ``table`` as a stored pose (over the bind pose unless ``base`` is given)."""
    base = character.skeleton.rest_rotation if base is None else base
    rotations = local_rotations(character, table, base)
    joints = sorted(rotations)
    joint_names = [character.skeleton.joint_names[j] for j in joints]
    return StoredPose(name, joint_names, np.array([rotations[j] for j in joints]), "embr-character-default")
