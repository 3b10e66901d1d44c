"""The kernel's conventions, stated once.

Every module of the kernel and every plugin follows these; nothing else in the
code base restates them.

Quaternions
    Component order **x, y, z, w** (scalar last), Hamilton product, unit length,
    the same as :class:`scipy.spatial.transform.Rotation` (``as_quat()``).
    Arrays of rotations have shape ``(..., 4)``.

Units
    Inside the kernel: **metres**, **seconds**, **radians**. Front-ends keep
    their language's units in the motion description (EMBRScript: milliseconds
    and degrees); the motion factory converts them with :func:`ms_to_seconds`
    and :func:`numpy.deg2rad`.

Agent space
    The original EMBR model space: **Z up**, the character **faces −Y**, its
    **left is +X**, origin at the pelvis, right-handed. Every position and
    direction a script gives is in this space, before the character is placed
    in the world.

Forward kinematics
    ``world_position = parent_position + parent_rotation · local_translation``
    and ``world_rotation = parent_rotation · local_rotation`` (translation first,
    as in the original SMR library).
"""

from __future__ import annotations

import numpy as np

QUATERNION_ORDER = "xyzw"
IDENTITY_QUATERNION = np.array([0.0, 0.0, 0.0, 1.0])

UP = np.array([0.0, 0.0, 1.0])
FORWARD = np.array([0.0, -1.0, 0.0])
LEFT = np.array([1.0, 0.0, 0.0])


def ms_to_seconds(ms: float) -> float:
    """Script milliseconds to kernel seconds."""
    return ms / 1000.0
