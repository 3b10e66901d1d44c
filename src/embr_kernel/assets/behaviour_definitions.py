"""A character configuration's own behaviours (``<autonomousBehavior>``), checked and turned into
the definitions :mod:`embr_kernel.plugin_system.configured_behaviours` runs."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

from embr_kernel.assets.character_spec import BehaviourSpec
from embr_kernel.core.character import BehaviourDefinition, MorphKeyAnimation, SkeletalAnimation
from embr_kernel.core.errors import did_you_mean


def behaviour_definitions(
    specs: Sequence[BehaviourSpec],
    problem: Callable[[int, str], None],
    morph_names: set[str],
    parameters: Mapping[str, float],
) -> tuple[BehaviourDefinition, ...]:
    """The configuration's ``<autonomousBehavior>``s checked against the character's morphs and
    autonomous parameters (each unknown name reported to ``problem(line, message)``)."""
    result = []
    for b in specs:
        if b.trigger != "event" and b.frequency not in parameters:
            problem(
                b.line,
                f"behaviour '{b.name}': frequency parameter '{b.frequency}' is not an "
                f"autonomousParameter{did_you_mean(b.frequency, parameters)}",
            )
        morph = []
        for animation_spec in b.morph_animations:
            if animation_spec.weight not in parameters:
                problem(
                    animation_spec.line,
                    f"behaviour '{b.name}': weight parameter "
                    f"'{animation_spec.weight}' is not an autonomousParameter"
                    f"{did_you_mean(animation_spec.weight, parameters)}",
                )
            for key in animation_spec.keys:
                if key.morph not in morph_names and morph_names:
                    problem(
                        key.line,
                        f"behaviour '{b.name}': unknown morph '{key.morph}'{did_you_mean(key.morph, morph_names)}",
                    )
            morph.append(
                MorphKeyAnimation(animation_spec.weight, tuple((k.morph, k.time, k.value) for k in animation_spec.keys))
            )
        skeletal = tuple(SkeletalAnimation(s.clip, s.group, s.weight, s.use_velocity) for s in b.skeletal_animations)
        result.append(
            BehaviourDefinition(
                b.name,
                b.trigger,
                b.frequency,
                tuple(morph),
                skeletal,
                None if b.duration is None else b.duration / 1000.0,
                b.line,
            )
        )
    return tuple(result)
