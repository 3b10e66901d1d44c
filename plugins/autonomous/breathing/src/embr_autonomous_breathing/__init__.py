"""Breathing: the chest lifts, the shoulders rise and the torso fills, then all of it settles back.

As the paper's Fig. 8: one breath is the *inspire* animation (a skeletal part and the ``inspire``
morph, in parallel) played forward, then backward. Breathing in takes :data:`INHALE` of the cycle,
breathing out the rest, each with smooth starts and stops. ``breathingFrequency`` (Hz) sets the
rate and ``breathingAmplitude`` the depth: at the default 0.1 a quiet breath (the chest turns back
by 2°, the shoulders rise by 1.5°, the morph reaches 0.3); 1.0 is a heaving one. The phase is
integrated frame by frame, so a frequency ramp changes the rate without a jump.

The joints come from the character's body groups (options ``spine``, ``shoulders``, ``neck``): the
spine's upper half extends, the clavicles rise, and the neck turns the other way so the head stays
level. The morph layer yields to a script driving ``inspire``; the skeletal layers add to whatever
the body does (breathing goes on under a gesture).
"""

from __future__ import annotations

from collections.abc import Mapping

import attrs
import numpy as np

import embr_kernel as embr
from embr_kernel import Channel, Parameter, UnknownNameError
from embr_kernel.contracts.behaviour import BehaviourFrame, Layer, axis_angle, rest_axes
from embr_kernel.core.conventions import FORWARD, LEFT

INHALE = 0.4  # the fraction of a breath spent breathing in
CHEST = np.radians(20.0)  # chest extension per unit of amplitude
SHOULDERS = np.radians(15.0)  # clavicle rise per unit of amplitude
MORPH = 3.0  # inspire weight per unit of amplitude
MORPH_NAME = "inspire"


def fill(phase: float) -> float:
    """How full the lungs are (0..1) at ``phase`` (0..1) of a breath."""
    x = phase / INHALE if phase < INHALE else (1.0 - phase) / (1.0 - INHALE)
    x = min(max(x, 0.0), 1.0)
    return x * x * (3.0 - 2.0 * x)


@attrs.define(eq=False)
class Breath:
    """Breathing on one character."""

    joints: np.ndarray  # chest, clavicle and neck joints
    axes: np.ndarray  # (K, 3) local axis of each
    gains: np.ndarray  # (K,) radians per unit of amplitude × fill
    morph: np.ndarray  # the inspire morph's entry (empty if the character has none)
    phase: float = 0.0

    def update(self, frame: BehaviourFrame) -> list[Layer]:
        p = frame.parameters
        self.phase = (self.phase + frame.dt * max(p["breathingFrequency"], 0.0)) % 1.0
        depth = max(p["breathingAmplitude"], 0.0) * fill(self.phase)
        layers = []
        if len(self.joints):
            layers.append(Layer(Channel.ROTATION, self.joints, axis_angle(self.axes, self.gains * depth)))
        if len(self.morph):
            layers.append(Layer(Channel.MORPH, self.morph, [MORPH * depth], yields=True))
        return layers


@attrs.frozen
class Breathing:
    name: str = "breathing"
    parameters: tuple[Parameter, ...] = (
        Parameter("breathingFrequency", 0.35, 0.0, 3.0, unit="Hz", description="breaths per second"),
        Parameter("breathingAmplitude", 0.1, 0.0, 2.0, description="depth: 0.1 quiet, 1 heaving"),
    )
    options: Mapping[str, str] = attrs.field(
        factory=lambda: {"spine": "spine", "shoulders": "shoulders", "neck": "headNeck"}
    )

    def create(self, character, rng: np.random.Generator, options: Mapping) -> Breath:
        joints, axes, gains = [], [], []
        spine = list(character.group(options["spine"]).joints) if options["spine"] in character.groups else []
        upper = spine[len(spine) // 2 :]  # the groups list joints from the pelvis up
        for joint in upper:
            joints.append(joint)
            axes.append(rest_axes(character, [joint], LEFT)[0])
            gains.append(-CHEST / len(upper))  # about +X the body bends forward: back is negative
        if options["neck"] in character.groups:  # the head stays level
            neck = character.group(options["neck"]).joints[0]
            joints.append(neck)
            axes.append(rest_axes(character, [neck], LEFT)[0])
            gains.append(CHEST)
        if options["shoulders"] in character.groups:
            positions, _ = character.skeleton.rest_world()
            for clavicle in character.group(options["shoulders"]).joints:
                side = 1.0 if positions[clavicle][0] >= 0 else -1.0  # left is +X: about forward, it rises
                joints.append(clavicle)
                axes.append(rest_axes(character, [clavicle], FORWARD)[0])
                gains.append(side * SHOULDERS)
        morph = (
            character.layout.indices(Channel.MORPH, [MORPH_NAME])
            if MORPH_NAME in character.layout.morph_names
            else np.zeros(0, int)
        )
        if not joints and not len(morph):
            raise UnknownNameError(
                "body group",
                options["spine"],
                character.groups,
                f" (breathing needs a spine or shoulders group, or an '{MORPH_NAME}' morph)",
            )
        return Breath(np.array(joints, dtype=int), np.array(axes).reshape(-1, 3), np.array(gains), morph)


@embr.hookimpl
def register_behaviours(register):
    register(Breathing())
