"""The scheduler of one character instance: which segments run at a time, and the pose they make.

Each frame at time t:

1. segments whose start has come are begun on the pose shown last (so motion starts from
   wherever the body is; one that started between two frames on the pose at its start, so the key
   pose before it is met); segments past their end leave their final values in the **held pose**
   (as the original's poses persisted) unless they faded out, which returns them to what is
   underneath;
2. the non-kinematic segments contribute; each channel's blend policy folds them onto the held pose;
3. kinematic segments (IK) are sampled on that pose, spine before arms (``depth``), each on the
   pose the previous ones made, so a hand target holds against what the rest of the body does;
4. everything is blended once more in priority order: kinematic segments over the others on
   their joints, ``asap`` sequences over both: the **scripted pose**;
5. the autonomous behaviours see the scripted pose and lay their layers on top
   (:mod:`embr_kernel.contracts.behaviour`): the pose shown.

Segments begin on, and leave their values in, the scripted pose: a behaviour's layer (a breath,
a blink) is never baked into the held pose.

What plugins hand over is checked here, at the boundary: a behaviour, actuator or third-party
blend policy that raises, returns what its contract does not allow, or hands over an index
outside the pose, a NaN, an infinity or a zero quaternion is stopped on this character — the
behaviour removed for the run, the policy replaced by ``priority`` for the run, the segment the
actuator drives dropped — and reported once in :attr:`Scheduler.failures`, naming its plugin;
nothing it made reaches a pose.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence

import attrs
import numpy as np

from embr_kernel.contracts.behaviour import (
    ENABLE_FADE,
    IDLE_INTENSITY,
    Behaviour,
    BehaviourFrame,
    Layer,
    apply_layers,
    layers_problem,
    stage_of,
)
from embr_kernel.contracts.blending import (
    BlendPolicy,
    Contribution,
    PriorityOverride,
    WeightedBlend,
    blend_pose,
    entries_problem,
    mix,
)
from embr_kernel.contracts.segment import Segment
from embr_kernel.core.pose import Channel, Pose
from embr_kernel.engine.checked_policy import CheckedPolicy
from embr_kernel.plugin_system.plugins import owner_of

_Scaled = tuple[Layer, float]  # a behaviour's layer and its scale (idle intensity × enable weight)


@attrs.define(eq=False)
class Running:
    segment: Segment
    sequence: int
    order: int
    begun: bool = False
    superseded_at: float | None = None  # a later segment of its sequence covers it fully from then on
    stopping: tuple[float, float] | None = None  # (from, fade): an interrupted sequence fading out
    kinematic: bool = attrs.field(init=False)
    depth: int = attrs.field(init=False)

    def __attrs_post_init__(self) -> None:
        actuators = self.segment.actuators
        self.kinematic = any(a.kinematic for a in actuators)  # declared: the factory checked each actuator
        self.depth = min((a.depth for a in actuators), default=0)


@attrs.define(eq=False)
class RunningBehaviour:
    name: str
    behaviour: Behaviour
    enabled: bool = True
    weight: float = 1.0  # fades to 0 or 1 over ENABLE_FADE seconds when switched
    stage: str = attrs.field(init=False)

    def __attrs_post_init__(self) -> None:
        self.stage = stage_of(self.behaviour)  # read once, as the behaviour declares it


class Scheduler:
    def __init__(
        self,
        rest: Pose,
        behaviours: Mapping[str, Behaviour],
        policies: Mapping[Channel, BlendPolicy],
        character=None,
        disabled: Sequence[str] = (),
    ):
        self.held = rest.copy()  # the underlying pose: rest plus what ended segments left
        self.scripted = rest.copy()  # the last frame's pose before behaviours
        self.shown = rest.copy()  # the last frame's pose
        self.character = character
        self.behaviours = {
            name: RunningBehaviour(name, b, name not in disabled, float(name not in disabled))
            for name, b in behaviours.items()
        }
        self.failures: list[str] = []  # plugins stopped at the boundary, one line each (the engine reports them)
        self.policies = {
            channel: policy
            if type(policy) in (PriorityOverride, WeightedBlend)  # the built-ins
            else CheckedPolicy(policy, self.failures)
            for channel, policy in policies.items()
        }
        self.segments: list[Running] = []
        self.events: list[str] = []  # named events for the behaviours' next frame
        self._refused: set[tuple[type, str]] = set()  # actuator classes (and channels) already reported
        self.time: float | None = None
        self._last: float | None = None  # the last frame's time
        self._previous: dict[str, Pose | None] = {"body": None, "gaze": None}  # what each stage saw last
        self._driven: Mapping[Channel, np.ndarray] = {}
        self._events: tuple[str, ...] = ()
        self.dt, self.idle = 0.0, 1.0
        self.parameters: dict[str, float] = {}
        self.ranges: dict[Channel, tuple[np.ndarray, np.ndarray]] = {}  # scalar channels' (minimum, maximum)
        if character is not None:
            self.ranges[Channel.MORPH] = (
                np.array([m.minimum for m in character.morphs]),
                np.array([m.maximum for m in character.morphs]),
            )
            self.ranges[Channel.SHADER] = (
                np.array([p.minimum for p in character.shaders]),
                np.array([p.maximum for p in character.shaders]),
            )

    def add(self, segment: Segment, sequence: int, order: int) -> None:
        self.segments.append(Running(segment, sequence, order))

    def busy_until(self) -> float:
        return max((r.stopping[0] + r.stopping[1] if r.stopping else r.segment.end for r in self.segments), default=0.0)

    def residual(self, sequence: int, at: float) -> float | None:
        """What the IK left unmet (metres, the largest over its body groups) at the key pose of
        ``sequence`` due at engine time ``at``; None where no actuator solves one then."""
        found = []
        for running in self.segments:
            segment = running.segment
            if running.sequence != sequence or not segment.start - 1e-9 <= at <= segment.reach + 1e-9:
                continue
            u = (at - segment.start) / (segment.reach - segment.start) if segment.reach > segment.start else 1.0
            try:
                found += [
                    float(r) for a in segment.actuators if hasattr(a, "residual") and (r := a.residual(u)) is not None
                ]
            except Exception as error:  # a plugin's bug: that segment stops, the character goes on
                self._refuse(running, f"residual() raised {error!r}")
        found = [r for r in found if np.isfinite(r)]
        return max(found) if found else None

    def cancel(self) -> list[int]:
        """Remove every segment (a TIME_RESET), leaving the body where it is now; returns the
        sequences that had not ended."""
        self.held = self.scripted.copy()
        cancelled = sorted({r.sequence for r in self.segments})
        self.segments.clear()
        return cancelled

    def stop(self, sequences, t: float, fade: float) -> None:
        """Interrupt ``sequences`` gracefully: from ``t`` their segments fade out over ``fade``
        seconds back to what is underneath, then go; segments not yet begun are dropped."""
        wanted = set(sequences)
        self.segments = [r for r in self.segments if r.sequence not in wanted or r.begun]
        for running in self.segments:
            if running.sequence in wanted and running.stopping is None:
                running.stopping = (t, max(fade, 1e-6))

    def frame(self, t: float) -> Pose:
        if any(r.stopping and t >= r.stopping[0] + r.stopping[1] for r in self.segments):
            self.segments = [r for r in self.segments if not (r.stopping and t >= r.stopping[0] + r.stopping[1])]
        self._begin_due(t)
        if any(r.superseded_at is not None and t >= r.superseded_at for r in self.segments):
            self.segments = [r for r in self.segments if r.superseded_at is None or t < r.superseded_at]
        ended = [r for r in self.segments if r.begun and t > r.segment.end and r.stopping is None]
        self.segments = [r for r in self.segments if not (r.stopping and t > r.segment.end)]  # faded: gone
        if ended:
            self._settle(ended)
            self.segments = [r for r in self.segments if r not in ended]
        active = [r for r in self.segments if r.begun]
        contributions: list[Contribution] = []
        kinematic = []
        for running in active:
            if running.kinematic:
                kinematic.append(running)
            else:
                contributions += _faded(running, t, self._contributions(running, t, self.scripted))
        pose = blend_pose(self.held, contributions, self.policies)
        body = self._body_layers(t, pose, contributions) if self.behaviours else []
        if kinematic:
            solved: list[Contribution] = []
            working = self._lay(pose, body)  # what each solve sees: the body as the solves before it left it
            for running in sorted(kinematic, key=lambda r: (r.depth, r.order)):
                made = _faded(running, t, self._contributions(running, t, working))
                solved += made
                for c in made:
                    working[c.channel][c.indices] = mix(working[c.channel][c.indices], c.values, c.weight, c.channel)
            pose = blend_pose(self.held, contributions + solved, self.policies)
            self.scripted = pose
            # the solves saw the layered body: where they drive a joint, its layer is already in
            layered = self._lay(pose, body, _driven(pose, solved))
            contributions = contributions + solved
        else:
            self.scripted = pose
            layered = self._lay(pose, body)
        self.shown = self._gaze_layers(t, layered, contributions) if self.behaviours else layered
        return self.shown

    def _begin_due(self, t: float) -> None:
        """Begin the segments whose start has come. One that started after the last frame begins
        on the pose at its start — the non-kinematic segments sampled there over the last scripted
        pose — so the key pose before it is met exactly, not the frame before it."""
        due = [r for r in self.segments if not r.begun and r.segment.start <= t]
        for start in sorted({r.segment.start for r in due}):
            base = self.scripted
            if self._last is not None and start > self._last + 1e-9:
                contributions = []
                for running in self.segments:
                    if running.begun and not running.kinematic:
                        contributions += _faded(running, start, self._contributions(running, start, self.scripted))
                if contributions:
                    base = blend_pose(self.scripted, contributions, self.policies)
            for running in due:
                if running.segment.start == start:
                    try:
                        running.segment.begin(base)
                        running.begun = True
                        self._supersede(running)
                    except Exception as error:  # a plugin's bug: that segment stops, the character goes on
                        self._refuse(running, f"raised {error!r} as it began")
        self._last = t

    def _contributions(self, running: Running, t: float, pose: Pose) -> list[Contribution]:
        """What ``running``'s actuators propose at ``t`` over ``pose``, checked at the plugin
        boundary: where an actuator raises or hands over values unfit for the pose, the segment stops."""
        try:
            made = running.segment.contributions(t, pose, running.order)
            problem = next(
                (
                    p
                    for c in made
                    if (p := entries_problem(c.channel, c.indices, c.values, pose.layout.size(c.channel)))
                ),
                None,
            )
        except Exception as error:  # a plugin's bug (Contribution refuses a wrong shape, weight)
            problem = f"raised {error!r}"
        if problem is None:
            return made
        self._refuse(running, problem)
        return []

    def _refuse(self, running: Running, problem: str) -> None:
        """Drop ``running``, whose actuator failed; report the first failure of each actuator class."""
        self.segments = [r for r in self.segments if r is not running]
        actuator = running.segment.actuators[0]
        channel = getattr(getattr(actuator, "channel", None), "value", "unknown-channel")
        if (type(actuator), channel) not in self._refused:
            self._refused.add((type(actuator), channel))
            self.failures.append(
                f"{channel} actuator {type(actuator).__name__} failed: {problem}; "
                f"its segments are dropped; from {owner_of(actuator)}"
            )

    def _lay(self, pose: Pose, layers: list[_Scaled], solved: Mapping[Channel, np.ndarray] | None = None) -> Pose:
        if not layers:
            return pose
        return apply_layers(pose, layers, self._driven, self.ranges, solved)

    def _body_layers(self, t: float, pose: Pose, contributions: list[Contribution]) -> list[_Scaled]:
        """The layers of the behaviours that move the body, on the blended scripted ``pose``."""
        self.dt = 0.0 if self.time is None else max(t - self.time, 0.0)
        self.time = t
        self.parameters = dict(zip(pose.layout.autonomous_names, pose.autonomous.tolist(), strict=True))
        self.idle = IDLE_INTENSITY.clamp(self.parameters.get(IDLE_INTENSITY.name, IDLE_INTENSITY.default))
        self._driven = _driven(pose, contributions)
        self._events, self.events = tuple(self.events), []
        step = self.dt / ENABLE_FADE
        for running in self.behaviours.values():
            running.weight = min(running.weight + step, 1.0) if running.enabled else max(running.weight - step, 0.0)
        previous, self._previous["body"] = self._previous["body"] or pose, pose
        return self._stage("body", pose, previous)

    def _gaze_layers(self, t: float, pose: Pose, contributions: list[Contribution]) -> Pose:
        """The gaze behaviours' layers, on the finished pose (look-ats solved, the body layered)."""
        if not any(r.stage == "gaze" for r in self.behaviours.values()):
            return pose
        previous, self._previous["gaze"] = self._previous["gaze"] or pose, pose
        self._driven = _driven(pose, contributions)
        layers = self._stage("gaze", pose, previous)
        return self._lay(pose, layers)

    def _stage(self, stage: str, pose: Pose, previous: Pose) -> list[_Scaled]:
        running = [r for r in self.behaviours.values() if r.stage == stage]
        if not running:
            return []
        assert self.time is not None  # set by _body_layers, which every frame with behaviours runs first
        frame = BehaviourFrame(
            self.time, self.dt, self.parameters, pose, previous, self.character, self._events, self._driven
        )
        layers: list[_Scaled] = []
        for r in running:
            try:
                made = r.behaviour.update(frame)  # also while faded out: its clock goes on
                problem = layers_problem(made, pose.layout)
            except Exception as error:  # a plugin's bug: that behaviour stops, the character goes on
                problem = repr(error)
            if problem is not None:
                self.failures.append(
                    f"behaviour '{r.name}' failed and was stopped: {problem}; from {owner_of(r.behaviour)}"
                )
                del self.behaviours[r.name]
                continue
            scale = self.idle * r.weight
            if scale > 0.0:
                layers += [(layer, scale) for layer in made]
        return layers

    def _supersede(self, new: Running) -> None:
        """Earlier segments of the same sequence whose every entry ``new`` drives (a later key
        pose's ramp of the same morphs) stop once ``new`` is fully in: they would only be hidden."""
        covered = {(a.channel, int(i)) for a in new.segment.actuators for i in np.asarray(a.indices)}
        for old in self.segments:
            if (
                old is new
                or not old.begun
                or old.sequence != new.sequence
                or old.segment.priority != new.segment.priority
                or old.superseded_at is not None
            ):
                continue
            if all((a.channel, int(i)) in covered for a in old.segment.actuators for i in np.asarray(a.indices)):
                old.superseded_at = new.segment.start + new.segment.fade_in

    def _settle(self, ended: list[Running]) -> None:
        """What ended segments leave behind: their final values, unless they faded out."""
        final: list[Contribution] = []
        for running in sorted(ended, key=lambda r: (r.kinematic, r.depth, r.order)):
            segment = running.segment
            if segment.fade_out > 0.0:
                continue
            for c in self._contributions(running, segment.end, self.scripted):
                final.append(attrs.evolve(c, weight=1.0))
        if final:
            self.held = blend_pose(self.held, final, self.policies)


class _Driven(Mapping[Channel, np.ndarray]):
    """Per channel entry, the weight with which scripted segments drive it this frame
    (1 − Π(1 − wᵢ) over the contributions to it); each channel computed only when asked."""

    def __init__(self, pose: Pose, contributions: list[Contribution]):
        self.pose, self.contributions = pose, contributions
        self.channels: dict[Channel, np.ndarray] = {}
        self.present = {c.channel for c in contributions if c.weight > 0.0}

    def __getitem__(self, channel: Channel) -> np.ndarray:
        if channel not in self.present:
            raise KeyError(channel)
        if channel not in self.channels:
            free = np.ones(self.pose.layout.size(channel))
            for c in self.contributions:
                if c.channel is channel and c.weight > 0.0:
                    free[c.indices] *= 1.0 - c.weight
            self.channels[channel] = 1.0 - free
        return self.channels[channel]

    def __iter__(self) -> Iterator[Channel]:
        return iter(self.present)

    def __len__(self) -> int:
        return len(self.present)


def _driven(pose: Pose, contributions: list[Contribution]) -> Mapping[Channel, np.ndarray]:
    return _Driven(pose, contributions)


def _faded(running: Running, t: float, made: list[Contribution]) -> list[Contribution]:
    """An interrupted segment's contributions, fading out from when it was stopped."""
    if running.stopping is None:
        return made
    since, fade = running.stopping
    factor = min(max(1.0 - (t - since) / fade, 0.0), 1.0)
    return [attrs.evolve(c, weight=c.weight * factor) for c in made if c.weight * factor > 0.0]
