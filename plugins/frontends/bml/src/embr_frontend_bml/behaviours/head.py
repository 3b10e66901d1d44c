"""``<head>``: look-at key poses of ``headNeck`` from the lexicon, their offsets from straight
ahead scaled by ``amount``, ``repetition`` strokes in a row, moved with the body's eyes (and made
around the last ``headDirectionShift``'s point, where there was one). ``<headDirectionShift>``:
``headNeck`` turns to its target by the stroke and stays there."""

from __future__ import annotations

import math
from collections.abc import Mapping

import attrs

from embr_kernel.core import description as d

from ..body import REFERENCE, Body, Point
from ..context import CompileContext, Compiler, Keys
from ..lexicon import Lexicon
from ..model import Behaviour
from ..points import point


def head(b: Behaviour, times: Mapping[str, float], context: CompileContext) -> Keys:
    body, facing = context.body, context.looking.head
    if facing is not None:  # around the headDirectionShift's point (a place in the scene)
        return _head(b, times, context.lexicon, body, facing)
    return [(t, sync, body.ground.apply(c)) for t, sync, c in _head(b, times, context.lexicon, body)]


def head_direction(b: Behaviour, times: Mapping[str, float], context: CompileContext) -> Keys:
    """The head's new resting direction: turned to the target by the stroke, and kept."""
    name, targets = b.attributes.get("target"), context.targets
    if not name:
        raise LookupError(
            f"[BEHAVIOR_TYPE_NOT_SUPPORTED] headDirectionShift '{b.id}' has no target: nothing to turn to"
        )
    if name not in targets:
        raise LookupError(
            f"[NO_SUCH_TARGET] headDirectionShift '{b.id}': no target '{name}' (known: {', '.join(sorted(targets))})"
        )
    looking = (d.LookAtConstraint("headNeck", point(targets[name])),)
    return [(times[s], s, looking) for s in ("stroke", "end") if s in times]


def head_change(
    b: Behaviour,
    syncs: Mapping[str, float],
    reach: float,
    amount: float,
    lexicon: Lexicon,
    body: Body,
    facing: Point | None = None,
) -> list[tuple]:
    """A running head movement's key poses still to come, its ``amount`` going to ``amount`` over
    ``reach`` seconds from now (``syncs``: seconds from now, negative if passed): ``[(seconds,
    constraints), …]``."""
    before = sorted(_head(b, syncs, lexicon, body, facing), key=lambda k: k[0])
    after = sorted(
        _head(attrs.evolve(b, attributes={**b.attributes, "amount": str(amount)}), syncs, lexicon, body, facing),
        key=lambda k: k[0],
    )
    keys: list[tuple[float, tuple]] = []
    for (t, _, old), (_, _, new) in zip(before, after, strict=True):
        if t <= 1e-3 or (keys and t - keys[-1][0] < 1e-3):
            continue
        w = min(t / max(reach, 1e-3), 1.0)
        looks = tuple(
            attrs.evolve(o, target=tuple(a + (z - a) * w for a, z in zip(o.target, n.target, strict=True)))
            for o, n in zip(old, new, strict=True)
        )
        keys.append((t, looks if facing is not None else body.ground.apply(looks)))
    return keys


def _head(b: Behaviour, times, lexicon: Lexicon, body: Body, facing: Point | None = None) -> Keys:
    """The entry's look-at keys, scaled by ``amount``, its stroke repeated ``repetition`` times
    between the solved stroke and strokeEnd; made around ``facing`` (a headDirectionShift's point:
    the entry's offsets from straight ahead turned and scaled onto it), else straight ahead."""
    entry = lexicon.find("head", b.attributes["lexeme"])
    neutral = getattr(lexicon, "neutral", REFERENCE.ahead)  # written for the reference's eyes
    amount = float(b.attributes.get("amount", 1.0) or 1.0)
    onto = _around(body.look(neutral), facing, body.eyes) if facing is not None else (lambda p: p)

    def look(target):
        return (
            d.LookAtConstraint(
                "headNeck", onto(body.look(tuple(n + (t - n) * amount for n, t in zip(neutral, target, strict=True))))
            ),
        )

    keys: Keys = [(times[s], s, look(neutral)) for s in ("ready", "strokeStart") if s in times]
    repetition = max(int(float(b.attributes.get("repetition", 1) or 1)), 1)
    nominal = entry.syncs
    first = nominal["stroke"]
    span = max(nominal["strokeEnd"] - first, 1e-3)  # one cycle's keys lie in [stroke, strokeEnd]
    cycle = (times["strokeEnd"] - times["stroke"]) / repetition
    for r in range(repetition):
        for sync, target in entry.keys:
            fraction = min(max((nominal.get(sync, first) - first) / span, 0.0), 1.0)
            at = times["stroke"] + (r + fraction) * cycle
            label = sync if (r == 0 and sync == "stroke") or (r == repetition - 1 and sync != "stroke") else None
            keys.append((at, label if label in times else None, look(target)))
    for sync in ("strokeEnd", "relax", "end"):
        if sync in times and not any(k[1] == sync for k in keys):
            keys.append((times[sync], sync, look(neutral)))
    return keys


def _around(neutral: Point, facing: Point, eyes: Point):
    """Points given about ``neutral`` (straight ahead) moved about ``facing``: turned by the yaw
    between the two directions from the eyes and scaled by their distances."""
    ahead = [n - e for n, e in zip(neutral, eyes, strict=True)]
    toward = [f - e for f, e in zip(facing, eyes, strict=True)]
    yaw = math.atan2(toward[0], -toward[1]) - math.atan2(ahead[0], -ahead[1])
    scale = math.hypot(*toward) / max(math.hypot(*ahead), 1e-6)
    c, s = math.cos(yaw), math.sin(yaw)

    def moved(p):
        x, y, z = ((a - n) * scale for a, n in zip(p, neutral, strict=True))
        return (round(facing[0] + x * c - y * s, 6), round(facing[1] + x * s + y * c, 6), round(facing[2] + z, 6))

    return moved


COMPILERS = {"head": Compiler(head), "headDirectionShift": Compiler(head_direction)}
