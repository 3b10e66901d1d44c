"""``<gaze>``, ``<gazeShift>``: a look-at of the group ``influence`` names (EYES → eyes, NECK/HEAD →
headNeck, SHOULDER → headThorax, WAIST/WHOLE → headAbdomen), turned from the body's eyes by
``offsetAngle`` toward ``offsetDirection``; a gaze returns by its end to the last gazeShift's point,
else straight ahead of the eyes; a gazeShift stays. And where the character looks by default as
each behaviour of a block starts (:func:`attention`)."""

from __future__ import annotations

import math
from collections.abc import Mapping

import attrs

from embr_kernel.core import description as d

from ..context import AHEAD, Attention, CompileContext, Compiler, Keys
from ..locomotion import Timeline
from ..model import BMLT, Behaviour
from ..points import Point, point
from ..timing import Schedule

INFLUENCE = {
    "EYES": "eyes",
    "NECK": "headNeck",
    "HEAD": "headNeck",
    "SHOULDER": "headThorax",
    "WAIST": "headAbdomen",
    "WHOLE": "headAbdomen",
}
DIRECTIONS = {
    "RIGHT": (-1, 0),
    "LEFT": (1, 0),
    "UP": (0, 1),
    "DOWN": (0, -1),
    "UPRIGHT": (-1, 1),
    "UPLEFT": (1, 1),
    "DOWNLEFT": (1, -1),
    "DOWNRIGHT": (-1, -1),
}


def gaze(b: Behaviour, times: Mapping[str, float], context: CompileContext) -> Keys:
    """Look at the target from ready to relax, back by end to the gazeShift default (else straight
    ahead); gazeShift: stays. A dynamic gaze, when ``tracking`` (a BMLRealizer follows the target),
    only gets there by ready."""
    body = context.body
    group, target = gaze_point(b, context.targets, body.eyes)
    looking = (d.LookAtConstraint(group, target),)
    ahead = (d.LookAtConstraint(group, context.looking.gaze or body.ground.point(body.ahead)),)
    if context.tracking and dynamic(b):
        return [(times["ready"], "ready", looking)]
    if b.kind == "gazeShift":
        return [(times["end"], "end", looking)]
    return [(times["ready"], "ready", looking), (times["relax"], "relax", looking), (times["end"], "end", ahead)]


def gaze_point(b: Behaviour, targets: Mapping[str, Point], eyes: Point) -> tuple[str, Point]:
    """(group, point) a gaze looks with and at: its target turned by ``offsetAngle`` toward
    ``offsetDirection`` as seen from ``eyes``, by the group ``influence`` names."""
    name = b.attributes.get("target", "")
    if name not in targets:
        raise LookupError(f"[NO_SUCH_TARGET] gaze '{b.id}': no target '{name}' (known: {', '.join(sorted(targets))})")
    x, y, z = targets[name]
    angle = math.radians(float(b.attributes.get("offsetAngle", 0.0) or 0.0))
    dx, dz = DIRECTIONS.get((b.attributes.get("offsetDirection") or "RIGHT").upper(), (0, 0))
    distance = math.hypot(x - eyes[0], y - eyes[1]) or 1.0
    target = (x + dx * distance * math.tan(angle), y, z + dz * distance * math.tan(angle))
    return INFLUENCE.get((b.attributes.get("influence") or "HEAD").upper(), "headNeck"), target


def dynamic(b: Behaviour) -> bool:
    """A gaze that follows its target as it moves (``bmlt:dynamic="true"``)."""
    return b.kind == "gaze" and (b.attributes.get(f"{{{BMLT}}}dynamic") or "").strip().lower() == "true"


def attention(
    schedule: Schedule, targets: Mapping[str, Point], eyes: Point, start: Attention = AHEAD
) -> tuple[dict[str, Attention], Attention]:
    """The defaults as each behaviour of a solved block starts (a gazeShift's from its end, a
    headDirectionShift's from its stroke), and after the block; ``eyes``: the body's."""
    changes = []
    for b in schedule.realized:
        try:
            if b.kind == "gazeShift":
                changes.append((schedule.time(b.id, "end"), b.id, "gaze", gaze_point(b, targets, eyes)[1]))
            elif b.kind == "headDirectionShift" and b.attributes.get("target") in targets:
                changes.append((schedule.time(b.id, "stroke"), b.id, "head", point(targets[b.attributes["target"]])))
        except (LookupError, KeyError):
            continue
    timeline, current = Timeline(start), start
    for when, owner, field, where in sorted(changes, key=lambda c: c[0]):
        current = attrs.evolve(current, **{field: where})
        timeline.add(when, owner, current)
    found = {
        b.id: timeline.at(schedule.time(b.id, "start") if (b.id, "start") in schedule.times else 0.0, b.id)
        for b in schedule.realized
    }
    return found, timeline.at(math.inf)


COMPILERS = {"gaze": Compiler(gaze), "gazeShift": Compiler(gaze)}
