"""Expressivity: the paper's four motion qualities, applied to a nucleus, as a transformation of
key-pose timelines (before the factory turns them into segments).

A :class:`~embr_kernel.core.description.Nucleus` (``BEGIN NUCLEUS``: ``SPATIAL_EXT``, ``TEMPORAL_EXT``,
``POWER``, ``FLUIDITY``, nominally −1..1, clamped) binds the key poses that name it
(``NUCLEUS:id``), in any number of sequences of one script (both hands of a bihanded gesture).
The character's *personality* (its ``personality_spatial`` … settings, or the scene's
``personality``) is added to the nucleus values, then clamped. Each bound sequence's timeline —
per key pose the time its motion begins, its time point and its hold — is transformed in this
order (docs/expressivity.md states it with the paper's formulas):

1. **spatial extent** p_s: the nucleus key points of all bound sequences (their POSITION_CONSTRAINT
   targets) are scaled about their bounding box's centre c: k′ = k + (k − c)·Scale·p_s, Scale the
   character's ``spatial_scale`` (the paper's Scale_morph; 0.8, the original's). A nucleus of one key
   point scales about the character's gesture-space centre (``gesture_centre_x/y/z``, default the
   original's (0, −0.22, 0.28)).
2. **power** p: the stroke is the motion into the first nucleus key, from where the hand is before it
   (the previous key's target, else where it is when the script arrives). For p > 0 a preparation key
   pose is inserted, moved back by 0.1·p of the stroke's length, against its direction; the motion
   there takes 0.25·p of the stroke's time, a hold of 300·p ms follows, and the nucleus motion is
   sped up by 1 + 0.2·p. The paper's tension = bias = p cancels the spline's tangents at p = 1, so the
   overshoot is made explicit: the last nucleus key is moved on past its target by p·max(0.15·length,
   1.5 cm) and a settle key returns to the target 150 ms later (taken from its hold, else added). For
   p < 0 nothing is inserted and the nucleus motion is slowed by 1 + 0.2·p. Either way the nucleus
   keys interpolate with tension = bias = p (rounder paths and undershoot for p < 0).
3. **fluidity** p_f: p_f ≥ 0 shortens each nucleus hold by up to 300·p_f ms and sets continuity 0;
   p_f < 0 adds a 300·|p_f| ms rest at every nucleus key and sets continuity −p_f (corners).
4. **temporal extent** p_t: each nucleus transition of d ms (and each hold likewise) lasts
   d + 1.5·p_t·1000·ln(1 + d/1000) ms (the paper's log(d)·p_t·1.5, read as the original did so that its
   sign follows p_t for every duration), never less than :data:`SHORTEST`.

Everything after a changed key moves by what it gained or lost, so the poses after the nucleus shift
by the accumulated delay in every bound sequence, and hands whose nucleus keys share their times stay
in sync. All four at 0 change nothing.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping

import attrs
import numpy as np

from embr_kernel.contracts.timeline import TimedKey
from embr_kernel.core import description as d

SHORTEST = 1.0 / 60.0  # seconds: a transition never shrinks below one frame
PREPARATION_TIME = 0.25  # of the stroke's time, × p: the motion back to the preparation pose
PREPARATION_HOLD = 0.3  # seconds × p
SETTLE = 0.15  # seconds from the overshoot back to the target
OVERSHOOT, OVERSHOOT_LEAST = 0.15, 0.015  # of the stroke's length, at least this many metres (× p)
GESTURE_CENTRE = (0.0, -0.22, 0.28)  # the original's intended centre for a one-point nucleus
QUALITIES = ("spatial", "temporal", "power", "fluidity")


@attrs.frozen
class Quality:
    """A nucleus's four values after the personality and clamping."""

    spatial: float = 0.0
    temporal: float = 0.0
    power: float = 0.0
    fluidity: float = 0.0

    @classmethod
    def of(cls, nucleus: d.Nucleus, personality: Iterable[float] = (0.0, 0.0, 0.0, 0.0)) -> Quality:
        values = [getattr(nucleus, q) + p for q, p in zip(QUALITIES, personality, strict=True)]
        return cls(*(min(max(v, -1.0), 1.0) for v in values))

    @property
    def neutral(self) -> bool:
        return not any((self.spatial, self.temporal, self.power, self.fluidity))


def personality_of(character) -> tuple[float, float, float, float]:
    """The character's default expressivity (``personality_spatial`` … settings), added to every nucleus."""
    spatial, temporal, power, fluidity = (float(character.settings.get(f"personality_{q}", 0.0)) for q in QUALITIES)
    return spatial, temporal, power, fluidity


@attrs.frozen
class Bound:
    """One sequence's timeline, with what the transformation needs to know about its character."""

    instance: str
    keys: list[TimedKey]
    position_of: Callable[[str, str], np.ndarray]  # (body group, joint) → where it is now (agent space)
    spatial_scale: float = 0.8
    gesture_centre: tuple[float, float, float] = GESTURE_CENTRE
    personality: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)


@attrs.frozen
class Change:
    """What the transformation did to one key, for ``embr expressivity``."""

    nucleus: int
    instance: str
    index: int  # in the sequence's new timeline
    added: str | None
    before: tuple | None  # (time point, hold, targets) before; None for an added key
    after: tuple


def apply(bound: list[Bound], nuclei: Mapping[int, d.Nucleus]) -> tuple[list[list[TimedKey]], list[Change]]:
    """Each bound timeline transformed by the nuclei its key poses name; what changed, per key."""
    result = [list(b.keys) for b in bound]
    changes: list[Change] = []
    for nucleus_id in sorted({n for keys in result for k in keys if (n := _nucleus_of(k)) is not None}):
        members = [i for i, keys in enumerate(result) if any(_nucleus_of(k) == nucleus_id for k in keys)]
        by_instance: dict[str, list[int]] = {}
        for i in members:
            by_instance.setdefault(bound[i].instance, []).append(i)
        for indices in by_instance.values():
            quality = Quality.of(nuclei[nucleus_id], bound[indices[0]].personality)
            if quality.neutral:
                continue
            _spatial([result[i] for i in indices], nucleus_id, quality.spatial, bound[indices[0]])
            for i in indices:
                keys = _power(result[i], nucleus_id, quality.power, bound[i].position_of)
                keys = _fluidity(keys, nucleus_id, quality.fluidity)
                result[i] = _temporal(keys, nucleus_id, quality.temporal)
        for i in members:
            for n, key in enumerate(result[i]):
                if _nucleus_of(key) == nucleus_id or _belongs(result[i], n, nucleus_id):
                    before = (
                        None if key.original is None else (key.original[0], key.original[1], _targets(key.original[2]))
                    )
                    changes.append(
                        Change(
                            nucleus_id,
                            bound[i].instance,
                            n,
                            key.added,
                            before,
                            (key.stop, key.hold, _targets(key.element)),
                        )
                    )
    return result, changes


# -- the four qualities ---------------------------------------------------------------------------------


def _spatial(timelines: list[list[TimedKey]], nucleus: int, p: float, bound: Bound) -> None:
    if p == 0.0:
        return
    points = [c.target for keys in timelines for k in keys if _nucleus_of(k) == nucleus for c in _positions(k)]
    if not points:
        return
    cloud = np.array(points, dtype=float)
    low, high = cloud.min(axis=0), cloud.max(axis=0)
    centre = (low + high) / 2 if np.ptp(cloud, axis=0).max() > 1e-9 else np.array(bound.gesture_centre)
    factor = bound.spatial_scale * p
    for keys in timelines:
        for n, key in enumerate(keys):
            if _nucleus_of(key) == nucleus:
                keys[n] = _moved(key, lambda c: tuple(np.asarray(c.target) + (np.asarray(c.target) - centre) * factor))


def _power(keys: list[TimedKey], nucleus: int, p: float, position_of) -> list[TimedKey]:
    if p == 0.0:
        return keys
    members = [n for n, k in enumerate(keys) if _nucleus_of(k) == nucleus]
    first, last = members[0], members[-1]
    speed = 1.0 + 0.2 * p
    out = list(keys)
    for n in members:  # the nucleus motion, sped up (p > 0) or slowed (p < 0); tension = bias = p
        out[n] = attrs.evolve(
            out[n], duration=max(out[n].duration / speed, SHORTEST), tcb=_with_tcb(out[n].tcb, p, None, p)
        )
    if p < 0.0:
        return _retime(out)
    stroke = keys[first]
    starts = {
        (c.body_group, c.joint): np.asarray(_previous_target(keys, first, c, position_of), dtype=float)
        for c in _positions(stroke)
    }
    if not starts:  # no hand targets: only the timing and the spline change
        return _retime(out)
    # overshoot: the last nucleus key runs on past its target, a settle key comes back to it
    end_key, beyond = out[last], {}
    for c in _positions(end_key):
        origin = (
            starts[(c.body_group, c.joint)]
            if last == first
            else np.asarray(_previous_target(keys, last, c, position_of), dtype=float)
        )
        travel = np.asarray(c.target, dtype=float) - origin
        length = float(np.linalg.norm(travel))
        if length > 1e-6:
            beyond[(c.body_group, c.joint)] = travel / length * p * max(OVERSHOOT * length, OVERSHOOT_LEAST)
    if beyond:
        settle = attrs.evolve(
            end_key,
            element=_skeletal_only(_key_pose(end_key)),
            added="settle",
            duration=SETTLE,
            hold=max(end_key.hold - SETTLE, 0.0),
            gap=0.0,
            original=None,
        )
        out[last] = _moved(
            attrs.evolve(end_key, hold=0.0), lambda c: np.asarray(c.target) + beyond.get((c.body_group, c.joint), 0.0)
        )
        out.insert(last + 1, settle)

    def back(c):  # the preparation pose: against the stroke, by 0.1·p of its length
        start = starts[(c.body_group, c.joint)]
        return start - 0.1 * p * (np.asarray(c.target, dtype=float) - start)

    preparation = _moved(
        attrs.evolve(
            stroke,
            element=_skeletal_only(_key_pose(stroke)),
            added="preparation",
            duration=max(PREPARATION_TIME * p * stroke.duration, SHORTEST),
            hold=PREPARATION_HOLD * p,
            tcb=(p, 0.0, p),
            original=None,
        ),
        back,
    )
    out[first] = attrs.evolve(out[first], gap=0.0)
    out.insert(first, preparation)
    return _retime(out)


def _fluidity(keys: list[TimedKey], nucleus: int, p: float) -> list[TimedKey]:
    def change(k: TimedKey) -> TimedKey:
        hold = max(k.hold - 0.3 * p, 0.0) if p > 0 else k.hold - 0.3 * p
        return attrs.evolve(k, hold=hold, tcb=_with_tcb(k.tcb, None, max(-p, 0.0), None))

    return _each(keys, nucleus, p, change)


def _temporal(keys: list[TimedKey], nucleus: int, p: float) -> list[TimedKey]:
    def change(k: TimedKey) -> TimedKey:
        duration = max(k.duration + 1.5 * p * math.log1p(k.duration), min(SHORTEST, k.duration))
        return attrs.evolve(k, duration=duration, hold=max(k.hold + 1.5 * p * math.log1p(k.hold), 0.0))

    return _each(keys, nucleus, p, change)


def _each(keys: list[TimedKey], nucleus: int, p: float, change) -> list[TimedKey]:
    """``change`` applied to every key of the nucleus (and the ones power added to it), laid out again."""
    if p == 0.0:
        return keys
    return _retime(
        [change(k) if _nucleus_of(k) == nucleus or _belongs(keys, n, nucleus) else k for n, k in enumerate(keys)]
    )


# -- timelines ---------------------------------------------------------------------------------------------


def _retime(keys: list[TimedKey]) -> list[TimedKey]:
    """The keys laid out again with their (changed) durations and holds: each one's motion begins
    where the previous key pose's hold ended, plus its gap; the first keeps its begin."""
    out, last_end = [], None
    for key in keys:
        begin = key.begin if last_end is None else last_end + key.gap
        key = attrs.evolve(key, begin=begin)
        out.append(key)
        if isinstance(key.element, d.KeyPose):
            last_end = key.end
    return out


def _nucleus_of(key: TimedKey) -> int | None:
    return getattr(key.element, "nucleus", None) if key.added is None else None


def _belongs(keys: list[TimedKey], n: int, nucleus: int) -> bool:
    """An added key belongs to the nucleus of the nearest script key after (preparation) or before (settle)."""
    if keys[n].added is None:
        return False
    neighbour = (
        next((k for k in keys[n + 1 :] if k.added is None), None)
        if keys[n].added == "preparation"
        else next((k for k in reversed(keys[:n]) if k.added is None), None)
    )
    return neighbour is not None and _nucleus_of(neighbour) == nucleus


def _positions(key: TimedKey) -> list[d.PositionConstraint]:
    return [c for c in getattr(key.element, "constraints", ()) if isinstance(c, d.PositionConstraint)]


def _targets(element) -> tuple:
    """(group, target) of an element's POSITION_CONSTRAINTs, for ``embr expressivity``."""
    return tuple(
        (c.body_group, tuple(round(float(x), 4) for x in c.target))
        for c in getattr(element, "constraints", ())
        if isinstance(c, d.PositionConstraint)
    )


def _key_pose(key: TimedKey) -> d.KeyPose:
    """The element of a key that expressivity moves: only key poses name a nucleus or hold constraints."""
    if not isinstance(key.element, d.KeyPose):
        raise TypeError(f"expected a key pose, got {type(key.element).__name__}")
    return key.element


def _vector(values: Iterable[float]) -> d.Vector:
    x, y, z = (float(v) for v in values)
    return x, y, z


def _moved(key: TimedKey, target_of: Callable[[d.PositionConstraint], Iterable[float]]) -> TimedKey:
    element = _key_pose(key)
    constraints = tuple(
        attrs.evolve(c, target=_vector(target_of(c))) if isinstance(c, d.PositionConstraint) else c
        for c in element.constraints
    )
    return attrs.evolve(key, element=attrs.evolve(element, constraints=constraints))


def _skeletal_only(element: d.KeyPose) -> d.KeyPose:
    """The key pose's joint constraints, without feedback ids (an added key reports nothing) or scalars."""
    kept = tuple(
        attrs.evolve(c, feedback_id=None)
        for c in element.constraints
        if isinstance(
            c, (d.PositionConstraint, d.OrientationConstraint, d.SwivelConstraint, d.LookAtConstraint, d.PoseTarget)
        )
    )
    return attrs.evolve(element, constraints=kept, hold=0.0)


def _previous_target(keys: list[TimedKey], index: int, c: d.PositionConstraint, position_of):
    """Where the constrained joint is before key ``index``: the last earlier key's target on the same
    group and joint, else where it is now."""
    for key in reversed(keys[:index]):
        for other in _positions(key):
            if other.body_group == c.body_group and other.joint == c.joint:
                return other.target
    return position_of(c.body_group, c.joint)


def _with_tcb(tcb, tension, continuity, bias) -> tuple[float, float, float]:
    t, c, b = tcb or (0.0, 0.0, 0.0)
    return (t if tension is None else tension, c if continuity is None else continuity, b if bias is None else bias)


def bind(script: d.Script, keys: Iterable[tuple[int, int]], nucleus: d.Nucleus) -> d.Script:
    """``script`` with ``nucleus`` defined at its start and the key poses ``keys`` — (sequence
    index, element index) pairs — bound to it: how a front-end gives a behaviour its expressivity."""
    chosen: dict[int, set[int]] = {}
    for s, e in keys:
        chosen.setdefault(s, set()).add(e)
    items: list[d.Item] = [nucleus]
    number = 0
    for item in script.items:
        if isinstance(item, d.Sequence):
            if number in chosen:
                elements = tuple(
                    attrs.evolve(el, nucleus=nucleus.id) if i in chosen[number] and isinstance(el, d.KeyPose) else el
                    for i, el in enumerate(item.elements)
                )
                item = attrs.evolve(item, elements=elements)
            number += 1
        items.append(item)
    return attrs.evolve(script, items=tuple(items))
