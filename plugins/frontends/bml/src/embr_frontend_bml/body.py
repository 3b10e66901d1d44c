"""The body a block is compiled for: its eyes, shoulders, arm and leg lengths, where it stands,
its morphs' ranges, its resting viseme and rest pose — read off the character, never assumed.

:meth:`Body.of` measures a character on its rest pose (forward kinematics, agent space, metres) at
the EMBR joints its aliases resolve: ``leye``/``reye`` (the eyes), ``rhumerus``/``rradius``/``rhand``
and the left ones (shoulders, arm length), ``femur``/``tibia``/``foot.Right`` (leg length). What a
character lacks (no such joints, a morph it does not declare) is the reference body's, and a
morph's range the kernel's default. The lexicon is written for :data:`REFERENCE`: its hand targets
are fitted to another body about the shoulders by the ratio of arm lengths, its look-at targets
move with the eyes, its stances scale by leg length (:mod:`.locomotion`). Without a scene
(``parse``, ``embr bml compile``) a block is compiled for the reference body: targets as written.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable, Mapping
from itertools import pairwise

import attrs
import numpy as np

from embr_kernel.core import description as d
from embr_kernel.core.character import DEFAULT_MORPH_RANGE
from embr_kernel.core.speech_estimate import VISEME_OF_LETTER

from .locomotion import LEG, Ground
from .points import Point, point

#: The viseme a speech holds its marks with when its plan has none (the estimate's open vowel).
REST_VISEME = "Phonaah"
#: The stored pose arms and hands return to where the character names no rest pose.
REST_POSE = "neutral"
AHEAD = 2.0  # metres: how far in front of the eyes "straight ahead" is looked at


@attrs.frozen
class Body:
    """A character's body as compiling needs it (agent space, metres)."""

    eyes: Point  # midway between the eyes
    shoulders: tuple[Point, Point]  # right, left: the upper arms' heads
    arm: float  # shoulder to elbow to wrist
    leg: float  # hip to knee to ankle
    ground: Ground = Ground()  # where and how it stands now
    morphs: Mapping[str, tuple[float, float]] = attrs.field(factory=dict, repr=False)  # weight range by morph
    viseme: str | None = REST_VISEME  # a speech's resting viseme; None: the character has none
    rest_pose: str = REST_POSE  # the stored pose arms and hands return to

    @classmethod
    def of(cls, character, pose=None) -> Body:
        """Measured on ``character``'s rest pose (once per character); where it stands read off
        ``pose`` (default: at home)."""
        body = _measured(character)
        return body if pose is None else attrs.evolve(body, ground=Ground.of(character, pose))

    @property
    def ratio(self) -> float:
        """Its arm length over the reference's: how much farther its hands reach."""
        return self.arm / REFERENCE.arm

    @property
    def ahead(self) -> Point:
        """The point it looks at straight ahead (at home), at eye height."""
        x, y, z = self.eyes
        return (x, round(y - AHEAD, 6), z)

    def shoulder(self, side: float) -> Point:
        """The right shoulder (``side`` 1) or the left (−1)."""
        return self.shoulders[0] if side > 0 else self.shoulders[1]

    def look(self, target: Point) -> Point:
        """A look-at target written for the reference's eyes, moved with this body's: the same
        direction from its eyes."""
        if self.eyes == REFERENCE.eyes:
            return point(target)
        return point(round(t + e - r, 6) for t, e, r in zip(target, self.eyes, REFERENCE.eyes, strict=True))

    def fit(self, constraints: Iterable) -> tuple:
        """The lexicon's constraints moved to this body: hand targets about the shoulder by the arm
        ratio, look-at targets with the eyes."""
        same_arms = (self.shoulders, self.arm) == (REFERENCE.shoulders, REFERENCE.arm)
        fitted = []
        for c in constraints:
            if isinstance(c, d.PositionConstraint) and c.body_group in ("rarm", "larm") and not same_arms:
                side = 1.0 if c.body_group == "rarm" else -1.0
                old, new = REFERENCE.shoulder(side), self.shoulder(side)
                c = attrs.evolve(
                    c, target=point(n + (t - o) * self.ratio for t, o, n in zip(c.target, old, new, strict=True))
                )
            elif isinstance(c, d.LookAtConstraint):
                c = attrs.evolve(c, target=self.look(c.target))
            fitted.append(c)
        return tuple(fitted)

    def morph_range(self, morph: str) -> tuple[float, float]:
        """The weights ``morph`` takes on this character (the kernel's default range if it has no such morph)."""
        return self.morphs.get(morph, DEFAULT_MORPH_RANGE)


#: The body the built-in lexicon is written for (the default character's proportions when the
#: lexicon was made): what the hand targets, head and gaze targets and stances assume.
REFERENCE = Body(eyes=(0.0, 0.0, 0.73), shoulders=((-0.168, 0.044, 0.491), (0.168, 0.044, 0.491)), arm=0.481, leg=LEG)


@functools.lru_cache(maxsize=32)
def _measured(character) -> Body:
    """``character`` at home on its rest pose (a character is immutable: measured once)."""
    rest = character.rest_pose()
    world = character.skeleton.world(rest.rotation, rest.translation)[0]

    def at(*names: str) -> list[np.ndarray] | None:  # the joints' places, None if one is missing
        try:
            return [world[character.joint(n)] for n in names]
        except LookupError:
            return None

    def floats(p) -> Point:
        return point(float(x) for x in p)

    def length(joints) -> float:  # along the limb, joint to joint
        return float(sum(math.dist(a, b) for a, b in pairwise(joints))) if joints else 0.0

    eyes = at("leye", "reye")
    right, left = at("rhumerus", "rradius", "rhand"), at("lhumerus", "lradius", "lhand")
    legs = at("femur.Right", "tibia.Right", "foot.Right")
    arm, leg = length(right), length(legs)
    shoulders = REFERENCE.shoulders
    if right and arm > 1e-3:  # the left one mirrored where the character has no left arm
        x, y, z = floats(right[0])
        shoulders = ((x, y, z), floats(left[0]) if left else (-x, y, z))
    root = int(np.flatnonzero(character.skeleton.parents < 0)[0])
    names = {m.name for m in character.morphs}
    return Body(
        eyes=point(round(x, 6) for x in floats(np.mean(eyes, axis=0))) if eyes else REFERENCE.eyes,
        shoulders=shoulders,
        arm=arm if arm > 1e-3 else REFERENCE.arm,
        leg=leg if leg > 1e-3 else REFERENCE.leg,
        ground=Ground(pivot=floats(rest.translation[root])),
        morphs={m.name: (m.minimum, m.maximum) for m in character.morphs},
        viseme=next((v for v in (REST_VISEME, *VISEME_OF_LETTER.values()) if v in names), None),
        rest_pose=character.rest_pose_name or REST_POSE,
    )
