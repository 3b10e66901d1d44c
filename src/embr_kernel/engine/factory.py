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
  act on all of it together: fade-in from the pose current at its start, over at most the time to
  its first key (a longer ``FADE_IN`` is shortened); fade-out back to the underlying motion, after
  the last key pose's hold (the sequence ends ``FADE_OUT`` later), so a fade never hides a key;
* time warps shape the motion into each key (a constraint's own ``TIME_WARP``, else its
  sequence's), so keys are still reached at their time points;
* priorities: an ``asap`` sequence overrides what runs (+10), a segment with a kinematic
  constraint overrides the others on its joints (+1, the paper's rule); ties go to the later one;
* key poses bound to a nucleus are transformed first (:mod:`.expressivity`: spatial and temporal
  extent, power, fluidity), across all the script's sequences that name it.

Planning changes nothing: :func:`plan` resolves every name and builds every actuator first, and
returns the errors of all of them; the engine applies a plan only when it has none.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping

import attrs
import numpy as np

from embr_kernel.contracts import expressivity
from embr_kernel.contracts.actuator import Actuator, ActuatorRequest, ActuatorType, KeyTarget, actuator_problem
from embr_kernel.contracts.resolve import check_names, check_nuclei
from embr_kernel.contracts.segment import Segment
from embr_kernel.contracts.timeline import TimedKey, timeline
from embr_kernel.core import description as d
from embr_kernel.core.character import Character
from embr_kernel.core.errors import EmbrError
from embr_kernel.core.pose import Channel, Pose
from embr_kernel.core.timewarp import TimeWarp
from embr_kernel.plugin_system.kinds import ACTUATOR_OF_KIND, KNOWN_DISTRIBUTIONS
from embr_kernel.plugin_system.plugins import owner_of

ASAP_PRIORITY, KINEMATIC_PRIORITY = 10, 1
IK_KINDS = frozenset(
    {"POSITION_CONSTRAINT", "ORIENTATION_CONSTRAINT", "SWIVEL_CONSTRAINT", "LOOK_AT_CONSTRAINT", "ROOT_CONSTRAINT"}
)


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
    #: What each nucleus did to its key poses (:class:`.expressivity.Change`), for ``embr expressivity``.
    expressivity: tuple = ()
    speeches: tuple = ()  # (speaking.Spoken, its Sound or None): the script's SPEECHes


def plan(
    script: d.Script,
    now: float,
    offset: float,
    character_for: Callable[[str], tuple[str, Character]],
    actuators: Mapping[str, ActuatorType],
    parameters: Iterable = (),
    nuclei: Mapping[int, d.Nucleus] | None = None,
    pose_of: Callable[[str], Pose] | None = None,
    personality: Callable[[str], tuple] | None = None,
) -> Plan:
    """Plan ``script`` arriving at engine time ``now`` with the script clock's zero at ``offset``
    (the last TIME_RESET). ``character_for(name)`` gives (instance name, character) or raises
    LookupError; ``actuators``: the installed actuator types by name; ``parameters``: the running
    behaviours' :class:`~embr_kernel.contracts.behaviour.Parameter` declarations; ``nuclei``: those defined by
    earlier scripts; ``pose_of(instance)``: its pose now (where a power wind-up starts from; default
    the rest pose); ``personality(instance)``: its default expressivity (added to every nucleus)."""
    parameters = tuple(parameters)
    errors = check_names(script, lambda name: character_for(name)[1], [p.name for p in parameters])
    errors += check_nuclei(script, nuclei or {})
    by_kind: dict[str, ActuatorType] = {}
    for actuator in actuators.values():
        for kind in actuator.constraint_kinds:
            by_kind.setdefault(kind, actuator)
    errors += _missing_actuators(script, by_kind)
    warnings: list[d.Diagnostic] = []
    operations: list[tuple] = []
    if errors:
        return Plan((), tuple(errors), tuple(warnings))
    defined = dict(nuclei or {})
    timed: list[tuple[d.Sequence, str, Character, float, dict]] = []  # sequences, with the nuclei they see
    for item in script.items:
        if isinstance(item, d.TimeReset):
            offset = now
            defined.clear()
            operations.append(("reset", now))
        elif isinstance(item, d.Nucleus):
            defined[item.id] = item  # a redefinition replaces the old one, for what follows
            operations.append(("nucleus", item))
        elif isinstance(item, d.FeedbackMessage):
            operations.append(("message", item.text, str(item.location or script.source)))
        elif isinstance(item, d.Sequence):
            instance, character = character_for(item.character)
            start, keys = timeline(item, now, offset)
            timed.append((item, instance, character, start, dict(defined)))
            operations.append(("sequence", len(timed) - 1, keys))
    keys_of, changes = _expressive([op[2] for op in operations if op[0] == "sequence"], timed, pose_of, personality)
    result = []
    for operation in operations:
        if operation[0] != "sequence":
            result.append(operation)
            continue
        sequence, instance, character, start, _ = timed[operation[1]]
        planned = _sequence(
            sequence,
            instance,
            character,
            start,
            keys_of[operation[1]],
            by_kind,
            parameters,
            errors,
            warnings,
            script.source,
        )
        if planned is not None:
            result.append(("sequence", planned))
    return Plan(tuple(result), tuple(errors), tuple(warnings), tuple(changes))


def _expressive(timelines, timed, pose_of, personality) -> tuple[list[list[TimedKey]], list]:
    """The timelines with each nucleus applied (sequences grouped by the definition they see), and
    what changed."""
    if not any(k.element.nucleus is not None for keys in timelines for k in keys if isinstance(k.element, d.KeyPose)):
        return timelines, []
    bound = []
    for keys, (_, instance, character, _, _) in zip(timelines, timed, strict=True):
        bound.append(
            expressivity.Bound(
                instance,
                keys,
                _position_finder(instance, character, pose_of),
                character.settings.get("spatial_scale", 0.8),
                tuple(
                    character.settings.get(f"gesture_centre_{a}", v)
                    for a, v in zip("xyz", expressivity.GESTURE_CENTRE, strict=True)
                ),
                personality(instance) if personality else expressivity.personality_of(character),
            )
        )
    result, changes = list(timelines), []
    for nuclei in _distinct([t[4] for t in timed]):  # sequences that see the same definitions go together
        chosen = [i for i, t in enumerate(timed) if t[4] == nuclei]
        transformed, changed = expressivity.apply([bound[i] for i in chosen], nuclei)
        changes += changed
        for i, keys in zip(chosen, transformed, strict=True):
            result[i] = keys
    return result, changes


def _distinct(mappings: list[dict]) -> list[dict]:
    seen: list[dict] = []
    for m in mappings:
        if m not in seen:
            seen.append(m)
    return seen


def _position_finder(instance: str, character: Character, pose_of):
    cache: list = []

    def position_of(group: str, joint: str) -> np.ndarray:
        if not cache:
            pose = pose_of(instance) if pose_of else character.rest_pose()
            cache.append(character.skeleton.world(pose.rotation, pose.translation)[0])
        return cache[0][character.joint(joint)]

    return position_of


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
                    problems.append(
                        d.Diagnostic(
                            "error",
                            c.location or d.Location(script.source, 0),
                            f"no installed actuator realises {kind}{hint}",
                        )
                    )
    return problems


def _sequence(
    sequence: d.Sequence,
    instance: str,
    character: Character,
    start: float,
    timeline: list[TimedKey],
    by_kind: Mapping[str, ActuatorType],
    parameters,
    errors: list,
    warnings: list,
    source: str,
) -> PlannedSequence | None:
    spans = [(k.element, k.begin, k.stop, k.hold, k) for k in timeline]
    if not spans:
        return None
    fade_in, fade_out = sequence.fade_in / 1000.0, sequence.fade_out / 1000.0
    end = max(stop + hold for _, _, stop, hold, _ in spans) + fade_out  # the fade-out follows the last hold
    if not all(math.isfinite(x) for x in (start, end, *(t for span in spans for t in span[1:4]))):
        errors.append(
            d.Diagnostic(
                "error",
                sequence.location or d.Location(source, 0),
                "this sequence's times add up past any representable time (an infinite or "
                "undefined time point, hold or fade)",
            )
        )
        return None
    asap = sequence.start.kind == "asap"
    warp = TimeWarp.of(sequence.time_warp)
    segments: list[PlannedSegment] = []

    def build(
        actuator: ActuatorType,
        request: ActuatorRequest,
        begin: float,
        first: float,
        reach: float,
        kinematic: bool,
        group: str,
        location,
    ) -> None:
        """A segment from ``begin`` whose first key is at ``first`` and last at ``reach``."""
        try:
            made = tuple(actuator.create(request))
        except EmbrError as error:
            errors.append(d.Diagnostic("error", location or d.Location(source, 0), str(error)))
            return
        for one in made:
            problem = actuator_problem(one)
            if problem:
                errors.append(
                    d.Diagnostic(
                        "error",
                        location or d.Location(source, 0),
                        (
                            f"actuator '{actuator.name}' made a {type(one).__name__} "
                            f"that is not an Actuator: {problem}; "
                            f"from {owner_of(one)}"
                        ),
                    )
                )
                return
        priority = (ASAP_PRIORITY if asap else 0) + (KINEMATIC_PRIORITY if kinematic else 0) + actuator.priority
        segments.append(
            PlannedSegment(
                instance,
                made,
                begin,
                max(reach, begin),
                end,
                min(fade_in, max(first - begin, 0.0)),
                fade_out,
                priority,
                group,
            )
        )

    # one segment per (rotation actuator, body group) over the whole sequence
    tracks: dict[tuple[str, str], tuple[ActuatorType, list]] = {}  # (actuator name, group) → its key poses
    for element, begin, stop, hold, timed_key in spans:
        if isinstance(element, d.Animation):
            request = ActuatorRequest(
                character, (KeyTarget(1.0, (element,), warp=warp),), element.body_group, details={"clip": element.clip}
            )
            build(by_kind["ANIMATION"], request, begin, stop, stop, False, element.body_group, element.location)
            continue
        scalar: dict[str, tuple[ActuatorType, list]] = {}
        for c in element.constraints:
            actuator = by_kind[d.kind_of(c)]
            if actuator.channel is Channel.ROTATION:
                # a scalar kind under an actuator claiming rotation (a plugin's own): the whole body
                _, track = tracks.setdefault((actuator.name, getattr(c, "body_group", "all")), (actuator, []))
                if not track or track[-1][0] is not element:
                    track.append((element, begin, stop, hold, [], timed_key.tcb))
                track[-1][4].append(c)
            else:
                scalar.setdefault(actuator.name, (actuator, []))[1].append(c)
        for actuator, constraints in scalar.values():
            request = ActuatorRequest(
                character,
                (KeyTarget(1.0, tuple(constraints), warp=_warp(constraints, warp)),),
                details={"parameters": parameters},
            )
            build(actuator, request, begin, stop, stop, False, "all", constraints[0].location)
    for (_, group), (actuator, track) in tracks.items():
        first = track[0][1]
        reach = track[-1][2]
        span = max(reach - first, 1e-9)
        keys: list[KeyTarget] = []
        previous = 0.0
        for element, _, stop, hold, constraints, tcb in track:
            at = (stop - first) / span
            if keys and at <= previous + 1e-9:
                warnings.append(
                    d.Diagnostic(
                        "warning",
                        element.location or d.Location(source, 0),
                        f"this key pose is not after the previous one for body group "
                        f"'{group}'; it is left out of that group's motion",
                    )
                )
                continue
            until = min((stop + hold - first) / span, 1.0)
            keys.append(KeyTarget(at, tuple(constraints), until if until > at else None, _warp(constraints, warp), tcb))
            previous = keys[-1].held_until
        kinematic = any(d.kind_of(c) in IK_KINDS for k in keys for c in k.constraints)
        request = ActuatorRequest(character, tuple(keys), group, sequence.interpolation)
        build(actuator, request, first, track[0][2], reach, kinematic, group, track[0][4][0].location)
    key_poses = tuple(
        PlannedKey(
            stop,
            hold,
            tuple(c.feedback_id for c in element.constraints if c.feedback_id),
            str(element.location or source),
        )
        for element, _, stop, hold, k in spans
        if isinstance(element, d.KeyPose) and k.added is None
    )
    return PlannedSequence(instance, start, end, tuple(segments), key_poses, str(sequence.location or source))


def _warp(constraints, sequence_warp: TimeWarp | None) -> TimeWarp | None:
    """The warp of the motion into a key: its first constraint's own TIME_WARP, else the sequence's."""
    own = next((c.time_warp for c in constraints if c.time_warp is not None), None)
    return TimeWarp.of(own) if own is not None else sequence_warp


def prepared(operation: tuple) -> tuple:
    """An operation ready to apply: a sequence with its segments built (what may still fail)."""
    if operation[0] != "sequence":
        return operation
    planned = operation[1]
    segments = [
        Segment(p.actuators, p.start, p.reach, p.end - p.reach, p.fade_in, p.fade_out, p.priority, p.body_group)
        for p in planned.segments
    ]
    return ("sequence", planned, segments)
