"""``<gesture>``: the lexicon entry's key poses for the hand(s) ``mode`` asks for, fitted to the
body; ``strokeStart`` holds the ready pose, ``strokeEnd`` and ``relax`` the stroke's (or the
entry's strokeEnd pose), ``end`` returns the arms and hands to the character's rest pose;
``repetition`` strokes, one stroke-and-back apart."""

from __future__ import annotations

from collections.abc import Mapping

from embr_kernel.core import description as d

from ..body import Body
from ..context import CompileContext, Compiler, Keys
from ..lexicon import Lexicon
from ..model import Behaviour
from ..timing import period, repetition

HANDS = {"rarm": "rhand", "larm": "lhand"}


def gesture(b: Behaviour, times: Mapping[str, float], context: CompileContext) -> Keys:
    body = context.body
    return [(t, sync, body.ground.apply(c)) for t, sync, c in gesture_keys(b, times, context.lexicon, body)]


def gesture_keys(b: Behaviour, times: Mapping[str, float], lexicon: Lexicon, body: Body) -> Keys:
    """The gesture's key poses for ``body`` at home (the expressivity's timing plans with them too)."""
    entry = lexicon.find("gesture", b.attributes["lexeme"])
    poses = {k.sync: body.fit(k.constraints) for k in entry.for_hands(b.attributes.get("mode"))}
    stroke = poses.get("stroke") or poses.get("ready")
    if stroke is None:  # a lexicon entry with neither: nothing to make the stroke of
        raise LookupError(
            f"[CANNOT_CREATE_BEHAVIOR] gesture '{b.id}': lexeme '{entry.name}' has no ready or stroke key pose"
        )
    ready = poses.get("ready") or stroke
    after = poses.get("strokeEnd") or stroke
    groups = sorted({c.body_group for c in stroke if isinstance(c, d.PositionConstraint)})
    rest = tuple(d.PoseTarget(g, body.rest_pose) for g in groups) + tuple(
        d.PoseTarget(HANDS[g], body.rest_pose) for g in groups if g in HANDS
    )
    plan = {"ready": ready, "strokeStart": ready, "stroke": stroke, "strokeEnd": after, "relax": after, "end": rest}
    keys: Keys = [(times[s], s, plan[s]) for s in plan if s in times]
    count = repetition(b)
    every = period(b, lexicon)
    if count > 1 and "strokeEnd" in times:  # the repeats fit between the solved stroke and strokeEnd
        every = min(every, max(times["strokeEnd"] - times["stroke"], 0.0) / (count - 1))
    for k in range(2, count + 1):  # the stroke again: back to its start, then through it
        keys.append((times["stroke"] + (k - 1.5) * every, None, ready))
        keys.append((times["stroke"] + (k - 1) * every, None, stroke))
    return keys


COMPILERS = {"gesture": Compiler(gesture)}
