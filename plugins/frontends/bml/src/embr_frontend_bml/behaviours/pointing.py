"""``<pointing>``: the index finger toward the target from the body's shoulder — the hand on the
line from the shoulder to it, at a comfortable reach scaled by arm length, its fingers along that
line (``mode``: either hand or both) — the eyes on it from the stroke to relax."""

from __future__ import annotations

import math
from collections.abc import Mapping

from embr_kernel.core import description as d

from ..context import CompileContext, Compiler, Keys
from ..model import Behaviour
from ..points import point

REACH = 0.45  # metres from the reference body's shoulder: a comfortably stretched arm
SIDES = {"RIGHT_HAND": (("rarm", "rhand", 1.0),), "LEFT_HAND": (("larm", "lhand", -1.0),)}
BOTH = SIDES["RIGHT_HAND"] + SIDES["LEFT_HAND"]


def pointing(b: Behaviour, times: Mapping[str, float], context: CompileContext) -> Keys:
    name, body = b.attributes.get("target", ""), context.body
    if name not in context.targets:
        raise LookupError(
            f"[NO_SUCH_TARGET] pointing '{b.id}': no target '{name}' (known: {', '.join(sorted(context.targets))})"
        )
    target = context.targets[name]
    stroke, ready, rest = [], [], []
    for arm, hand, side in SIDES.get((b.attributes.get("mode") or "RIGHT_HAND").upper(), BOTH):
        shoulder = body.ground.point(body.shoulder(side))
        reach = REACH * body.ratio
        direction = [t - s for t, s in zip(target, shoulder, strict=True)]
        length = math.sqrt(sum(x * x for x in direction)) or 1.0
        reached = point(s + x / length * reach for s, x in zip(shoulder, direction, strict=True))
        halfway = point(s + x / length * reach * 0.6 for s, x in zip(shoulder, direction, strict=True))
        along = point(round(x / length, 6) for x in direction)  # the index finger (the hand's Y) toward it
        stroke += [
            d.PositionConstraint(arm, hand, reached),
            d.OrientationConstraint(arm, hand, along, d.AXES["Yaxis"]),
            d.PoseTarget(hand, "hands_index"),
        ]
        ready += [d.PositionConstraint(arm, hand, halfway), d.PoseTarget(hand, "hands_index")]
        rest += [d.PoseTarget(arm, body.rest_pose), d.PoseTarget(hand, body.rest_pose)]
    eyes = (d.LookAtConstraint("eyes", point(target)),)
    plan = {
        "ready": tuple(ready),
        "strokeStart": tuple(ready),
        "stroke": tuple(stroke) + eyes,
        "strokeEnd": tuple(stroke),
        "relax": tuple(stroke) + (d.LookAtConstraint("eyes", body.ground.point(body.ahead)),),
        "end": tuple(rest),
    }
    return [(times[s], s, plan[s]) for s in plan if s in times]


COMPILERS = {"pointing": Compiler(pointing)}
