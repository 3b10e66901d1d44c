"""``<posture>``, ``<postureShift>``, ``<locomotion>``: where the body stands (:mod:`.locomotion`)
as ``ROOT_CONSTRAINT`` key poses, and a posture's pose parts fitted to the body."""

from __future__ import annotations

from collections.abc import Mapping

from embr_kernel.core import description as d

from ..context import CompileContext, Compiler, Keys
from ..locomotion import locomotion_keys, posture_problems, stance_of, stance_type
from ..model import Behaviour


def posture(b: Behaviour, times: Mapping[str, float], context: CompileContext) -> Keys:
    """The stance's root key and the pose parts' constraints (moved with the stance): reached at
    ready and held to relax, then back as before (the stance it had, arms and head at rest) by end
    (``postureShift``: reached at end and kept). What cannot be made is left out (its problems say so)."""
    body, lexicon = context.body, context.lexicon
    held: list[d.Constraint] = []
    rest: list[d.Constraint] = []
    stance, ground = stance_type(b), body.ground
    posed = ground
    if stance and stance.upper() in lexicon.stances:
        posed = stance_of(stance, lexicon, ground, body.leg)
        held.append(posed.root())
        rest.append(ground.root())
    for tag, a in b.children:
        if tag != "pose" or (a.get("lexeme") or "").lower() not in {n for k, n in lexicon.names if k == "pose"}:
            continue
        constraints = posed.apply(body.fit(lexicon.find("pose", a.get("lexeme", "")).for_part(a.get("part"))))
        held += constraints
        for group in sorted({c.body_group for c in constraints}):
            if group.startswith("head"):
                rest.append(d.LookAtConstraint(group, ground.point(body.ahead)))
            else:
                rest.append(d.PoseTarget(group, body.rest_pose))
    if not held:
        return []
    if b.kind == "postureShift":
        return [(times["end"], "end", tuple(held))]
    return [
        (times["ready"], "ready", tuple(held)),
        (times["relax"], "relax", tuple(held)),
        (times["end"], "end", tuple(rest)),
    ]


def _posture_problems(b: Behaviour, context: CompileContext) -> list[str]:
    return posture_problems(b, context.lexicon)


def locomotion(b: Behaviour, times: Mapping[str, float], context: CompileContext) -> Keys:
    return locomotion_keys(b, times, context.targets, context.body.ground)


def _manner(b: Behaviour, context: CompileContext) -> list[str]:
    """A manner other than those realized is walked, with a warning."""
    manner = b.attributes.get("manner") or "WALK"
    if manner.upper() in d.GAITS:
        return []
    return [
        f"[CUSTOM_ATTRIBUTE_NOT_SUPPORTED] locomotion '{b.id}': manner '{manner}' is walked (realized: "
        f"{', '.join(d.GAITS)})"
    ]


COMPILERS = {
    "posture": Compiler(posture, _posture_problems),
    "postureShift": Compiler(posture, _posture_problems),
    "locomotion": Compiler(locomotion, _manner),
}
