"""The root actuator: ``ROOT_CONSTRAINT`` keys move the whole body — where the pelvis is, which
way it faces, how far it leans — while the legs stand on planted feet.

Between two keys without a ``GAIT`` the root eases from one place to the next and each foot stays
where it was (a stance change: the legs bend under a lowered pelvis). With ``GAIT:WALK`` or ``RUN``
the root travels the straight line at an even pace (speeding up over the first step, slowing down
over the last) while procedural footsteps carry the feet: placed where the feet stand at the rest
pose, relative to the root, at evenly spaced points along the way; each foot swings from one
placement to the next on a low arc and is planted in between. The last step brings the feet
together. Each frame the legs are solved (``LegSolver.solve_planted``) on the root's new place,
and the pelvis dips where a leg would otherwise have to stretch beyond its rest-pose reach.

Both actuators of a track (the root's translation; the root's and legs' rotations) share one
:class:`RootPlan`, computed once per frame. They are kinematic at depth 0: sampled first among the
IK solves, so arms and look-ats solve on the body where it now stands.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable

import attrs
import numpy as np
from embr_kinematics import LegSolver

from embr_kernel import Channel, Pose
from embr_kernel.contracts.actuator import ActuatorRequest
from embr_kernel.core import description as d
from embr_kernel.core import quaternion
from embr_kernel.core.conventions import FORWARD, LEFT, UP
from embr_kernel.core.errors import EmbrError

STEP = {"WALK": 0.5, "RUN": 0.8}  # metres between successive placements of the two feet
LIFT = {"WALK": 0.07, "RUN": 0.14}  # how high a swinging foot rises, metres
TURN_STEP = math.radians(45.0)  # the most a step turns the body
FARTHEST = 1000.0  # metres from the rest place: the farthest a root key may go (a walk's steps are planned at once)
#: Where a foot stands: its ankle's position (3,) and the foot's world rotation (a quaternion).
Foot = tuple[np.ndarray, np.ndarray]

REACH = 0.99  # fraction of its length a leg may stretch (unless the rest pose stretches it more)


@attrs.frozen
class Place:
    """Where the root is: displaced ``offset`` (agent space, metres) from its rest place, turned by
    ``heading`` about the vertical and tilted forward by ``lean`` (radians)."""

    offset: np.ndarray
    heading: float = 0.0
    lean: float = 0.0

    def toward(self, other: Place, s: float) -> Place:
        turn = math.remainder(other.heading - self.heading, math.tau)
        return Place(
            self.offset + (other.offset - self.offset) * s,
            self.heading + turn * s,
            self.lean + (other.lean - self.lean) * s,
        )


def _turn(axis: np.ndarray, angle: float) -> np.ndarray:
    return np.concatenate([axis * math.sin(angle / 2.0), [math.cos(angle / 2.0)]])


def _heading(angle: float) -> np.ndarray:
    return _turn(UP, angle)


@attrs.frozen
class Step:
    """One foot's swing from ``source`` to ``goal`` (ankle positions, foot world rotations) over
    progress ``begin`` → ``end``."""

    foot: int
    begin: float
    end: float
    source: Foot
    goal: Foot
    lift: float


@attrs.frozen
class Interval:
    begin: float
    end: float
    source: Place
    goal: Place
    gait: str | None
    warp: Callable[[float], float] | None = None
    steps: int = 0

    def progress(self, u: float) -> float:
        tau = min(max((u - self.begin) / max(self.end - self.begin, 1e-9), 0.0), 1.0)
        if self.gait and self.steps:  # an even pace, speeding up over the first step, slowing over the last
            a = min(0.5, 1.0 / self.steps)
            if tau < a:
                return tau * tau / (2.0 * a * (1.0 - a))
            if tau > 1.0 - a:
                return 1.0 - (1.0 - tau) ** 2 / (2.0 * a * (1.0 - a))
            return (tau - a / 2.0) / (1.0 - a)
        if self.warp is not None:
            return float(self.warp(tau))
        return tau * tau * (3.0 - 2.0 * tau)


class RootPlan:
    """The root's path and the feet's steps over one track of ROOT_CONSTRAINT keys."""

    def __init__(self, request: ActuatorRequest):
        character = self.character = request.character
        skeleton = character.skeleton
        self.root = int(np.flatnonzero(skeleton.parents < 0)[0])
        self.keys = []
        for key in request.keys:
            c = [c for c in key.constraints if isinstance(c, d.RootConstraint)][-1]
            if (
                not all(math.isfinite(v) for v in (*c.target, c.heading, c.lean))
                or math.hypot(c.target[0], c.target[1]) > FARTHEST
                or abs(c.target[2]) > 2.0
            ):
                raise EmbrError(
                    f"ROOT_CONSTRAINT TARGET {c.target}: the root stays within {FARTHEST:g} m of its rest "
                    "place on the floor and 2 m of its height"
                )
            place = Place(np.array(c.target, dtype=float), math.radians(c.heading), math.radians(c.lean))
            self.keys.append((key.at, key.held_until, place, c.gait, key.warp))
        self.legs = [
            LegSolver(character, g) for g, chain in sorted(character.chains.items()) if chain.solver == "analytic-leg"
        ]
        rest = character.rest_pose()
        self.rest_translation = rest.translation[self.root].copy()
        self.rest_rotation = rest.rotation[self.root].copy()
        position, world = skeleton.world(rest.rotation, rest.translation)
        self.ankles = [leg.model.path[leg.wrist] for leg in self.legs]
        self.hips = [leg.model.path[leg.shoulder] for leg in self.legs]
        floor = np.array([position[self.root][0], position[self.root][1], 0.0])
        #: each foot at the rest pose: ankle relative to the root's floor point, and its world rotation
        self.home = [(position[a] - floor, world[a]) for a in self.ankles]
        self.length: list[float] = []  # how far each leg may stretch, hip to ankle (metres)
        for leg, hip, ankle in zip(self.legs, self.hips, self.ankles, strict=True):
            knee = leg.model.path[leg.elbow]
            length = float(
                np.linalg.norm(position[hip] - position[knee]) + np.linalg.norm(position[knee] - position[ankle])
            )
            self.length.append(max(REACH, float(np.linalg.norm(position[hip] - position[ankle])) / length) * length)
        self.driven = np.array(sorted({self.root, *(int(j) for leg in self.legs for j in leg.driven)}))
        self.start = Place(np.zeros(3))
        self.planted: list[Foot] = []  # each foot where it stands at activation
        self.intervals: list[Interval] = []
        self.steps: list[Step] = []
        self._by_foot: list[tuple[list[Step], list[float]]] = []  # each foot's steps and when they begin
        self._cache: tuple | None = None

    # -- planning, at activation -----------------------------------------------------------------
    def begin(self, pose: Pose) -> None:
        skeleton = self.character.skeleton
        offset = pose.translation[self.root] - self.rest_translation
        start = Place(offset, *quaternion.heading_and_lean(pose.rotation[self.root], self.rest_rotation))
        position, world = skeleton.world(pose.rotation, pose.translation)
        feet = [(position[a].copy(), world[a].copy()) for a in self.ankles]
        root_rotation = self._rotation(start)
        self.hip_offsets = [
            quaternion.rotate(quaternion.conjugate(root_rotation), position[h] - position[self.root]) for h in self.hips
        ]
        self.start, self.planted, self.intervals, self.steps = start, feet, [], []
        previous, at = start, 0.0
        for key_at, until, place, gait, warp in self.keys:
            interval = Interval(at, key_at, previous, place, gait, warp)
            if gait:
                interval, feet = self._plan_steps(interval, gait, feet)
            self.intervals.append(interval)
            previous, at = place, until
        by_foot = [[s for s in self.steps if s.foot == f] for f in range(len(self.legs))]
        self._by_foot = [(steps, [s.begin for s in steps]) for steps in by_foot]
        self._cache = None

    def _placement(self, foot: int, place: Place) -> Foot:
        """Where ``foot`` stands when the root is at ``place``: as at the rest pose, turned with it."""
        ankle, rotation = self.home[foot]
        turn = _heading(place.heading)
        floor = np.array([self.rest_translation[0] + place.offset[0], self.rest_translation[1] + place.offset[1], 0.0])
        return floor + quaternion.rotate(turn, ankle), quaternion.multiply(turn, rotation)

    def _plan_steps(self, interval: Interval, gait: str, feet: list[Foot]) -> tuple[Interval, list[Foot]]:
        source, goal = interval.source, interval.goal
        distance = float(np.linalg.norm((goal.offset - source.offset)[:2]))
        turn = abs(math.remainder(goal.heading - source.heading, math.tau))
        gaps = max(math.ceil(distance / STEP[gait] - 1e-9), math.ceil(turn / TURN_STEP - 1e-9))
        if gaps == 0 or not self.legs:
            return interval, feet
        count = gaps + 1  # the last brings the trailing foot beside the other
        span = (interval.end - interval.begin) / count
        sides = [float(np.dot(home[0], LEFT)) for home in self.home]
        turning_left = math.remainder(goal.heading - source.heading, math.tau) > 0 and distance < 0.5 * STEP[gait]
        foot = int(np.argmax(sides) if turning_left else np.argmin(sides))
        feet = list(feet)
        for k in range(count):
            f = foot if len(self.legs) < 2 else (foot + k) % len(self.legs)
            target = self._placement(f, source.toward(goal, min(1.0, (k + 1) / gaps)))
            begin = interval.begin + k * span
            self.steps.append(Step(f, begin, begin + span, feet[f], target, LIFT[gait]))
            feet[f] = target
        return attrs.evolve(interval, steps=count), feet

    # -- sampling, each frame ---------------------------------------------------------------------
    def _place(self, u: float) -> Place:
        place = self.start
        for interval in self.intervals:
            if u < interval.begin:
                break
            place = interval.source.toward(interval.goal, interval.progress(u))
        return place

    def _rotation(self, place: Place) -> np.ndarray:
        tilt = quaternion.multiply(_heading(place.heading), _turn(LEFT, place.lean))
        return quaternion.multiply(tilt, self.rest_rotation)

    def _feet(self, u: float, planted: list[Foot]) -> list[Foot]:
        """Each foot at progress ``u``: planted where its last step put it, or on its swing."""
        feet = list(planted)
        for foot, (steps, begins) in enumerate(self._by_foot):
            k = bisect.bisect_right(begins, u) - 1  # its last step begun
            if k < 0:
                continue
            step = steps[k]
            if u >= step.end:
                feet[foot] = step.goal
                continue
            phase = (u - step.begin) / max(step.end - step.begin, 1e-9)
            s = phase * phase * (3.0 - 2.0 * phase)
            ankle = step.source[0] + (step.goal[0] - step.source[0]) * s + UP * step.lift * math.sin(math.pi * phase)
            feet[step.foot] = (ankle, quaternion.slerp(step.source[1], step.goal[1], s))
        return feet

    def sample(self, u: float, pose: Pose) -> tuple[np.ndarray, np.ndarray]:
        """(root translation, rotations of :attr:`driven`) at progress ``u`` on ``pose``."""
        if self._cache is not None and self._cache[0] == u and self._cache[1] is pose:
            return self._cache[2]
        place = self._place(u)
        rotation = self._rotation(place)
        translation = self.rest_translation + place.offset
        if self.legs:
            feet = self._feet(u, self.planted)
            translation = translation - UP * self._dip(translation, rotation, feet)
            local = pose.rotation.copy()
            moved = pose.translation.copy()
            local[self.root], moved[self.root] = rotation, translation
            knees = quaternion.rotate(_heading(place.heading), FORWARD)[None]  # forward, level: not leant
            for leg, (ankle, foot) in zip(self.legs, feet, strict=True):
                local = leg.solve_planted(
                    local[None], ankle[None], quaternion.to_matrix(foot)[None], moved[None], knees
                ).rotation[0]
            rotations = local[self.driven]
        else:
            rotations = rotation[None]
        self._cache = (u, pose, (translation, rotations))
        return self._cache[2]

    def _dip(self, translation: np.ndarray, rotation: np.ndarray, feet: list) -> float:
        """How far the pelvis must come down for every leg to reach its foot."""
        dip = 0.0
        for offset, length, (ankle, _) in zip(self.hip_offsets, self.length, feet, strict=True):
            v = translation + quaternion.rotate(rotation, offset) - ankle
            if np.linalg.norm(v) > length:
                height = math.sqrt(max(length**2 - float(v[0] ** 2 + v[1] ** 2), 0.0))
                dip = max(dip, float(v[2]) - height)
        return dip


class RootTranslation:
    channel = Channel.TRANSLATION
    kinematic = True
    depth = 0

    def __init__(self, plan: RootPlan):
        self.plan, self.indices = plan, np.array([plan.root])

    def begin(self, pose: Pose) -> None:
        pass  # the rotation actuator plans (it is begun first)

    def sample(self, u: float, pose: Pose) -> np.ndarray:
        return self.plan.sample(u, pose)[0][None]


class RootRotation:
    channel = Channel.ROTATION
    kinematic = True
    depth = 0

    def __init__(self, plan: RootPlan):
        self.plan, self.indices = plan, plan.driven

    def begin(self, pose: Pose) -> None:
        self.plan.begin(pose)

    def sample(self, u: float, pose: Pose) -> np.ndarray:
        return self.plan.sample(u, pose)[1]


def create(request: ActuatorRequest) -> list:
    plan = RootPlan(request)
    return [RootRotation(plan), RootTranslation(plan)]
