"""Checking a motion description's names against characters, before anything runs.

Every character, body group, joint, morph, stored pose, clip, shader and autonomous parameter a
description names must exist; each one that does not is an error at the constraint that names it,
with the closest valid name. The motion factory runs this before scheduling anything, and
``embr check --character`` runs it on scripts.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

from embr_kernel.core import description as d
from embr_kernel.core.character import Character
from embr_kernel.core.errors import did_you_mean


def _unknown(kind: str, name: str, candidates: Iterable[str], location) -> d.Diagnostic:
    return d.Diagnostic(
        "error",
        location or d.Location("<script>", 0),
        f"unknown {kind} '{name}'{did_you_mean(name, list(candidates))} on this character",
    )


def check_names(
    script: d.Script, character_for: Callable[[str], Character], parameters: Iterable[str] = ()
) -> list[d.Diagnostic]:
    """Errors for every unresolvable name. ``character_for(name)`` gives the character a
    sequence's CHARACTER names (raising LookupError for an unknown one); ``parameters`` are
    autonomous parameters the installed behaviours declare, beyond the character's own."""
    problems: list[d.Diagnostic] = []
    parameters = set(parameters)
    for sequence in script.sequences:
        try:
            character = character_for(sequence.character)
        except LookupError as error:
            problems.append(d.Diagnostic("error", sequence.location or d.Location(script.source, 0), str(error)))
            continue
        layout = character.layout
        autonomous = set(layout.autonomous_names) | parameters

        def group(name, location):  # called only within this iteration: its character is this one's
            if name not in character.groups:  # noqa: B023 - see above
                problems.append(_unknown("body group", name, character.groups, location))  # noqa: B023 - see above

        for element in sequence.elements:
            if isinstance(element, d.Animation):
                group(element.body_group, element.location)
                if element.clip not in character.clips:
                    problems.append(_unknown("clip", element.clip, character.clips, element.location))
                continue
            for c in element.constraints:
                where = c.location
                if hasattr(c, "body_group") and not isinstance(c, d.RootConstraint):  # the root: every body's
                    group(c.body_group, where)
                if hasattr(c, "joint"):
                    try:
                        character.joint(c.joint)
                    except LookupError:
                        problems.append(
                            _unknown(
                                "joint", c.joint, [*character.joint_aliases, *character.skeleton.joint_names], where
                            )
                        )
                if isinstance(c, d.PoseTarget) and c.pose not in character.poses:
                    problems.append(_unknown("pose", c.pose, character.poses, where))
                elif isinstance(c, d.MorphTarget) and c.morph not in layout.morph_names:
                    problems.append(_unknown("morph", c.morph, layout.morph_names, where))
                elif isinstance(c, d.ShaderTarget) and c.parameter not in layout.shader_names:
                    problems.append(_unknown("shader parameter", c.parameter, layout.shader_names, where))
                elif isinstance(c, d.AutonomousTarget) and c.parameter not in autonomous:
                    problems.append(_unknown("autonomous parameter", c.parameter, autonomous, where))
    return problems


def check_nuclei(script: d.Script, defined: Iterable[int] = ()) -> list[d.Diagnostic]:
    """Errors for key poses naming a nucleus that is not defined before them (in the script, or in
    ``defined``: the engine's, from earlier scripts), since the last TIME_RESET."""
    known, problems = set(defined), []
    for item in script.items:
        if isinstance(item, d.TimeReset):
            known.clear()
        elif isinstance(item, d.Nucleus):
            known.add(item.id)
        elif isinstance(item, d.Sequence):
            for element in item.elements:
                nucleus = getattr(element, "nucleus", None)
                if nucleus is not None and nucleus not in known:
                    where = sorted(known)
                    problems.append(
                        d.Diagnostic(
                            "error",
                            element.location or d.Location(script.source, 0),
                            f"NUCLEUS:{nucleus} is not defined; define it "
                            f"first with BEGIN NUCLEUS NUCLEUS_ID:{nucleus} "
                            f"… END (since the last TIME_RESET)"
                            + (f"; defined: {', '.join(map(str, where))}" if where else ""),
                        )
                    )
    return problems
