"""Compilation (the paper's Fig. 1 path): a solved block → the motion description (EMBRScript).

Each realized behaviour becomes one ``K_POSE_SEQUENCE`` starting at its solved start (``START:+ms``,
from when the block is submitted) whose key poses sit at its solved syncs; every sync that has a key
pose carries ``FEEDBACK_ID:block:behaviour:sync`` so that its feedback comes from the engine when
the key pose is actually reached. Syncs that fall together share a key pose (one constraint per
feedback id). What each behaviour becomes:

- ``gesture``: the lexicon entry's key poses for the hand(s) ``mode`` asks for; ``strokeStart``
  holds the ready pose, ``strokeEnd`` and ``relax`` the stroke's (or the entry's strokeEnd pose), and
  ``end`` returns the arms and hands to the character's rest pose;
- ``head``: look-at key poses of ``headNeck``, their offsets from straight ahead scaled by ``amount``,
  ``repetition`` strokes in a row;
- ``gaze``: a look-at of the group ``influence`` names (EYES → eyes, NECK/HEAD → headNeck, SHOULDER →
  headThorax, WAIST/WHOLE → headAbdomen), turned by ``offsetAngle`` toward ``offsetDirection``, back to
  straight ahead at ``end``; ``gazeShift`` stays;
- ``faceLexeme`` / ``faceFacs``: the lexicon's morph weights × ``amount``, reached at ``attackPeak``,
  held to ``relax``, gone by ``end`` (``faceShift`` stays);
- ``speech``: viseme morph keys from the speech plan, and a channel-holding key at each sync mark;
- ``headDirectionShift``: headNeck turns to its target by ``stroke`` and stays there;
- ``posture`` / ``postureShift`` / ``locomotion``: ``ROOT_CONSTRAINT`` key poses and pose parts
  (:mod:`.locomotion`);
- ``<embr:script>`` and behaviours with an inline EMBRScript description: its key poses, warped
  onto the solved syncs (:mod:`.inline`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import attrs

from embr_kernel.core import description as d
from embr_kernel.core.numbers import plain_number

from . import inline, locomotion
from .lexicon import Lexicon
from .locomotion import Ground
from .model import BMLT, PROJECT, Behaviour
from .targets import BUILT_IN as TARGETS
from .timing import Schedule, period, repetition

DEFAULT_CHARACTER = "Amber"
INFLUENCE = {"EYES": "eyes", "NECK": "headNeck", "HEAD": "headNeck", "SHOULDER": "headThorax",
             "WAIST": "headAbdomen", "WHOLE": "headAbdomen"}
DIRECTIONS = {"RIGHT": (-1, 0), "LEFT": (1, 0), "UP": (0, 1), "DOWN": (0, -1), "UPRIGHT": (-1, 1),
              "UPLEFT": (1, 1), "DOWNLEFT": (1, -1), "DOWNRIGHT": (-1, -1)}
REST_POSE = "neutral"


def compile_block(schedule: Schedule, lexicon: Lexicon, targets: Mapping[str, tuple] | None = None,
                  character: str | None = None, elements: Mapping[str, object] | None = None,
                  body: Body | None = None, tracking: bool = False, looking: Attention | None = None,
                  compiled: dict | None = None) -> tuple[d.Script, list[d.Diagnostic]]:
    """The description of a solved block, and what could not be realized (warnings). ``compiled``,
    if given, gets each realized behaviour's id → when another took its channel (None: never). ``looking``:
    the gaze and head defaults it starts with (earlier blocks' shifts). ``tracking``:
    a BMLRealizer follows dynamic gazes' targets (else they look where the target is now). ``targets``:
    the gaze and pointing targets by name (default: the built-in ones, :mod:`.targets`); ``elements``: the extension handlers;
    ``body``: the character's shoulders and arm length (default: the default character's)."""
    from .extensions import handlers
    elements = handlers() if elements is None else elements
    block = schedule.block
    targets = targets if targets is not None else TARGETS
    name = character or block.character or DEFAULT_CHARACTER
    sequences, diagnostics = [], []
    body = body or Body()
    standing, _ = locomotion.grounds(schedule, targets, lexicon, body.ground, body.leg)
    looks, _ = attention(schedule, targets, looking or Attention())
    made = []
    for b in schedule.realized:
        times = {s: schedule.time(b.id, s) for s in b.syncs if (b.id, s) in schedule.times}
        try:
            keys = _keys(b, times, lexicon, targets, schedule, elements, attrs.evolve(body, ground=standing[b.id]),
                         tracking, looks[b.id])
        except LookupError as error:
            diagnostics.append(d.Diagnostic("warning", b.location or block.location, str(error),
                                            subject=f"{block.id}:{b.id}"))
            continue
        if keys is None:
            diagnostics.append(d.Diagnostic("warning", b.location or block.location,
                                            f"[BEHAVIOR_TYPE_NOT_SUPPORTED] <{b.kind}> is timed but not realized yet",
                                            subject=f"{block.id}:{b.id}"))
            continue
        made.append((b, times, keys))
    cut: dict[str, float] = {}
    for b, times, keys in _share_channels(made, diagnostics, block, cut):
        if compiled is not None:
            compiled[b.id] = cut.get(b.id)
        if b.kind in ("posture", "postureShift"):
            diagnostics += [d.Diagnostic("warning", b.location or block.location, m, subject=f"{block.id}:{b.id}")
                            for m in locomotion.posture_problems(b, lexicon)]
        who = b.attributes.get(f"{{{PROJECT}}}character") or name  # a pre-1.0 per-behaviour agent
        sequence = _sequence(block.id, b, who, times["start"], keys)
        if sequence is None:
            continue
        greta = next((a for tag, a in b.children if tag == "description" and a.get("type") == "gretabml"), {})
        for quality_name, meaning in (("OPN.value", "openness"), ("TEN.value", "tension")):
            if _number(greta.get(quality_name)) != 0.0:
                diagnostics.append(d.Diagnostic("warning", b.location or block.location,
                                                f"[CUSTOM_ATTRIBUTE_NOT_SUPPORTED] {quality_name} ({meaning}) has no "
                                                "EMBR realization: left out", subject=f"{block.id}:{b.id}"))
        if b.kind == "locomotion" and (b.attributes.get("manner") or "WALK").upper() not in d.GAITS:
            diagnostics.append(d.Diagnostic("warning", b.location or block.location, (
                f"[CUSTOM_ATTRIBUTE_NOT_SUPPORTED] locomotion '{b.id}': manner '{b.attributes['manner']}' is "
                f"walked (realized: {', '.join(d.GAITS)})"), subject=f"{block.id}:{b.id}"))
        quality = expressivity_of(b, lexicon)
        if quality is not None and b.kind == "gesture":
            nucleus = d.Nucleus(NUCLEUS_BASE + len(sequences), *quality)
            sequence, note = _expressive(sequence, nucleus, f"{block.id}:{b.id}:stroke")
            sequences.append(nucleus)
            if note:
                diagnostics.append(d.Diagnostic("warning", b.location or block.location, note,
                                                subject=f"{block.id}:{b.id}"))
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
        return {CHANNEL_OF_GROUP[c.body_group] for c in constraints if getattr(c, "body_group", None) in CHANNEL_OF_GROUP}
    return set()


def _channels(b: Behaviour, keys) -> set[str]:
    return channels(b.kind, [c for _, _, constraints in keys for c in constraints])


def _on(channel: str, c) -> bool:
    """Whether constraint ``c`` drives ``channel`` (an arm's groups; all of a head or gaze behaviour's)."""
    return channel in CHANNEL_OF_KIND.values() or CHANNEL_OF_GROUP.get(getattr(c, "body_group", None)) == channel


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
        for (_, n), (start, m) in zip(listed, listed[1:]):
            (first, early, _), (later, late, _) = made[n], made[m]
            end = early.get("end", start)
            if start < end - 1e-6:
                keys[n] = [(t, sync, tuple(c for c in cs if not _on(channel, c)) if t > start + 1e-6 else cs)
                           for t, sync, cs in keys[n]]
                if cut is not None:
                    cut[first.id] = min(cut.get(first.id, start), start)
                if (n, m) not in warned:
                    warned.add((n, m))
                    diagnostics.append(d.Diagnostic("warning", first.location or block.location, (
                        f"[IMPOSSIBLE_TO_SCHEDULE] {later.kind} '{later.id}' takes {channel} from {first.kind} "
                        f"'{first.id}' at {max(start, 0.0):.3f} s: '{first.id}' stops there (the later one wins)"),
                        subject=f"{block.id}:{first.id}"))
            elif "relax" in early and "ready" in late and \
                    start - early["relax"] < (end - early["relax"]) + (late["ready"] - start):
                relaxed = next((cs for t, sync, cs in keys[n] if sync == "relax"), None)
                if relaxed is not None:  # hold the relax pose on this channel: no rest in between
                    keys[n] = [(t, sync, tuple(c for c in cs if not _on(channel, c)) +
                                tuple(c for c in relaxed if _on(channel, c)) if sync == "end" else cs)
                               for t, sync, cs in keys[n]]
    return [(b, times, k) for (b, times, _), k in zip(made, keys)]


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
    greta = {} if scripted else next((attrs_ for tag, attrs_ in b.children if tag == "description" and
                                      attrs_.get("type") == "gretabml"), {})
    defaults = {}
    if b.kind == "gesture" and not scripted:
        try:
            defaults = lexicon.find("gesture", b.attributes.get("lexeme", "")).expressivity
        except LookupError:
            pass
    values = []
    for (short, element), name in zip(QUALITIES, ("spatial", "temporal", "power", "fluidity")):
        given = b.attributes.get(f"{{{PROJECT}}}{short}", greta.get(element))
        values.append(_number(given) if given not in (None, "") else float(defaults.get(name, 0.0)))
    return tuple(values) if any(values) else None


def _transformed(sequence: d.Sequence, nucleus: d.Nucleus, points: list[float]) -> list[float]:
    """Where the engine's expressivity puts each key pose of ``sequence`` (ms from its start) when
    their time points are ``points`` (ms): the nucleus's temporal effects, as the engine applies them."""
    from embr_kernel.contracts import expressivity
    elements = tuple(attrs.evolve(e, time_point=d.TimePoint(p, True)) for e, p in zip(sequence.elements, points))
    _, before = expressivity.timeline(attrs.evolve(sequence, start=d.Start("relative", 0.0), elements=elements),
                                      0.0, 0.0)
    (after,), _ = expressivity.apply([expressivity.Bound("", before, lambda group, joint: (0.0, 0.0, 0.0))],
                                     {nucleus.id: nucleus})
    return [k.stop * 1000.0 for k in after if k.added is None]


def _bound(sequence: d.Sequence, nucleus: d.Nucleus, stroke_id: str) -> tuple[d.Sequence, int | None]:
    """``sequence`` with its stroke key pose (the one carrying ``stroke_id``) bound to ``nucleus``,
    and that key's index (None, and the sequence as it was, if no key carries it)."""
    index = next((i for i, k in enumerate(sequence.elements) if any(
        c.feedback_id == stroke_id for c in getattr(k, "constraints", ()))), None)
    if index is None:
        return sequence, None
    elements = list(sequence.elements)
    elements[index] = attrs.evolve(elements[index], nucleus=nucleus.id)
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
            low, high = (middle, high) if _transformed(bound, nucleus, placed(middle))[index] < wanted[index] else \
                (low, middle)
    points = placed(high)
    for _ in range(3):  # what follows the stroke: each onto its own solved time
        landed = _transformed(bound, nucleus, points)
        shift = landed[index] - wanted[index]
        points[index + 1:] = [p - (got - w - shift) for p, got, w in zip(points[index + 1:], landed[index + 1:],
                                                                          wanted[index + 1:])]
        if any(b <= a for a, b in zip(points[index:], points[index + 1:])):
            points = placed(high)
            break
    landed = _transformed(bound, nucleus, points)
    early = max(landed[index] - wanted[index], 0.0)
    elements = [attrs.evolve(e, time_point=d.TimePoint(round(p, 3), True)) for e, p in zip(elements, points)]
    start, note = sequence.start.value - early, None
    late = max((got - early - w for got, w in zip(landed[index + 1:], wanted[index + 1:])), default=0.0)
    if start < -0.5:
        note = (f"[IMPOSSIBLE_TO_SCHEDULE] the expressivity of '{stroke_id}' needs {-start:.0f} ms before the "
                "block starts: its stroke is late by that much")
    elif late > 1000.0 / 60.0:
        note = (f"[IMPOSSIBLE_TO_SCHEDULE] the expressivity of '{stroke_id}' needs {late:.0f} ms more after the "
                "stroke than the block leaves: what follows it is late by up to that much")
    start = max(start, 0.0)
    return attrs.evolve(bound, elements=tuple(elements), start=d.Start("relative", round(start, 3))), note


def expressive_syncs(b: Behaviour, syncs: Mapping[str, float], lexicon: Lexicon) -> dict[str, float]:
    """A gesture's nominal syncs (seconds from its start) as its expressivity makes them: what the
    solver plans with, so a nucleus's temporal effects shape the timing of what is not synced."""
    quality = expressivity_of(b, lexicon)
    if quality is None:
        return dict(syncs)
    try:
        keys = _gesture(b, syncs, lexicon, Body())
    except (LookupError, KeyError):
        return dict(syncs)
    nucleus = d.Nucleus(NUCLEUS_BASE, *quality)
    bound, index = _bound(_sequence("_", b, DEFAULT_CHARACTER, 0.0, keys), nucleus, f"_:{b.id}:stroke")
    if index is None:
        return dict(syncs)
    elements = bound.elements
    landed = _transformed(bound, nucleus, [e.time_point.value for e in elements])
    made = dict(syncs)
    for element, at in zip(elements, landed):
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
    elements = []
    for time, constraints, feedback in merged:
        if not constraints:
            continue
        tagged = [attrs.evolve(constraints[0], feedback_id=feedback[0])] + list(constraints[1:]) if feedback else \
            list(constraints)
        tagged += [attrs.evolve(constraints[0], feedback_id=f) for f in feedback[1:]]
        at = max(round((time - start) * 1000.0, 3), 1.0)
        if elements and at <= elements[-1].time_point.value:
            at = elements[-1].time_point.value + 1.0
        elements.append(d.KeyPose(d.TimePoint(at, relative=True), tuple(tagged)))
    if not elements:
        return None
    return d.Sequence(character, d.Start("relative", round(start * 1000.0, 3)), tuple(elements))


def _same_kind(c, others) -> bool:
    return any(type(o) is type(c) and getattr(o, "body_group", None) == getattr(c, "body_group", None) and
               getattr(o, "morph", None) == getattr(c, "morph", None) for o in others)


def _keys(b: Behaviour, times, lexicon: Lexicon, targets, schedule: Schedule, elements, body: Body,
          tracking: bool = False, looking: Attention = None):
    looking = looking or Attention()
    kind = b.kind
    if inline.script_of(b) is not None:  # inline EMBRScript, as written (its targets are the script's)
        return inline.keys(b, times, b.syncs)
    if kind.startswith("{"):  # an extension element: its handler's key poses, if any
        made = getattr(elements.get(kind), "keys", None)
        return made(b, times) if made else []
    if kind == "gesture":
        return [(t, sync, body.ground.apply(c)) for t, sync, c in _gesture(b, times, lexicon, body)]
    if kind == "head":
        if looking.head is not None:  # around the headDirectionShift's point (a place in the scene)
            return _head(b, times, lexicon, looking.head)
        return [(t, sync, body.ground.apply(c)) for t, sync, c in _head(b, times, lexicon)]
    if kind in ("gaze", "gazeShift"):
        return _gaze(b, times, targets, body.ground, tracking, looking.gaze)
    if kind == "pointing":
        return _pointing(b, times, targets, body)
    if kind in ("faceLexeme", "faceFacs", "faceShift"):
        return _face(b, times, lexicon)
    if kind == "speech":
        return _speech(b, times, schedule.speech[b.id])
    if kind in ("posture", "postureShift"):
        return locomotion.posture_keys(b, times, lexicon, body.ground, body.leg, REST_POSE)
    if kind == "locomotion":
        return locomotion.locomotion_keys(b, times, targets, body.ground)
    if kind == "headDirectionShift":
        return _head_direction(b, times, targets)
    if kind == "wait":
        return []  # a wait is its timing: nothing moves
    return None


def _gesture(b: Behaviour, times, lexicon: Lexicon, body: Body):
    entry = lexicon.find("gesture", b.attributes["lexeme"])
    poses = {k.sync: body.fit(k.constraints) for k in entry.for_hands(b.attributes.get("mode"))}
    ready = poses.get("ready") or poses.get("stroke")
    stroke = poses.get("stroke") or ready
    after = poses.get("strokeEnd") or stroke
    groups = sorted({c.body_group for c in stroke if isinstance(c, d.PositionConstraint)})
    hands = {"rarm": "rhand", "larm": "lhand"}
    rest = tuple(d.PoseTarget(g, REST_POSE) for g in groups) + \
        tuple(d.PoseTarget(hands[g], REST_POSE) for g in groups if g in hands)
    plan = {"ready": ready, "strokeStart": ready, "stroke": stroke, "strokeEnd": after, "relax": after, "end": rest}
    keys = [(times[s], s, plan[s]) for s in plan if s in times]
    count = repetition(b)
    every = period(b, lexicon)
    if count > 1 and "strokeEnd" in times:  # the repeats fit between the solved stroke and strokeEnd
        every = min(every, max(times["strokeEnd"] - times["stroke"], 0.0) / (count - 1))
    for k in range(2, count + 1):  # the stroke again: back to its start, then through it
        keys.append((times["stroke"] + (k - 1.5) * every, None, ready))
        keys.append((times["stroke"] + (k - 1) * every, None, stroke))
    return keys


def _head(b: Behaviour, times, lexicon: Lexicon, facing=None):
    """The entry's look-at keys, scaled by ``amount``, its stroke repeated ``repetition`` times
    between the solved stroke and strokeEnd; made around ``facing`` (a headDirectionShift's point:
    the entry's offsets from straight ahead turned and scaled onto it), else straight ahead."""
    entry = lexicon.find("head", b.attributes["lexeme"])
    neutral = getattr(lexicon, "neutral", (0.0, -2.0, 0.73))
    amount = float(b.attributes.get("amount", 1.0) or 1.0)
    onto = _around(neutral, facing) if facing is not None else (lambda p: p)

    def look(target):
        return (d.LookAtConstraint("headNeck", onto(tuple(n + (t - n) * amount for n, t in zip(neutral, target)))),)

    keys = [(times[s], s, look(neutral)) for s in ("ready", "strokeStart") if s in times]
    repetition = max(int(float(b.attributes.get("repetition", 1) or 1)), 1)
    nominal = entry.syncs
    first = nominal["stroke"]
    span = max(nominal["strokeEnd"] - first, 1e-3)  # one cycle's keys lie in [stroke, strokeEnd]
    cycle = (times["strokeEnd"] - times["stroke"]) / repetition
    for r in range(repetition):
        for n, (sync, target) in enumerate(entry.keys):
            fraction = min(max((nominal.get(sync, first) - first) / span, 0.0), 1.0)
            at = times["stroke"] + (r + fraction) * cycle
            label = sync if (r == 0 and sync == "stroke") or (r == repetition - 1 and sync != "stroke") else None
            keys.append((at, label if label in times else None, look(target)))
    for sync in ("strokeEnd", "relax", "end"):
        if sync in times and not any(k[1] == sync for k in keys):
            keys.append((times[sync], sync, look(neutral)))
    return keys


def gaze_point(b: Behaviour, targets) -> tuple[str, tuple[float, float, float]]:
    """(group, point) a gaze looks with and at: its target turned by ``offsetAngle`` toward
    ``offsetDirection``, by the group ``influence`` names."""
    name = b.attributes.get("target", "")
    if name not in targets:
        raise LookupError(f"[NO_SUCH_TARGET] gaze '{b.id}': no target '{name}' (known: {', '.join(sorted(targets))})")
    x, y, z = targets[name]
    angle = math.radians(float(b.attributes.get("offsetAngle", 0.0) or 0.0))
    dx, dz = DIRECTIONS.get((b.attributes.get("offsetDirection") or "RIGHT").upper(), (0, 0))
    distance = math.hypot(x, y) or 1.0
    target = (x + dx * distance * math.tan(angle), y, z + dz * distance * math.tan(angle))
    return INFLUENCE.get((b.attributes.get("influence") or "HEAD").upper(), "headNeck"), target


def dynamic(b: Behaviour) -> bool:
    """A gaze that follows its target as it moves (``bmlt:dynamic="true"``)."""
    return b.kind == "gaze" and (b.attributes.get(f"{{{BMLT}}}dynamic") or "").strip().lower() == "true"


@attrs.frozen
class Attention:
    """Where the character looks by default: the last ``gazeShift``'s point (a gaze returns there)
    and the last ``headDirectionShift``'s (head movements are made around it); None: straight ahead."""

    gaze: tuple[float, float, float] | None = None
    head: tuple[float, float, float] | None = None


def attention(schedule: Schedule, targets, start: Attention = Attention()) -> tuple[dict[str, Attention], Attention]:
    """The defaults as each behaviour of a solved block starts (a gazeShift's from its end, a
    headDirectionShift's from its stroke), and after the block."""
    changes = []
    for b in schedule.realized:
        try:
            if b.kind == "gazeShift":
                changes.append((schedule.time(b.id, "end"), b.id, "gaze", gaze_point(b, targets)[1]))
            elif b.kind == "headDirectionShift" and b.attributes.get("target") in targets:
                changes.append((schedule.time(b.id, "stroke"), b.id, "head", tuple(targets[b.attributes["target"]])))
        except (LookupError, KeyError):
            continue
    timeline, current = locomotion.Timeline(start), start
    for when, owner, field, point in sorted(changes, key=lambda c: c[0]):
        current = attrs.evolve(current, **{field: point})
        timeline.add(when, owner, current)
    found = {b.id: timeline.at(schedule.time(b.id, "start") if (b.id, "start") in schedule.times else 0.0, b.id)
             for b in schedule.realized}
    return found, timeline.at(math.inf)


def _gaze(b: Behaviour, times, targets, ground: Ground, tracking: bool = False, default=None):
    """Look at the target from ready to relax, back by end to the gazeShift default (``default``,
    else straight ahead); gazeShift: stays. A dynamic gaze, when ``tracking`` (a BMLRealizer follows
    the target), only gets there by ready."""
    group, target = gaze_point(b, targets)
    looking = (d.LookAtConstraint(group, target),)
    ahead = (d.LookAtConstraint(group, default or ground.point(TARGETS["ahead"])),)
    if tracking and dynamic(b):
        return [(times["ready"], "ready", looking)]
    if b.kind == "gazeShift":
        return [(times["end"], "end", looking)]
    return [(times["ready"], "ready", looking), (times["relax"], "relax", looking), (times["end"], "end", ahead)]


EYES = (0.0, 0.0, 0.73)  # roughly where the default character's eyes are: what head offsets turn about


def _around(neutral, facing):
    """Points given about ``neutral`` (straight ahead) moved about ``facing``: turned by the yaw
    between the two directions from the eyes and scaled by their distances."""
    ahead = [n - e for n, e in zip(neutral, EYES)]
    toward = [f - e for f, e in zip(facing, EYES)]
    yaw = math.atan2(toward[0], -toward[1]) - math.atan2(ahead[0], -ahead[1])
    scale = math.hypot(*toward) / max(math.hypot(*ahead), 1e-6)
    c, s = math.cos(yaw), math.sin(yaw)

    def moved(p):
        x, y, z = ((a - n) * scale for a, n in zip(p, neutral))
        return (round(facing[0] + x * c - y * s, 6), round(facing[1] + x * s + y * c, 6), round(facing[2] + z, 6))
    return moved


def _head_direction(b, times, targets):
    """The head's new resting direction: turned to the target by the stroke, and kept."""
    name = b.attributes.get("target")
    if not name:
        raise LookupError(f"[BEHAVIOR_TYPE_NOT_SUPPORTED] headDirectionShift '{b.id}' has no target: nothing to turn to")
    if name not in targets:
        raise LookupError(f"[NO_SUCH_TARGET] headDirectionShift '{b.id}': no target '{name}' "
                          f"(known: {', '.join(sorted(targets))})")
    looking = (d.LookAtConstraint("headNeck", tuple(targets[name])),)
    return [(times[s], s, looking) for s in ("stroke", "end") if s in times]


REACH = 0.45  # metres from the default character's shoulder: a comfortably stretched arm


@attrs.frozen
class Body:
    """A character's right shoulder (agent space; the left one mirrored), arm length (shoulder
    to elbow to wrist, metres), leg length (hip to knee to ankle) and where it stands. The lexicon's
    hand targets are written for the default character (these defaults); another's are scaled about
    its shoulder by the ratio of arm lengths, its stances by the ratio of leg lengths."""

    shoulder: tuple[float, float, float] = (-0.168, 0.044, 0.491)
    arm: float = 0.481
    leg: float = locomotion.LEG
    ground: Ground = Ground()

    @classmethod
    def of(cls, character, pose=None) -> Body:
        """Measured on ``character``'s rest pose (the defaults if it lacks the standard joints);
        where it stands read off ``pose`` (default: the rest pose, at home)."""
        ground = Ground.of(character, pose) if pose is not None else Ground()
        try:
            rest = character.rest_pose()
            world = character.skeleton.world(rest.rotation, rest.translation)[0]
            shoulder, elbow, wrist = (world[character.joint(n)] for n in ("rhumerus", "rradius", "rhand"))
        except LookupError:
            return cls(ground=ground)
        arm = float(math.dist(shoulder, elbow) + math.dist(elbow, wrist))
        try:
            hip, knee, ankle = (world[character.joint(n)] for n in ("femur.Right", "tibia.Right", "foot.Right"))
            leg = float(math.dist(hip, knee) + math.dist(knee, ankle))
        except LookupError:
            leg = locomotion.LEG
        if arm <= 1e-3:
            return cls(ground=ground)
        return cls(tuple(float(x) for x in shoulder), arm, leg if leg > 1e-3 else locomotion.LEG, ground)

    @property
    def ratio(self) -> float:
        return self.arm / Body().arm

    @property
    def reference(self) -> bool:
        """Shaped as the default character (the lexicon's hand targets need no fitting)."""
        return (self.shoulder, self.arm) == (Body().shoulder, Body().arm)

    def shoulder_of(self, side: float) -> tuple[float, float, float]:
        """The right shoulder (``side`` 1) or the left (−1)."""
        return (self.shoulder[0] * side, self.shoulder[1], self.shoulder[2])

    def fit(self, constraints) -> tuple:
        """The lexicon's hand targets moved to this body: about the shoulder, by the arm ratio."""
        if self.reference:
            return tuple(constraints)
        reference = Body()
        fitted = []
        for c in constraints:
            if isinstance(c, d.PositionConstraint) and c.body_group in ("rarm", "larm"):
                side = 1.0 if c.body_group == "rarm" else -1.0
                old, new = reference.shoulder_of(side), self.shoulder_of(side)
                c = attrs.evolve(c, target=tuple(n + (t - o) * self.ratio for t, o, n in zip(c.target, old, new)))
            fitted.append(c)
        return tuple(fitted)


def _pointing(b: Behaviour, times, targets, body: Body):
    """The index finger toward the target: the hand on the line from the shoulder to it, at a
    comfortable reach, its fingers along that line; the eyes look at it from the stroke to relax."""
    name = b.attributes.get("target", "")
    if name not in targets:
        raise LookupError(f"[NO_SUCH_TARGET] pointing '{b.id}': no target '{name}' "
                          f"(known: {', '.join(sorted(targets))})")
    target = targets[name]
    mode = (b.attributes.get("mode") or "RIGHT_HAND").upper()
    sides = [("rarm", "rhand", 1.0)] if mode == "RIGHT_HAND" else [("larm", "lhand", -1.0)] if \
        mode == "LEFT_HAND" else [("rarm", "rhand", 1.0), ("larm", "lhand", -1.0)]
    stroke, ready, rest = [], [], []
    for arm, hand, side in sides:
        shoulder = body.ground.point(body.shoulder_of(side))
        reach = REACH * body.ratio
        direction = [t - s for t, s in zip(target, shoulder)]
        length = math.sqrt(sum(x * x for x in direction)) or 1.0
        point = tuple(s + x / length * reach for s, x in zip(shoulder, direction))
        halfway = tuple(s + x / length * reach * 0.6 for s, x in zip(shoulder, direction))
        along = tuple(round(x / length, 6) for x in direction)  # the index finger (the hand's Y) toward it
        stroke += [d.PositionConstraint(arm, hand, point), d.OrientationConstraint(arm, hand, along, d.AXES["Yaxis"]),
                   d.PoseTarget(hand, "hands_index")]
        ready += [d.PositionConstraint(arm, hand, halfway), d.PoseTarget(hand, "hands_index")]
        rest += [d.PoseTarget(arm, REST_POSE), d.PoseTarget(hand, REST_POSE)]
    eyes = (d.LookAtConstraint("eyes", tuple(target)),)
    plan = {"ready": tuple(ready), "strokeStart": tuple(ready), "stroke": tuple(stroke) + eyes,
            "strokeEnd": tuple(stroke),
            "relax": tuple(stroke) + (d.LookAtConstraint("eyes", body.ground.point(TARGETS["ahead"])),),
            "end": tuple(rest)}
    return [(times[s], s, plan[s]) for s in plan if s in times]


def _face(b: Behaviour, times, lexicon: Lexicon):
    on, off = _face_morphs(b, lexicon)
    if not on:
        return []
    if b.kind == "faceShift":
        return [(times["end"], "end", on)]
    return [(times["attackPeak"], "attackPeak", on), (times["relax"], "relax", on), (times["end"], "end", off)]


def _face_morphs(b: Behaviour, lexicon: Lexicon) -> tuple[tuple, tuple]:
    """The face behaviour's morph targets × ``amount``, and the same at 0."""
    amount = float(b.attributes.get("amount", 1.0) or 1.0)
    if b.kind == "faceFacs":
        unit = lexicon.units.get(str(b.attributes.get("au", "")).strip())
        if unit is None:
            raise LookupError(f"[CANNOT_CREATE_BEHAVIOR] faceFacs '{b.id}': no action unit "
                              f"'{b.attributes.get('au')}' (known: {', '.join(sorted(lexicon.units, key=int))})")
        morphs = dict(unit.morphs)
        side = (b.attributes.get("side") or "BOTH").upper()
        if side != "BOTH":
            keep = "Left" if side == "LEFT" else "Right"
            morphs = {m: w for m, w in morphs.items() if keep in m or ("Left" not in m and "Right" not in m)}
    else:
        morphs = dict(lexicon.find("face", b.attributes.get("lexeme", "")).morphs)
    on = tuple(d.MorphTarget(m, min(w * amount, 1.51)) for m, w in morphs.items())
    return on, tuple(d.MorphTarget(m, 0.0) for m in morphs)


def face_change(b: Behaviour, syncs: Mapping[str, float], reach: float, lexicon: Lexicon) -> list[tuple]:
    """A running face behaviour going to its (new) ``amount`` in ``reach`` seconds from now, held
    until its ``relax`` and gone by its ``end`` (``syncs``: seconds from now, negative if passed):
    ``[(seconds, constraints), …]``."""
    on, off = _face_morphs(b, lexicon)
    keys = [(reach, on)] if on else []
    if keys and b.kind != "faceShift":
        for sync, pose in (("relax", on), ("end", off)):
            if syncs.get(sync, -1.0) > keys[-1][0]:
                keys.append((syncs[sync], pose))
    return keys


def head_change(b: Behaviour, syncs: Mapping[str, float], reach: float, amount: float, lexicon: Lexicon,
                ground: Ground = Ground(), facing=None) -> list[tuple]:
    """A running head movement's key poses still to come, its ``amount`` going to ``amount`` over
    ``reach`` seconds from now (``syncs``: seconds from now, negative if passed): ``[(seconds,
    constraints), …]``."""
    before = sorted(_head(b, syncs, lexicon, facing), key=lambda k: k[0])
    after = sorted(_head(attrs.evolve(b, attributes={**b.attributes, "amount": str(amount)}), syncs, lexicon, facing),
                   key=lambda k: k[0])
    keys = []
    for (t, _, old), (_, _, new) in zip(before, after):
        if t <= 1e-3 or (keys and t - keys[-1][0] < 1e-3):
            continue
        w = min(t / max(reach, 1e-3), 1.0)
        looks = tuple(attrs.evolve(o, target=tuple(a + (z - a) * w for a, z in zip(o.target, n.target)))
                      for o, n in zip(old, new))
        keys.append((t, looks if facing is not None else ground.apply(looks)))
    return keys


def _speech(b: Behaviour, times, plan):
    start = times["start"]
    keys, previous = [], None
    visemes = list(plan.visemes)
    for n, viseme in enumerate(visemes):  # open on each viseme, nearly closed between two
        constraints = [d.MorphTarget(viseme.morph, viseme.weight)]
        if previous and previous != viseme.morph:
            constraints.append(d.MorphTarget(previous, 0.0))
        keys.append((start + viseme.time, None, tuple(constraints)))
        if n + 1 < len(visemes):
            keys.append((start + (viseme.time + visemes[n + 1].time) / 2, None, (d.MorphTarget(viseme.morph, 0.1),)))
        previous = viseme.morph
    if previous:
        keys.append((start + plan.duration, "end", (d.MorphTarget(previous, 0.0),)))
    visemes = list(keys)  # the viseme keys alone
    for sync in b.syncs:  # a channel-holding key at each mark: the viseme curve's own value there
        if sync == "end" or sync not in times:
            continue
        before = [k for k in visemes if k[0] <= times[sync]]
        morph = before[-1][2][0].morph if before else (plan.visemes[0].morph if plan.visemes else "Phonaah")
        keys.append((times[sync], sync, (d.MorphTarget(morph, _curve(visemes, times[sync], morph)),)))
    if "end" in times and not any(k[1] == "end" for k in keys):
        keys.append((times["end"], "end", (d.MorphTarget("Phonaah", 0.0),)))
    return keys


def _curve(keys, t: float, morph: str) -> float:
    """The value the morph ramps have for ``morph`` at ``t`` (linear between its keys, 0 before)."""
    points = [(time, c.value) for time, _, constraints in keys for c in constraints
              if isinstance(c, d.MorphTarget) and c.morph == morph]
    points.sort()
    value, last_t = 0.0, None
    for time, v in points:
        if time >= t:
            return value if last_t is None else value + (v - value) * (t - last_t) / max(time - last_t, 1e-9)
        value, last_t = v, time
    return value
