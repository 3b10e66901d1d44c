"""A block's timing: its behaviours' sync points as a system of difference constraints, solved.

Each behaviour brings its syncs in the standard's order with nominal phase durations (from the
lexicon, the speech plan, or the defaults here) and phase weights (stroke stiff, preparation and
retraction soft, holds cheap); a motion phase lasts at least half its nominal time (holds may vanish);
a speech's marks are rigid. Each sync attribute (``start="h2:start-2"``)
and each ``<constraint>`` adds differences: ``synchronize`` (=), ``before`` (≤), ``after`` (≥), the
standard's reading (a fixture's comment that says otherwise loses: the test says why). No sync is
before the block's start.

When the system is infeasible, the constraint of a non-required behaviour on the conflict that was
written last is given up — its behaviour is dropped (``IMPOSSIBLE_TO_SCHEDULE``), with every
behaviour that refers to it — and the block is solved again; a conflict among ``<required>`` parts
fails the block, naming each constraint on the cycle with its place.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Mapping
from itertools import pairwise

import attrs

from embr_kernel.contracts.speech import SpeechPlan, SpeechRequest, estimate
from embr_kernel.core import description as d

from . import inline
from .body import REFERENCE, Body
from .extensions import handlers
from .lexicon import Lexicon
from .locomotion import Ground, planned_grounds
from .locomotion import nominal as travel
from .model import Behaviour, Block, Ref
from .parser import MAX_REPETITION, plain_number
from .solver import ORIGIN, Difference, Infeasible, Phase, equal, solve
from .targets import BUILT_IN as TARGETS

STIFF, SOFT, CHEAP = 10.0, 1.0, 0.1
#: Nominal sync times (seconds from start) of behaviours the lexicon does not time.
DEFAULT_SYNCS = {
    "gaze": {"ready": 0.3, "relax": 1.3, "end": 1.6},
    "gazeShift": {"end": 0.4},
    "faceLexeme": {"attackPeak": 0.25, "relax": 1.0, "end": 1.3},
    "faceFacs": {"attackPeak": 0.25, "relax": 1.0, "end": 1.3},
    "faceShift": {"end": 0.3},
    "posture": {"ready": 1.0, "relax": 2.0, "end": 3.0},
    "postureShift": {"end": 1.5},
    "locomotion": {"ready": 0.5, "relax": 2.5, "end": 3.0},
    "wait": {"end": 0.0},
    "pointing": {"ready": 0.35, "strokeStart": 0.4, "stroke": 0.6, "strokeEnd": 0.9, "relax": 1.0, "end": 1.4},
    "headDirectionShift": {"ready": 0.2, "strokeStart": 0.2, "stroke": 0.4, "strokeEnd": 0.4, "relax": 0.4, "end": 0.5},
}
GESTURE_WEIGHTS = {
    ("start", "ready"): SOFT,
    ("ready", "strokeStart"): CHEAP,
    ("strokeStart", "stroke"): STIFF,
    ("stroke", "strokeEnd"): STIFF,
    ("strokeEnd", "relax"): CHEAP,
    ("relax", "end"): SOFT,
}
HOLDS = {("ready", "relax"), ("attackPeak", "relax"), ("start", "end")}
CHEAP_PHASES = {("ready", "strokeStart"), ("strokeEnd", "relax")}
SHORTEST = 0.5  # a motion phase lasts at least this fraction of its nominal time (hard)
#: Most conflicts given up in one block (each costs a solve of the whole block); beyond, the block fails.
MAX_CONFLICTS = 20


@attrs.frozen
class Schedule:
    block: Block
    times: Mapping[tuple[str, str], float]  # (behaviour, sync) → seconds from the block's start
    realized: tuple[Behaviour, ...]
    dropped: Mapping[str, str]  # behaviour id → why
    speech: Mapping[str, SpeechPlan]
    differences: tuple[Difference, ...]
    diagnostics: tuple[d.Diagnostic, ...]

    def time(self, behaviour: str, sync: str) -> float:
        return self.times[(behaviour, sync)]


class BlockFailed(Exception):
    def __init__(self, diagnostics):
        super().__init__("; ".join(x.message for x in diagnostics))
        self.diagnostics = diagnostics


def var(behaviour: str, sync: str) -> str:
    return f"{behaviour}:{sync}"


def repetition(behaviour: Behaviour) -> int:
    """How many strokes: ``repetition``, else 1 plus a Greta description's ``REP.value`` extra ones."""
    greta: Mapping[str, str] = next(
        (a for tag, a in behaviour.children if tag == "description" and a.get("type") == "gretabml"), {}
    )
    if "repetition" in behaviour.attributes:
        count = plain_number(str(behaviour.attributes["repetition"] or 1).strip())
        return min(max(int(count), 1), MAX_REPETITION) if count is not None else 1
    extra = plain_number(str(greta.get("REP.value", 0) or 0).strip())
    return 1 + min(max(int(round(extra)), 0), MAX_REPETITION - 1) if extra is not None else 1


def period(behaviour: Behaviour, lexicon: Lexicon) -> float:
    """Seconds from one stroke to the next when a gesture or head movement repeats: a head
    movement's own period, a gesture's stroke there and back."""
    try:
        if behaviour.kind == "head":
            return lexicon.find("head", behaviour.attributes.get("lexeme", "")).period
        if behaviour.kind == "gesture":
            syncs = lexicon.find("gesture", behaviour.attributes.get("lexeme", "")).syncs
            return max(2.0 * (syncs["stroke"] - syncs["strokeStart"]), 0.2)
    except LookupError:
        pass
    return 0.0


def nominal(
    behaviour: Behaviour, lexicon: Lexicon, plans: Mapping[str, SpeechPlan], targets=None, ground=None
) -> dict[str, float] | str:
    """The behaviour's nominal sync times, or why it cannot be made (an unknown lexeme). A
    locomotion's depend on how far it goes and turns from ``ground`` to its target in ``targets``."""
    kind = behaviour.kind
    if kind == "speech":
        plan = plans[behaviour.id]
        return {"start": 0.0, **dict(plan.marks), "end": plan.duration}
    try:
        if kind in ("gesture", "head"):  # repeated strokes lengthen what follows the first
            syncs = dict(lexicon.movement(kind, behaviour.attributes.get("lexeme", "")).syncs)
            extra = (repetition(behaviour) - 1) * period(behaviour, lexicon)
            syncs = {s: t + (extra if s in ("strokeEnd", "relax", "end") else 0.0) for s, t in syncs.items()}
        elif kind == "faceLexeme":
            lexicon.find("face", behaviour.attributes.get("lexeme", ""))
            syncs = dict(DEFAULT_SYNCS[kind])
        elif kind == "locomotion":
            syncs = travel(behaviour, TARGETS if targets is None else targets, ground or Ground())
        else:
            syncs = dict(DEFAULT_SYNCS.get(kind, {"end": 1.0}))
    except LookupError as error:
        return str(error)
    return {"start": 0.0, **syncs}


_PLANS: dict = {}  # (planner, request) → plan: plans are deterministic, so asked for once
_PLANS_KEPT = 256
_PLANS_LOCK = threading.Lock()


def _plan(planner, request: SpeechRequest) -> SpeechPlan:
    try:
        key = (planner, request)
        hash(key)
    except TypeError:  # a planner that cannot be a key is asked every time
        return planner(request)
    with _PLANS_LOCK:
        if key in _PLANS:
            return _PLANS[key]
    made = planner(request)
    with _PLANS_LOCK:
        if len(_PLANS) >= _PLANS_KEPT:
            _PLANS.pop(next(iter(_PLANS)))
        _PLANS[key] = made
    return made


def plan_speech(block: Block, planner) -> dict[str, SpeechPlan]:
    """Every speech of ``block`` planned before solving — in parallel where there are several (a
    voice may take a while; planners are thread-safe) — and remembered (plans are deterministic)."""
    requests = {
        b.id: SpeechRequest(b.text, tuple((s.id, s.offset) for s in b.speech_syncs), character=block.character)
        for b in block.behaviours
        if b.kind == "speech"
    }
    if len(requests) < 2 or getattr(planner, "planner", planner) is estimate:
        return {i: _plan(planner, r) for i, r in requests.items()}
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=min(8, len(requests))) as pool:
        return dict(zip(requests, pool.map(lambda r: _plan(planner, r), requests.values()), strict=True))


def limits(behaviour: Behaviour, lexicon: Lexicon) -> tuple[Mapping[str, float], Mapping[str, float]]:
    """The lexicon entry's least and most seconds of the phases ending at its syncs (gestures, heads)."""
    if behaviour.kind in ("gesture", "head"):
        try:
            entry = lexicon.movement(behaviour.kind, behaviour.attributes.get("lexeme", ""))
            return entry.shortest, entry.longest
        except LookupError:
            pass
    return {}, {}


def schedule(
    block: Block,
    lexicon: Lexicon,
    planner: Callable[[SpeechRequest], SpeechPlan] = estimate,
    other_blocks: Mapping[str, Mapping[tuple[str, str], float]] | None = None,
    elements: Mapping[str, object] | None = None,
    targets=None,
    body: Body = REFERENCE,
    expressive: Callable[[Behaviour, dict, Lexicon], dict[str, float]] | None = None,
) -> Schedule:
    """Solve ``block``'s timing. Raises :class:`BlockFailed` if its required parts cannot be met.
    ``other_blocks``: ``{block: {(behaviour, sync): seconds from this block's start}}`` for
    ``block:behaviour:sync`` references; ``elements``: the extension handlers (:mod:`.extensions`;
    default the built-in ones), whose elements are timed with their declared nominal syncs;
    ``targets`` and ``body`` (:mod:`.body`: where it stands, its legs): where locomotions go from and
    to; ``expressive``: a gesture's nominal syncs as its expressivity makes them (the compiler's
    :func:`.compile.expressive_syncs`; None: as the lexicon gives them)."""
    elements = handlers() if elements is None else elements
    diagnostics: list[d.Diagnostic] = []
    plans = plan_speech(block, planner)
    syncs: dict[str, dict[str, float]] = {}
    plain: dict[str, dict[str, float]] = {}  # a gesture's nominal syncs before its expressivity
    dropped: dict[str, str] = {}
    periods = {b.id: (period(b, lexicon), repetition(b)) for b in block.behaviours}  # stroke:n
    starting = planned_grounds(
        block.behaviours, TARGETS if targets is None else targets, lexicon, body.ground, body.leg
    )  # where each locomotion sets off from
    for b in block.behaviours:
        script = inline.script_of(b)
        if script is not None:  # inline EMBRScript: its key poses' times
            syncs[b.id] = inline.nominal(script, b.syncs)
            continue
        if b.kind.startswith("{"):
            handler = elements.get(b.kind)
            if handler is None:
                dropped[b.id] = "a custom behaviour"
            else:
                syncs[b.id] = {"start": 0.0, **getattr(handler, "nominal", {"end": 0.0})}
            continue
        made = nominal(b, lexicon, plans, targets, starting.get(b.id, body.ground))
        if b.kind == "gesture" and expressive is not None and not isinstance(made, str):
            plain[b.id] = made  # planned with its expressivity's temporal effects
            made = expressive(b, made, lexicon)
        if isinstance(made, str):
            _report(diagnostics, block, b, "error", "CANNOT_CREATE_BEHAVIOR", f"{b.kind} '{b.id}': {made}")
            dropped[b.id] = made
        else:
            syncs[b.id] = made

    def problem(b: Behaviour, ref: Ref, message: str) -> None:
        where = ref.location or b.location
        diagnostics.append(
            d.Diagnostic(
                "error",
                where or d.Location(block.source, 0),
                f"[IMPOSSIBLE_TO_SCHEDULE] {message}",
                subject=f"{block.id}:{b.id}",
            )
        )

    conflicts = 0
    while True:  # drop what cannot be scheduled, then solve what is left
        active = [b for b in block.behaviours if b.id in syncs and b.id not in dropped]
        differences, phases = _system(
            block, active, syncs, problem, dropped, other_blocks or {}, periods, lexicon, plain, diagnostics.append
        )
        if any(b.required and b.id in dropped for b in block.behaviours):
            failed = [b for b in block.behaviours if b.required and b.id in dropped]
            _report(
                diagnostics,
                block,
                failed[0],
                "error",
                "IMPOSSIBLE_TO_SCHEDULE",
                f"required behaviour '{failed[0].id}' cannot be realized ({dropped[failed[0].id]}): the block fails",
            )
            raise BlockFailed(diagnostics)
        if len(active) != len([b for b in block.behaviours if b.id in syncs and b.id not in dropped]):
            continue
        variables = [ORIGIN] + [var(b.id, s) for b in active for s in syncs[b.id]]
        try:
            times = solve(variables, differences, phases, [var(b.id, "start") for b in active])
        except Infeasible as conflict:
            conflicts += 1
            if conflicts > MAX_CONFLICTS:  # each one costs a solve of the whole block: bounded
                located = [c for c in conflict.cycle if c.location] or list(conflict.cycle)
                where = _location(max(located, key=lambda c: _order(c, block)), block)
                diagnostics.append(
                    d.Diagnostic(
                        "error",
                        where,
                        (
                            f"[IMPOSSIBLE_TO_SCHEDULE] more than {MAX_CONFLICTS} "
                            f"timing conflicts in block '{block.id}': "
                            "the block is refused"
                        ),
                        subject=block.id,
                    )
                )
                raise BlockFailed(diagnostics) from None
            culprits = [c for c in conflict.cycle if c.owner is not None and not c.required]
            if not culprits:
                for c in conflict.cycle:
                    diagnostics.append(
                        d.Diagnostic(
                            "error",
                            _location(c, block),
                            f"[IMPOSSIBLE_TO_SCHEDULE] required constraints conflict: {c.why}",
                            subject=_subject(c, block),
                        )
                    )
                raise BlockFailed(diagnostics) from None
            last = max(culprits, key=lambda c: _order(c, block))
            culprit = last.owner
            assert culprit is not None  # every culprit has an owner
            owner = block.behaviour(culprit)
            why = "; ".join(c.why for c in conflict.cycle if c.owner is not None)
            if owner is None:  # a <constraint> element: give up that constraint alone
                diagnostics.append(
                    d.Diagnostic(
                        "warning",
                        _location(last, block),
                        f"[IMPOSSIBLE_TO_SCHEDULE] constraint dropped: {why}",
                        subject=block.id,
                    )
                )
                dropped[culprit] = why
                continue
            _report(
                diagnostics,
                block,
                owner,
                "warning",
                "IMPOSSIBLE_TO_SCHEDULE",
                f"'{owner.id}' is dropped: its timing conflicts with the block's ({why})",
            )
            dropped[owner.id] = why
            continue
        break
    result = {(b.id, s): times[var(b.id, s)] for b in active for s in syncs[b.id]}
    return Schedule(block, result, tuple(active), dropped, plans, tuple(differences), tuple(diagnostics))


def _system(block: Block, active, syncs, problem, dropped, other_blocks, periods, lexicon, plain, warn):
    differences: list[Difference] = []

    def unresolved(constraint, ref: Ref) -> None:  # the constraint is given up, once, with a located warning
        target = block.behaviour(ref.behaviour) if ref.behaviour else None
        why = (
            f"no block '{ref.block}' is known (running or finished)"
            if ref.block is not None
            else f"no behaviour '{ref.behaviour}' in block '{block.id}'"
            if target is None
            else f"'{ref.behaviour}' is dropped"
            if ref.behaviour in dropped
            else f"'{ref.behaviour}' makes fewer than {ref.occurrence} strokes"
            if ref.occurrence > 1
            else f"{target.kind} '{target.id}' has no sync '{ref.sync}'"
        )
        warn(
            d.Diagnostic(
                "warning",
                ref.location or constraint.location or block.location or d.Location(block.source, 0),
                f"[IMPOSSIBLE_TO_SCHEDULE] <{constraint.kind}> on '{ref}' is left out: {why}",
                subject=block.id,
            )
        )

    phases: list[Phase] = []
    known = {b.id: b for b in active}
    for b in active:
        names = list(syncs[b.id])
        order = [s for s in b.syncs if s in syncs[b.id]]
        least, most = limits(b, lexicon)
        for s in names:  # no sync before the block's start
            differences.append(Difference(var(b.id, s), ORIGIN, 0.0, f"{b.id}:{s} ≥ 0"))
        for first, second in pairwise(order):
            differences.append(
                Difference(var(b.id, second), var(b.id, first), 0.0, f"{b.id}: {first} ≤ {second}", owner=None)
            )
            span = syncs[b.id][second] - syncs[b.id][first]
            if b.kind == "speech":  # rigid
                differences += equal(var(b.id, first), var(b.id, second), span, why=f"{b.id}: speech timing")
            else:
                hold = (
                    (first, second) in HOLDS
                    or (first, second) in CHEAP_PHASES
                    or b.kind == "wait"
                    or b.kind.startswith("{")
                )
                weight = GESTURE_WEIGHTS.get((first, second), CHEAP if hold else SOFT)
                phases.append(Phase(var(b.id, first), var(b.id, second), span, weight))
                bare = plain.get(b.id, syncs[b.id])  # half the phase without the nucleus's additions
                shortest = least.get(second, SHORTEST * min(span, bare[second] - bare[first]) if not hold else 0.0)
                shortest = min(shortest, most.get(second, shortest))
                if shortest > 0:  # a motion takes at least half its nominal time (or its entry's min)
                    differences.append(
                        Difference(
                            var(b.id, second),
                            var(b.id, first),
                            -shortest,
                            f"{b.id}: {first} → {second} ≥ {shortest:.3g} s",
                            owner=b.id,
                        )
                    )
                if second in most:  # and at most its entry's max
                    differences.append(
                        Difference(
                            var(b.id, first),
                            var(b.id, second),
                            most[second],
                            f"{b.id}: {first} → {second} ≤ {most[second]:.3g} s",
                            owner=b.id,
                        )
                    )
        for sync, ref in b.refs.items():
            target = _resolve(ref, b, known, syncs, dropped, problem, block, other_blocks, periods)
            if target is None:
                if b.id not in dropped:
                    dropped[b.id] = f'{sync}="{ref}" cannot be resolved'
                continue
            anchor, offset = target
            differences += equal(
                anchor,
                var(b.id, sync),
                offset,
                why=f"{b.id}:{sync} = {ref}",
                location=str(ref.location or b.location),
                owner=b.id,
                required=b.required,
            )
    for number, constraint in enumerate(block.constraints):
        key = f"@constraint{number}"
        if key in dropped:
            continue
        points: list[tuple[str, float]] = []
        for ref in ([constraint.ref] if constraint.ref else []) + list(constraint.syncs):
            target = _resolve_sync(ref, known, syncs, other_blocks, periods)
            if target is None:
                dropped[key] = f"'{ref}' cannot be resolved"
                unresolved(constraint, ref)
                points = []  # the constraint is given up
                break
            points.append(target)
        if len(points) < 2:
            continue
        location, required = str(constraint.location), constraint.required
        (anchor, offset0), rest = points[0], points[1:]
        for (point, offset), ref in zip(
            rest, constraint.syncs if constraint.ref else constraint.syncs[1:], strict=False
        ):
            why = f"{constraint.kind}: {ref} vs {constraint.ref or constraint.syncs[0]}"
            if constraint.kind == "synchronize":  # point + offset = anchor + offset0
                differences += equal(
                    anchor, point, offset0 - offset, why=why, location=location, owner=key, required=required
                )
            elif constraint.kind == "before":  # point + offset ≤ anchor + offset0
                differences.append(Difference(anchor, point, offset0 - offset, why, location, key, required))
            else:  # after: point + offset ≥ anchor + offset0
                differences.append(Difference(point, anchor, offset - offset0, why, location, key, required))
    return differences, phases


def _resolve_sync(
    ref: Ref,
    known: Mapping[str, Behaviour],
    syncs: Mapping[str, Mapping[str, float]],
    other_blocks: Mapping[str, Mapping[tuple[str, str], float]],
    periods: Mapping[str, tuple[float, int]] | None = None,
) -> tuple[str, float] | None:
    """The variable ``ref`` points at and the offset from it, or None where it points at nothing."""
    if ref.behaviour is None:  # an absolute time
        return ORIGIN, ref.offset
    if ref.sync is None:  # (a reference to a behaviour names its sync)
        return None
    if ref.occurrence > 1:  # the n-th stroke of a repeated movement: a period after the n−1-th
        every, count = (periods or {}).get(ref.behaviour, (0.0, 1))
        if ref.sync != "stroke" or ref.occurrence > count or ref.behaviour not in known:
            return None
        return var(ref.behaviour, "stroke"), ref.offset + (ref.occurrence - 1) * every
    if ref.block is not None:
        times = other_blocks.get(ref.block, {})
        t = times.get((ref.behaviour, ref.sync))
        return (ORIGIN, t + ref.offset) if t is not None else None
    if ref.behaviour not in known or ref.sync not in syncs.get(ref.behaviour, {}):
        return None
    return var(ref.behaviour, ref.sync), ref.offset


def _resolve(ref: Ref, b: Behaviour, known, syncs, dropped, problem, block: Block, other_blocks, periods):
    found = _resolve_sync(ref, known, syncs, other_blocks, periods)
    if found is not None:
        return found
    target = block.behaviour(ref.behaviour) if ref.behaviour is not None else None
    if ref.occurrence > 1 and ref.behaviour in known:
        count = periods.get(ref.behaviour, (0.0, 1))[1]
        problem(
            b,
            ref,
            f"'{ref}': '{ref.behaviour}' makes {count} stroke{'s' if count != 1 else ''} "
            f"(repetition), not {ref.occurrence}",
        )
        return None
    if ref.block is not None and ref.block not in other_blocks:
        problem(b, ref, f"'{ref}': no block '{ref.block}' is known (running or finished)")
    elif ref.behaviour in dropped:
        problem(b, ref, f"'{ref}' refers to '{ref.behaviour}', which is dropped: so is '{b.id}'")
    elif target is None:
        problem(b, ref, f"'{ref}': no behaviour '{ref.behaviour}' in block '{block.id}'")
    else:
        problem(
            b,
            ref,
            f"'{ref}': {target.kind} '{target.id}' has no sync '{ref.sync}' (its syncs: {', '.join(target.syncs)})",
        )
    return None


def _report(diagnostics, block: Block, b: Behaviour, severity: str, kind: str, message: str) -> None:
    diagnostics.append(
        d.Diagnostic(
            severity, b.location or d.Location("<bml>", 0), f"[{kind}] {message}", subject=f"{block.id}:{b.id}"
        )
    )


def _subject(c: Difference, block: Block) -> str:
    """``block:behaviour`` of the behaviour a constraint belongs to, or the block's id."""
    return f"{block.id}:{c.owner}" if c.owner and block.behaviour(c.owner) is not None else block.id


def _location(c: Difference, block: Block):
    if c.location:
        source, _, rest = c.location.rpartition(":")
        source, _, line = source.rpartition(":")
        try:
            return d.Location(source, int(line), int(rest))
        except ValueError:
            pass
    return block.location or d.Location(block.source, 0)


def _order(c: Difference, block: Block) -> tuple:
    location = _location(c, block)
    return (location.line, location.column)
