"""Compilation (the paper's Fig. 1 path): a solved block → the motion description (EMBRScript).

Each realized behaviour becomes one ``K_POSE_SEQUENCE`` for the context's instance, starting at its
solved start (``START:+ms``, from when the block is submitted), whose key poses sit at its solved
syncs; every sync that has a key pose carries ``FEEDBACK_ID:block:behaviour:sync`` so that its
feedback comes from the engine when the key pose is actually reached. Syncs that fall together share
a key pose (one constraint per feedback id). What each behaviour's key poses are is its compiler's
(:mod:`.behaviours`, one module per family, for the body in the :class:`~.context.CompileContext`);
what is done here is the block's: where the body stands and looks as each behaviour starts, two
behaviours on one channel (:func:`channels`), a gesture's expressivity as a nucleus placed so that
its syncs land on their solved times, and the sequences.
"""

from __future__ import annotations

from collections.abc import Mapping
from itertools import pairwise

import attrs
import numpy as np

from embr_kernel.contracts import expressivity, timeline
from embr_kernel.core import description as d
from embr_kernel.core.numbers import plain_number

from . import inline, locomotion
from .behaviours import keys_of, registry
from .behaviours.face import face_change
from .behaviours.gaze import attention, dynamic, gaze_point
from .behaviours.gesture import gesture_keys
from .behaviours.head import head_change
from .body import REFERENCE, Body
from .context import Attention, CompileContext, Keys
from .lexicon import Lexicon
from .model import PROJECT, Behaviour

__all__ = [
    "Attention",
    "Body",
    "CompileContext",
    "attention",
    "channels",
    "compile_block",
    "dynamic",
    "expressive_syncs",
    "expressivity_of",
    "face_change",
    "gaze_point",
    "head_change",
]


def compile_block(context: CompileContext, compiled: dict | None = None) -> tuple[d.Script, list[d.Diagnostic]]:
    """The description of the solved block ``context.schedule``, and what could not be realized
    (warnings). ``compiled``, if given, gets each realized behaviour's id → when another took its
    channel (None: never)."""
    schedule, body = context.schedule, context.body
    block = schedule.block
    compilers = registry(context.elements)
    standing, _ = locomotion.grounds(schedule, context.targets, context.lexicon, body.ground, body.leg)
    looks, _ = attention(schedule, context.targets, body.eyes, context.looking)
    sequences: list[d.Item] = []
    diagnostics: list[d.Diagnostic] = []
    made: list[tuple[Behaviour, dict[str, float], Keys]] = []  # what each behaviour makes, before sharing

    def warn(b: Behaviour, message: str) -> None:
        diagnostics.append(
            d.Diagnostic(
                "warning",
                b.location or block.location or d.Location(block.source, 1),
                message,
                subject=f"{block.id}:{b.id}",
            )
        )

    for b in schedule.realized:
        times = {s: schedule.time(b.id, s) for s in b.syncs if (b.id, s) in schedule.times}
        here = attrs.evolve(context, body=attrs.evolve(body, ground=standing[b.id]), looking=looks[b.id])
        try:
            keys = keys_of(b, times, here, compilers)
        except LookupError as error:
            warn(b, str(error))
            continue
        if keys is None:
            warn(b, f"[BEHAVIOR_TYPE_NOT_SUPPORTED] <{b.kind}> is timed but not realized yet")
            continue
        made.append((b, times, keys))
    cut: dict[str, float] = {}
    for b, times, keys in _share_channels(made, diagnostics, block, cut):
        if compiled is not None:
            compiled[b.id] = cut.get(b.id)
        problems = compilers[b.kind].problems if b.kind in compilers else None
        for message in problems(b, context) if problems else ():
            warn(b, message)
        who = b.attributes.get(f"{{{PROJECT}}}character") or context.instance  # a pre-1.0 per-behaviour agent
        sequence = _sequence(block.id, b, who, times["start"], keys)
        if sequence is None:
            continue
        greta: Mapping[str, str] = next(
            (a for tag, a in b.children if tag == "description" and a.get("type") == "gretabml"), {}
        )
        for quality_name, meaning in (("OPN.value", "openness"), ("TEN.value", "tension")):
            if _number(greta.get(quality_name)) != 0.0:
                warn(
                    b, f"[CUSTOM_ATTRIBUTE_NOT_SUPPORTED] {quality_name} ({meaning}) has no EMBR realization: left out"
                )
        quality = expressivity_of(b, context.lexicon)
        if quality is not None and b.kind == "gesture":
            nucleus = d.Nucleus(NUCLEUS_BASE + len(sequences), *quality)
            sequence, note = _expressive(sequence, nucleus, f"{block.id}:{b.id}:stroke")
            sequences.append(nucleus)
            if note:
                warn(b, note)
        sequences.append(sequence)
    return d.Script(tuple(sequences), source=block.source), diagnostics


#: What a behaviour needs to itself: two at once on one of these, the later one wins.
CHANNEL_OF_GROUP = {"rarm": "the right arm", "rhand": "the right arm", "larm": "the left arm", "lhand": "the left arm"}
CHANNEL_OF_KIND = {"head": "the head", "headDirectionShift": "the head", "gaze": "the gaze", "gazeShift": "the gaze"}


def channels(kind: str, constraints) -> set[str]:
    """What a behaviour of ``kind`` with these constraints needs to itself (an arm, the head, the gaze)."""
    if kind in CHANNEL_OF_KIND:
        return {CHANNEL_OF_KIND[kind]}
    if kind in ("gesture", "pointing"):
        return {
            CHANNEL_OF_GROUP[c.body_group] for c in constraints if getattr(c, "body_group", None) in CHANNEL_OF_GROUP
        }
    return set()


def _channels(b: Behaviour, keys) -> set[str]:
    return channels(b.kind, [c for _, _, constraints in keys for c in constraints])


def _on(channel: str, c) -> bool:
    """Whether constraint ``c`` drives ``channel`` (an arm's groups; all of a head or gaze behaviour's)."""
    return channel in CHANNEL_OF_KIND.values() or CHANNEL_OF_GROUP.get(getattr(c, "body_group", "")) == channel


def _share_channels(made: list, diagnostics: list, block, cut: dict | None = None) -> list:
    """Behaviours that need the same channel (an arm, the head, the gaze): where two overlap, the
    later one (by start, then as written) wins — the earlier one's constraints on that channel from
    the later's start on are left out (``cut``: behaviour id → when), with one warning naming both;
    where the pause between them is shorter than the earlier's retraction and the later's
    preparation, the earlier holds its relax pose on that channel instead of returning to rest
    (co-articulation)."""
    keys = [list(k) for _, _, k in made]
    users: dict[str, list] = {}
    for n, (b, times, k) in enumerate(made):
        for channel in _channels(b, k):
            users.setdefault(channel, []).append((times.get("start", 0.0), n))
    warned = set()
    for channel, listed in users.items():
        listed.sort()
        for (_, n), (start, m) in pairwise(listed):
            (first, early, _), (later, late, _) = made[n], made[m]
            end = early.get("end", start)
            if start < end - 1e-6:
                keys[n] = [
                    (t, sync, tuple(c for c in cs if not _on(channel, c)) if t > start + 1e-6 else cs)
                    for t, sync, cs in keys[n]
                ]
                if cut is not None:
                    cut[first.id] = min(cut.get(first.id, start), start)
                if (n, m) not in warned:
                    warned.add((n, m))
                    diagnostics.append(
                        d.Diagnostic(
                            "warning",
                            first.location or block.location,
                            (
                                f"[IMPOSSIBLE_TO_SCHEDULE] {later.kind} '{later.id}' takes {channel} from {first.kind} "
                                f"'{first.id}' at {max(start, 0.0):.3f} s: "
                                f"'{first.id}' stops there (the later one wins)"
                            ),
                            subject=f"{block.id}:{first.id}",
                        )
                    )
            elif (
                "relax" in early
                and "ready" in late
                and start - early["relax"] < (end - early["relax"]) + (late["ready"] - start)
            ):
                relaxed = next((cs for t, sync, cs in keys[n] if sync == "relax"), None)
                if relaxed is not None:  # hold the relax pose on this channel: no rest in between
                    keys[n] = [
                        (
                            t,
                            sync,
                            tuple(c for c in cs if not _on(channel, c)) + tuple(c for c in relaxed if _on(channel, c))
                            if sync == "end"
                            else cs,
                        )
                        for t, sync, cs in keys[n]
                    ]
    return [(b, times, k) for (b, times, _), k in zip(made, keys, strict=True)]


def _number(text) -> float:
    """A number the reader already checked (a bad one was reported and dropped there), else 0."""
    number = plain_number(str(text).strip()) if text is not None else None
    return number if number is not None else 0.0


NUCLEUS_BASE = 9000  # nucleus ids of compiled behaviours (a block's own scripts use small ones)
QUALITIES = (("spc", "SPC.value"), ("tmp", "TMP.value"), ("pwr", "PWR.value"), ("fld", "FLD.value"))


def expressivity_of(b: Behaviour, lexicon: Lexicon) -> tuple[float, float, float, float] | None:
    """(spatial, temporal, power, fluidity) of a behaviour: the project's attributes (``embr:spc``
    …) over a Greta ``<description type="gretabml">`` over the lexicon entry's defaults; None if all 0.
    A behaviour realized by an inline EMBRScript description takes the project's attributes only."""
    scripted = inline.description_of(b) is not None
    greta: Mapping[str, str] = (
        {}
        if scripted
        else next(
            (attrs_ for tag, attrs_ in b.children if tag == "description" and attrs_.get("type") == "gretabml"), {}
        )
    )
    defaults: Mapping[str, float] = {}
    if b.kind == "gesture" and not scripted:
        try:
            defaults = lexicon.find("gesture", b.attributes.get("lexeme", "")).expressivity
        except LookupError:
            pass
    values = []
    for (short, element), name in zip(QUALITIES, ("spatial", "temporal", "power", "fluidity"), strict=True):
        given = b.attributes.get(f"{{{PROJECT}}}{short}", greta.get(element))
        values.append(_number(given) if given not in (None, "") else float(defaults.get(name, 0.0)))
    if not any(values):
        return None
    spatial, temporal, power, fluidity = values
    return (spatial, temporal, power, fluidity)


def _transformed(sequence: d.Sequence, nucleus: d.Nucleus, points: list[float]) -> list[float]:
    """Where the engine's expressivity puts each key pose of ``sequence`` (ms from its start) when
    their time points are ``points`` (ms): the nucleus's temporal effects, as the engine applies them."""
    elements = tuple(
        attrs.evolve(e, time_point=d.TimePoint(p, True)) for e, p in zip(sequence.elements, points, strict=True)
    )
    _, before = timeline.timeline(attrs.evolve(sequence, start=d.Start("relative", 0.0), elements=elements), 0.0, 0.0)
    (after,), _ = expressivity.apply(
        [expressivity.Bound("", before, lambda group, joint: np.zeros(3))], {nucleus.id: nucleus}
    )
    return [k.stop * 1000.0 for k in after if k.added is None]


def _bound(sequence: d.Sequence, nucleus: d.Nucleus, stroke_id: str) -> tuple[d.Sequence, int | None]:
    """``sequence`` with its stroke key pose (the one carrying ``stroke_id``) bound to ``nucleus``,
    and that key's index (None, and the sequence as it was, if no key carries it)."""
    index = next(
        (
            i
            for i, k in enumerate(sequence.elements)
            if any(c.feedback_id == stroke_id for c in getattr(k, "constraints", ()))
        ),
        None,
    )
    if index is None:
        return sequence, None
    elements = list(sequence.elements)
    stroke = elements[index]
    assert isinstance(stroke, d.KeyPose)  # only a key pose has constraints to carry the id
    elements[index] = attrs.evolve(stroke, nucleus=nucleus.id)
    return attrs.evolve(sequence, elements=tuple(elements)), index


def _expressive(sequence: d.Sequence, nucleus: d.Nucleus, stroke_id: str) -> tuple[d.Sequence, str | None]:
    """The gesture's stroke key bound to ``nucleus``, its key poses placed so that, once the engine
    has applied the nucleus (wind-up, holds, temporal extent), each lands at its solved time: the
    stroke's time point is brought forward by what the nucleus adds before it, the later ones with
    it. Where the nucleus needs more time before the stroke than the key pose before it leaves, the
    sequence starts earlier by the rest (the poses before the stroke come that much early)."""
    bound, index = _bound(sequence, nucleus, stroke_id)
    if index is None:
        return sequence, None
    elements = list(bound.elements)
    wanted = [e.time_point.value for e in elements]
    earliest = (wanted[index - 1] if index else 0.0) + 1.0

    def placed(x: float) -> list[float]:  # the stroke at x, the later keys moved with it
        return wanted[:index] + [x + w - wanted[index] for w in wanted[index:]]

    low, high = earliest, wanted[index]
    if _transformed(bound, nucleus, placed(low))[index] > wanted[index]:
        high = low  # no room: as early as it goes, and the sequence starts earlier by the rest
    else:
        for _ in range(20):  # the stroke lands later the later it is placed: bisect (to 0.01 ms)
            middle = (low + high) / 2.0
            low, high = (
                (middle, high) if _transformed(bound, nucleus, placed(middle))[index] < wanted[index] else (low, middle)
            )
    points = placed(high)
    for _ in range(3):  # what follows the stroke: each onto its own solved time
        landed = _transformed(bound, nucleus, points)
        shift = landed[index] - wanted[index]
        points[index + 1 :] = [
            p - (got - w - shift)
            for p, got, w in zip(points[index + 1 :], landed[index + 1 :], wanted[index + 1 :], strict=True)
        ]
        if any(b <= a for a, b in pairwise(points[index:])):  # out of order: the stroke's placing alone
            points = placed(high)
            break
    landed = _transformed(bound, nucleus, points)
    early = max(landed[index] - wanted[index], 0.0)
    elements = [
        attrs.evolve(e, time_point=d.TimePoint(round(p, 3), True)) for e, p in zip(elements, points, strict=True)
    ]
    start, note = sequence.start.value - early, None
    late = max((got - early - w for got, w in zip(landed[index + 1 :], wanted[index + 1 :], strict=True)), default=0.0)
    if start < -0.5:
        note = (
            f"[IMPOSSIBLE_TO_SCHEDULE] the expressivity of '{stroke_id}' needs {-start:.0f} ms before the "
            "block starts: its stroke is late by that much"
        )
    elif late > 1000.0 / 60.0:
        note = (
            f"[IMPOSSIBLE_TO_SCHEDULE] the expressivity of '{stroke_id}' needs {late:.0f} ms more after the "
            "stroke than the block leaves: what follows it is late by up to that much"
        )
    start = max(start, 0.0)
    return attrs.evolve(bound, elements=tuple(elements), start=d.Start("relative", round(start, 3))), note


def expressive_syncs(b: Behaviour, syncs: Mapping[str, float], lexicon: Lexicon) -> dict[str, float]:
    """A gesture's nominal syncs (seconds from its start) as its expressivity makes them: what the
    solver plans with, so a nucleus's temporal effects shape the timing of what is not synced."""
    quality = expressivity_of(b, lexicon)
    if quality is None:
        return dict(syncs)
    try:
        keys = gesture_keys(b, syncs, lexicon, REFERENCE)  # a nucleus's timing is the same on any body
    except (LookupError, KeyError):
        return dict(syncs)
    nucleus = d.Nucleus(NUCLEUS_BASE, *quality)
    sequence = _sequence("_", b, "_", 0.0, keys)
    if sequence is None:  # no key pose to bind
        return dict(syncs)
    bound, index = _bound(sequence, nucleus, f"_:{b.id}:stroke")
    if index is None:
        return dict(syncs)
    elements = bound.elements
    landed = _transformed(bound, nucleus, [e.time_point.value for e in elements])
    made = dict(syncs)
    for element, at in zip(elements, landed, strict=True):
        assert isinstance(element, d.KeyPose)  # _sequence makes key poses only
        for c in element.constraints:
            if c.feedback_id:
                made[c.feedback_id.rsplit(":", 1)[1]] = at / 1000.0
    ordered, last = {}, 0.0
    for sync in b.syncs:  # keep the standard order (the end hold may have been shortened)
        if sync in made:
            ordered[sync] = last = max(made[sync], last)
    return ordered


def _sequence(block_id: str, b: Behaviour, character: str, start: float, keys) -> d.Sequence | None:
    """``keys``: (time, sync or None, constraints) in time order → key poses, coincident ones merged."""
    merged: list[list] = []
    for time, sync, constraints in sorted(keys, key=lambda k: k[0]):
        feedback = f"{block_id}:{b.id}:{sync}" if sync else None
        if merged and abs(time - merged[-1][0]) < 1e-4:
            entry = merged[-1]
            entry[1] += [c for c in constraints if not _same_kind(c, entry[1])]
        else:
            entry = [time, list(constraints), []]
            merged.append(entry)
        if feedback:
            entry[2].append(feedback)
    elements: list[d.KeyPose] = []
    for time, constraints, feedback in merged:
        if not constraints:
            continue
        tagged = (
            [attrs.evolve(constraints[0], feedback_id=feedback[0])] + list(constraints[1:])
            if feedback
            else list(constraints)
        )
        tagged += [attrs.evolve(constraints[0], feedback_id=f) for f in feedback[1:]]
        at = max(round((time - start) * 1000.0, 3), 1.0)
        if elements and at <= elements[-1].time_point.value:
            at = elements[-1].time_point.value + 1.0
        elements.append(d.KeyPose(d.TimePoint(at, relative=True), tuple(tagged)))
    if not elements:
        return None
    return d.Sequence(character, d.Start("relative", round(start * 1000.0, 3)), tuple(elements))


def _same_kind(c, others) -> bool:
    return any(
        type(o) is type(c)
        and getattr(o, "body_group", None) == getattr(c, "body_group", None)
        and getattr(o, "morph", None) == getattr(c, "morph", None)
        for o in others
    )
