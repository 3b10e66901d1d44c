"""The motion factory: a motion description → timed segments per character instance.

Timing follows the original engine (``../reference``, §1.4): a sequence starts ``asap`` (now),
``+N`` ms from now or ``N`` ms after the last ``TIME_RESET``; a key pose's ``TIME_POINT`` is ``+N``
after its sequence's start or absolute; each key pose's motion starts where the previous one's
``TIME_POINT + HOLD`` left off (the first at the sequence start), a key pose that would take no
time gets 40 ms, one placed before its start begins 40 ms before its time point; ``ANIMATION``
elements play over the same span without advancing it. Then:

* per body group and actuator, the rotation constraints of all the sequence's key poses (IK,
  look-at, stored poses) become **one** segment whose keys the actuator interpolates (as the
  original merged them), from the pose current when it activates;
* each key pose's scalar targets (morphs, shaders, behaviour parameters) become one ramp segment
  per actuator; each ``ANIMATION`` one clip segment;
* every segment lasts to the end of its sequence (holding its last value), so the sequence's fades
  act on all of it together: fade-in from the pose current at its start, fade-out back to the
  underlying motion;
* time warps shape the motion into each key (a constraint's own ``TIME_WARP``, else its
  sequence's), so keys are still reached at their time points;
* priorities: an ``asap`` sequence overrides what runs (+10), a segment with a kinematic
  constraint overrides the others on its joints (+1, the paper's rule); ties go to the later one.

Planning changes nothing: :func:`plan` resolves every name and builds every actuator first, and
returns the errors of all of them; the engine applies a plan only when it has none.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping

import attrs

from .. import description as d
from ..actuator import Actuator, ActuatorRequest, ActuatorType, KeyTarget
from ..character import Character
from ..errors import EmbrError
from ..kinds import ACTUATOR_OF_KIND, KNOWN_DISTRIBUTIONS
from ..pose import Channel
from ..resolve import check_names
from .timewarp import TimeWarp

MINIMUM_SPAN = 0.04  # seconds: what the original gives a key pose that would take no time
ASAP_PRIORITY, KINEMATIC_PRIORITY = 10, 1
IK_KINDS = frozenset({"POSITION_CONSTRAINT", "ORIENTATION_CONSTRAINT", "SWIVEL_CONSTRAINT", "LOOK_AT_CONSTRAINT"})


@attrs.frozen(eq=False)
class PlannedSegment:
    instance: str
    actuators: tuple[Actuator, ...]
    start: float
    reach: float
    end: float
    fade_in: float
    fade_out: float
    priority: int
    body_group: str


@attrs.frozen(eq=False)
class PlannedKey:
    time: float
    hold: float
    feedback_ids: tuple[str, ...]
    location: str


@attrs.frozen(eq=False)
class PlannedSequence:
    instance: str
    start: float
    end: float
    segments: tuple[PlannedSegment, ...]
    keys: tuple[PlannedKey, ...]
    location: str


@attrs.frozen(eq=False)
class Plan:
    """What a script does, in order: ``("reset", time)``, ``("sequence", PlannedSequence)``,
    ``("message", text, location)``, ``("nucleus", Nucleus)``; its diagnostics."""

    operations: tuple[tuple, ...]
    errors: tuple[d.Diagnostic, ...]
    warnings: tuple[d.Diagnostic, ...]


def plan(script: d.Script, now: float, offset: float, character_for: Callable[[str], tuple[str, Character]],
         actuators: Mapping[str, ActuatorType], parameters: Iterable = ()) -> Plan:
    """Plan ``script`` arriving at engine time ``now`` with the script clock's zero at ``offset``
    (the last TIME_RESET). ``character_for(name)`` gives (instance name, character) or raises
    LookupError; ``actuators``: the installed actuator types by name; ``parameters``: the running
    behaviours' :class:`~embr_kernel.behaviour.Parameter` declarations."""
    parameters = tuple(parameters)
    errors = check_names(script, lambda name: character_for(name)[1], [p.name for p in parameters])
    by_kind: dict[str, ActuatorType] = {}
    for actuator in actuators.values():
        for kind in actuator.constraint_kinds:
            by_kind.setdefault(kind, actuator)
    errors += _missing_actuators(script, by_kind)
    warnings: list[d.Diagnostic] = []
    operations: list[tuple] = []
    if not errors:
        for item in script.items:
            if isinstance(item, d.TimeReset):
                offset = now
                operations.append(("reset", now))
            elif isinstance(item, d.Nucleus):
                operations.append(("nucleus", item))
            elif isinstance(item, d.FeedbackMessage):
                operations.append(("message", item.text, str(item.location or script.source)))
            elif isinstance(item, d.Sequence):
                instance, character = character_for(item.character)
                planned = _sequence(item, instance, character, now, offset, by_kind, parameters, errors, warnings,
                                    script.source)
                if planned is not None:
                    operations.append(("sequence", planned))
    return Plan(tuple(operations), tuple(errors), tuple(warnings))


def _missing_actuators(script: d.Script, by_kind: Mapping[str, ActuatorType]) -> list[d.Diagnostic]:
    problems = []
    for sequence in script.sequences:
        for element in sequence.elements:
            constraints = [element] if isinstance(element, d.Animation) else element.constraints
            for c in constraints:
                kind = d.kind_of(c)
                if kind not in by_kind:
                    name = ACTUATOR_OF_KIND.get(kind)
                    distribution = KNOWN_DISTRIBUTIONS.get(("actuator", name)) if name else None
                    hint = f"; install {distribution}" if distribution else ""
                    problems.append(d.Diagnostic("error", c.location or d.Location(script.source, 0),
                                                 f"no installed actuator realises {kind}{hint}"))
    return problems


def _sequence(sequence: d.Sequence, instance: str, character: Character, now: float, offset: float,
              by_kind: Mapping[str, ActuatorType], parameters, errors: list, warnings: list,
              source: str) -> PlannedSequence | None:
    start = {"asap": now, "relative": now + sequence.start.value / 1000.0}.get(
        sequence.start.kind, offset + sequence.start.value / 1000.0)
    spans = []  # per element: (element, begin, time point, hold)
    last = start
    for element in sequence.elements:
        tp = element.time_point
        stop = (start if tp.relative else offset) + tp.value / 1000.0
        begin = last
        if stop == begin:
            stop += MINIMUM_SPAN
        elif begin > stop:
            begin = stop - MINIMUM_SPAN
        spans.append((element, begin, stop, element.hold / 1000.0))
        if isinstance(element, d.KeyPose):
            last = stop + element.hold / 1000.0
    if not spans:
        return None
    end = max(stop + hold for _, _, stop, hold in spans)
    asap = sequence.start.kind == "asap"
    warp = TimeWarp.of(sequence.time_warp)
    fades = (sequence.fade_in / 1000.0, sequence.fade_out / 1000.0)
    segments: list[PlannedSegment] = []

    def build(actuator: ActuatorType, request: ActuatorRequest, begin: float, reach: float, kinematic: bool,
              group: str, location) -> None:
        try:
            made = tuple(actuator.create(request))
        except EmbrError as error:
            errors.append(d.Diagnostic("error", location or d.Location(source, 0), str(error)))
            return
        priority = (ASAP_PRIORITY if asap else 0) + (KINEMATIC_PRIORITY if kinematic else 0)
        segments.append(PlannedSegment(instance, made, begin, max(reach, begin), end, *fades, priority, group))

    # one segment per (rotation actuator, body group) over the whole sequence
    tracks: dict[tuple[str, str], tuple[ActuatorType, list]] = {}  # (actuator name, group) → its key poses
    for element, begin, stop, hold in spans:
        if isinstance(element, d.Animation):
            request = ActuatorRequest(character, (KeyTarget(1.0, (element,), warp=warp),), element.body_group,
                                      details={"clip": element.clip})
            build(by_kind["ANIMATION"], request, begin, stop, False, element.body_group, element.location)
            continue
        scalar: dict[str, tuple[ActuatorType, list]] = {}
        for c in element.constraints:
            actuator = by_kind[d.kind_of(c)]
            if actuator.channel is Channel.ROTATION:
                _, track = tracks.setdefault((actuator.name, c.body_group), (actuator, []))
                if not track or track[-1][0] is not element:
                    track.append((element, begin, stop, hold, []))
                track[-1][4].append(c)
            else:
                scalar.setdefault(actuator.name, (actuator, []))[1].append(c)
        for actuator, constraints in scalar.values():
            request = ActuatorRequest(character, (KeyTarget(1.0, tuple(constraints), warp=_warp(constraints, warp)),),
                                      details={"parameters": parameters})
            build(actuator, request, begin, stop, False, "all", constraints[0].location)
    for (_, group), (actuator, track) in tracks.items():
        first = track[0][1]
        reach = track[-1][2]
        span = max(reach - first, 1e-9)
        keys, previous = [], 0.0
        for element, _, stop, hold, constraints in track:
            at = (stop - first) / span
            if keys and at <= previous + 1e-9:
                warnings.append(d.Diagnostic("warning", element.location or d.Location(source, 0),
                                             f"this key pose is not after the previous one for body group "
                                             f"'{group}'; it is left out of that group's motion"))
                continue
            until = min((stop + hold - first) / span, 1.0)
            keys.append(KeyTarget(at, tuple(constraints), until if until > at else None, _warp(constraints, warp)))
            previous = keys[-1].held_until
        kinematic = any(d.kind_of(c) in IK_KINDS for k in keys for c in k.constraints)
        request = ActuatorRequest(character, tuple(keys), group, sequence.interpolation)
        build(actuator, request, first, reach, kinematic, group, track[0][4][0].location)
    keys = tuple(PlannedKey(stop, hold, tuple(c.feedback_id for c in element.constraints if c.feedback_id),
                            str(element.location or source))
                 for element, _, stop, hold in spans if isinstance(element, d.KeyPose))
    return PlannedSequence(instance, start, end, tuple(segments), keys, str(sequence.location or source))


def _warp(constraints, sequence_warp: TimeWarp | None) -> TimeWarp | None:
    """The warp of the motion into a key: its first constraint's own TIME_WARP, else the sequence's."""
    own = next((c.time_warp for c in constraints if c.time_warp is not None), None)
    return TimeWarp.of(own) if own is not None else sequence_warp

