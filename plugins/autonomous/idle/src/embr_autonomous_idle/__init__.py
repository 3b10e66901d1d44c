"""Idle motion: a slow weight shift from foot to foot and a gentle sway of spine and head.

A waiting person is never still: the hips drift over one foot and back (``weightShift``, in cm,
default 1.5, with the pelvis rolling with it and the spine rolling back so the torso stays
upright), and the spine and head sway by a degree or so (``swayAmplitude``, degrees). Both follow
smooth noise (:class:`SmoothNoise`: random values every few seconds, joined by Catmull–Rom
curves), so the motion never repeats and never jerks; the generator is the behaviour's own,
so a bake with the same seed is the same.

The feet stay planted: the legs (options ``legs``) are solved with ``embr-kinematics``' two-bone
leg IK so each ankle keeps its scripted place and the foot its orientation. Solving a leg costs
about a millisecond, so the legs are solved every :data:`LEG_STEP` seconds, one step ahead, and
their rotation offsets interpolated between (the pelvis moves a fraction of a millimetre in a step).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import attrs
import numpy as np
from embr_kinematics import LegSolver

import embr_kernel as embr
from embr_kernel import Channel, Parameter, UnknownNameError
from embr_kernel.contracts.behaviour import BehaviourFrame, Layer, axis_angle, rest_axes
from embr_kernel.core import quaternion
from embr_kernel.core.conventions import FORWARD, LEFT, UP

LEG_STEP = 0.5  # seconds between leg solves
SHIFT_PERIOD, SWAY_PERIOD = 4.0, 2.5  # seconds between the noise's random values
ROLL = math.radians(1.2)  # pelvis roll per unit of weight shift noise
DIP = 0.002  # metres the pelvis lowers at a full shift (the far leg must reach)


#: Catmull–Rom: the value at u in [0, 1] between knots p1 and p2 is [1, u, u², u³] · CATMULL_ROM · [p0 p1 p2 p3].
CATMULL_ROM = 0.5 * np.array([[0, 2, 0, 0], [-1, 0, 1, 0], [2, -5, 4, -1], [-1, 3, -3, 1]], dtype=float)


@attrs.define(eq=False)
class SmoothNoise:
    """``channels`` smooth random signals in about [−1, 1]: uniform values every ``period``
    seconds from the first time asked, joined by Catmull–Rom curves (continuous velocity)."""

    rng: np.random.Generator
    channels: int
    period: float
    start: float | None = None
    knots: np.ndarray = attrs.field(factory=lambda: np.zeros((0, 0)))

    def __call__(self, t: float) -> np.ndarray:
        if self.start is None:
            self.start = t
        x = max(t - self.start, 0.0) / self.period
        i = int(x)
        if len(self.knots) < i + 4:  # drawn in order, so any frame rate gives the same signal
            more = self.rng.uniform(-1.0, 1.0, (max(i + 4 - len(self.knots), 16), self.channels))
            self.knots = more if not len(self.knots) else np.concatenate([self.knots, more])
        u = x - i
        return np.array([1.0, u, u * u, u * u * u]) @ CATMULL_ROM @ self.knots[i : i + 4]


@attrs.define(eq=False)
class Idle:
    """Idle motion on one character."""

    root: int
    spine: np.ndarray  # spine joints, pelvis up
    spine_axes: np.ndarray  # (S, 3, 3): each joint's local up, left and forward axes
    head: np.ndarray  # neck and head joints
    head_axes: np.ndarray  # (H, 3, 3)
    root_forward: np.ndarray  # (3,) forward in the root's frame
    legs: list[LegSolver]
    shift: SmoothNoise
    sway: SmoothNoise
    leg_joints: np.ndarray = attrs.field(init=False)
    sway_joints: np.ndarray = attrs.field(init=False)
    sway_axes: np.ndarray = attrs.field(init=False)
    origin: float | None = None  # the first frame's time: leg steps count from it
    solved: tuple[int, np.ndarray, np.ndarray] | None = None  # (step, offsets at its start, at its end)

    def __attrs_post_init__(self) -> None:
        self.sway_joints = np.concatenate([self.spine, self.head])
        self.sway_axes = np.concatenate([self.spine_axes, self.head_axes])
        self.leg_joints = np.concatenate([leg.driven for leg in self.legs]) if self.legs else np.zeros(0, int)

    def update(self, frame: BehaviourFrame) -> list[Layer]:
        t, p = frame.time, frame.parameters
        shift_cm, sway_deg = max(p["weightShift"], 0.0), max(p["swayAmplitude"], 0.0)
        layers = []
        if sway_deg > 0.0:
            sway = self.sway(t) * math.radians(sway_deg)  # 3 spine axes, 2 head axes
            layers.append(self._sway(sway))
        if shift_cm > 0.0:
            pelvis, roll = self._pelvis(t, shift_cm)
            layers.append(Layer(Channel.TRANSLATION, [self.root], pelvis[None]))
            layers.append(Layer(Channel.ROTATION, [self.root], axis_angle(self.root_forward, roll)[None]))
            if len(self.spine):  # the spine rolls back: the hips tilt, the torso stays upright
                layers.append(Layer(Channel.ROTATION, self.spine[:1], axis_angle(self.spine_axes[0, 2], -roll)[None]))
            if self.legs:
                layers.append(Layer(Channel.ROTATION, self.leg_joints, self._legs(frame, shift_cm)))
        return layers

    def _pelvis(self, t: float, shift_cm: float) -> tuple[np.ndarray, float]:
        n = float(self.shift(t)[0])
        return np.array([shift_cm / 100.0 * n, 0.0, -DIP * n * n * shift_cm / 1.5]), ROLL * n * shift_cm / 1.5

    def _sway(self, sway: np.ndarray) -> Layer:
        """Yaw, pitch and roll shared out over the spine; yaw and pitch over neck and head."""
        spine, head = len(self.spine), max(len(self.head), 1)
        angles = np.concatenate(
            [
                np.tile([sway[0], 0.5 * sway[1], 0.5 * sway[2]], (spine, 1)) / max(spine, 1),
                np.tile([1.5 * sway[3], sway[4], 0.0], (len(self.head), 1)) / head,
            ]
        )
        turns = axis_angle(self.sway_axes, angles)  # (K, 3, 4): about up, left, forward
        rotation = quaternion.multiply(quaternion.multiply(turns[:, 0], turns[:, 1]), turns[:, 2])
        return Layer(Channel.ROTATION, self.sway_joints, rotation)

    def _legs(self, frame: BehaviourFrame, shift_cm: float) -> np.ndarray:
        """The legs' rotation offsets that keep the feet where the script has them: solved at
        each step's start and end, interpolated between."""
        if self.origin is None:
            self.origin = frame.time
        step = int((frame.time - self.origin) // LEG_STEP)
        if self.solved is None or step != self.solved[0]:
            at = self.origin + step * LEG_STEP
            before = (
                self.solved[2]
                if self.solved is not None and step == self.solved[0] + 1
                else self._solve(frame, at, shift_cm)
            )
            self.solved = (step, before, self._solve(frame, at + LEG_STEP, shift_cm))
        step, before, after = self.solved
        return quaternion.slerp(before, after, (frame.time - self.origin) / LEG_STEP - step)

    def _solve(self, frame: BehaviourFrame, at: float, shift_cm: float) -> np.ndarray:
        position, world = frame.world()
        pelvis, roll = self._pelvis(at, shift_cm)
        rotation = frame.pose.rotation.copy()
        translation = frame.pose.translation.copy()
        translation[self.root] += pelvis
        rotation[self.root] = quaternion.multiply(rotation[self.root], axis_angle(self.root_forward, roll))
        for leg in self.legs:
            ankle = leg.model.path[leg.wrist]
            solved = leg.solve_planted(
                rotation[None], position[ankle][None], quaternion.to_matrix(world[ankle])[None], translation[None]
            )
            rotation = solved.rotation[0]
        original = frame.pose.rotation[self.leg_joints]
        return quaternion.multiply(quaternion.conjugate(original), rotation[self.leg_joints])


@attrs.frozen
class IdleMotion:
    name: str = "idle"
    parameters: tuple[Parameter, ...] = (
        Parameter("weightShift", 1.5, 0.0, 10.0, unit="cm", description="how far the hips drift over a foot"),
        Parameter("swayAmplitude", 1.0, 0.0, 10.0, unit="°", description="spine and head sway"),
    )
    options: Mapping[str, object] = attrs.field(
        factory=lambda: {"legs": ["lleg", "rleg"], "spine": "spine", "neck": "headNeck"}
    )

    def create(self, character, rng: np.random.Generator, options: Mapping) -> Idle:
        skeleton = character.skeleton
        root = int(np.flatnonzero(skeleton.parents < 0)[0])
        legs = [LegSolver(character, g) for g in options["legs"] if g in character.chains]
        if not legs and options["spine"] not in character.groups:
            raise UnknownNameError(
                "body group", options["spine"], character.groups, " (idle motion needs leg chains or a spine group)"
            )
        spine = np.array(
            character.group(options["spine"]).joints if options["spine"] in character.groups else [], dtype=int
        )
        head = np.array(
            character.group(options["neck"]).joints[:2] if options["neck"] in character.groups else [], dtype=int
        )

        def axes(joints: np.ndarray) -> np.ndarray:
            return (
                np.stack([rest_axes(character, joints, a) for a in (UP, LEFT, FORWARD)], axis=1)
                if len(joints)
                else np.zeros((0, 3, 3))
            )

        shift_rng, sway_rng = rng.spawn(2)
        return Idle(
            root,
            spine,
            axes(spine),
            head,
            axes(head),
            rest_axes(character, [root], FORWARD)[0],
            legs,
            SmoothNoise(shift_rng, 1, SHIFT_PERIOD),
            SmoothNoise(sway_rng, 5, SWAY_PERIOD),  # 3 spine axes, 2 head axes
        )


@embr.hookimpl
def register_behaviours(register):
    register(IdleMotion())
