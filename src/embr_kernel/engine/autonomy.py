"""An instance's autonomous behaviours as it is made: every installed behaviour started on its
character (its own random stream: seed, instance, behaviour), the character's configured ones in
place of a plugin's of the same name, and which start disabled."""

from __future__ import annotations

import zlib
from collections.abc import Mapping, Sequence

import attrs
import numpy as np

from embr_kernel.contracts.behaviour import IDLE_INTENSITY, STAGES, parameter_defaults, stage_of
from embr_kernel.core.character import Character
from embr_kernel.core.errors import ConfigError, UnknownNameError, did_you_mean
from embr_kernel.engine.scene import InstanceSpec
from embr_kernel.plugin_system.configured_behaviours import configured_behaviours
from embr_kernel.plugin_system.kernel import Kernel


def start_behaviours(
    kernel: Kernel, seed: int, instance: str, character: Character
) -> tuple[dict, Character, list[str]]:
    """The instance's running behaviours by name, its character with every behaviour parameter
    in its pose layout (the character's own initial values win), and what could not be run."""

    def rng_for(name: str) -> np.random.Generator:
        return np.random.default_rng([seed, zlib.crc32(instance.encode()), zlib.crc32(name.encode())])

    types = kernel.behaviours.implementations()
    defaults = {IDLE_INTENSITY.name: IDLE_INTENSITY.default}
    for behaviour in types.values():
        defaults.update(parameter_defaults(behaviour))
    character = attrs.evolve(character, autonomous_defaults={**defaults, **character.autonomous_defaults})
    running: dict = {}
    notes: list[str] = []
    for name, behaviour in types.items():
        options = kernel.options("behaviour", name)
        try:
            made = behaviour.create(character, rng_for(name), options)
        except UnknownNameError:
            continue  # the character lacks what the behaviour moves (e.g. eyelid morphs)
        except Exception as error:  # a plugin's bug: reported, never fatal
            notes.append(f"behaviour '{name}' could not start on {instance}: {error!r}")
            continue
        if stage_of(made) not in STAGES:  # a misspelt stage would silently run the behaviour elsewhere
            notes.append(
                f"behaviour '{name}' could not start on {instance}: its stage is {stage_of(made)!r}, "
                f"not one of {', '.join(STAGES)}"
            )
            continue
        running[name] = made
    for name, configured in configured_behaviours(character, rng_for).items():
        running[name] = configured  # the character's own definition replaces a plugin's of that name
        notes += configured.notes
    return running, character, notes


def disabled_behaviours(kernel: Kernel, spec: InstanceSpec, behaviours: Mapping) -> list[str]:
    instance = spec.name
    scene = kernel.config.scene().get(instance, {})
    off = set(scene.get("disabled_behaviours", ()))
    unknown = sorted(off - set(behaviours) - set(kernel.behaviours.names()))
    off |= set(spec.disabled_behaviours) & set(behaviours)
    if unknown:
        raise ConfigError(
            f"[scene.{instance}] disabled_behaviours: unknown behaviour "
            f"'{unknown[0]}'{did_you_mean(unknown[0], behaviours)}"
        )
    for name in behaviours:
        if name in kernel.behaviours and not kernel.options("behaviour", name)["enabled"]:
            off.add(name)
    return sorted(off)


def enable_behaviour(targets: Sequence, name: str, enabled: bool, instance: str | None) -> None:
    """Switch behaviour ``name`` on or off on those of the ``targets`` (instances) that run it."""
    found = [i for i in targets if name in i.scheduler.behaviours]
    if not found:
        known = {n for i in targets for n in i.scheduler.behaviours}
        raise UnknownNameError("behaviour", name, known, " on " + (instance or "any instance"))
    for target in found:
        target.scheduler.behaviours[name].enabled = enabled


def set_parameter(kernel: Kernel, targets: Sequence, name: str, value: float) -> None:
    """Set autonomous parameter ``name`` now on every one of ``targets`` (instances), clamped to its
    declared range; every target is checked before any changes."""
    declared = {p.name: p for b in kernel.behaviours.implementations().values() for p in b.parameters}
    declared[IDLE_INTENSITY.name] = IDLE_INTENSITY
    for target in targets:
        names = target.character.layout.autonomous_names
        if name not in names:
            raise UnknownNameError("autonomous parameter", name, names, f" on {target.name}")
    clamped = declared[name].clamp(value) if name in declared else value
    for target in targets:
        index = target.character.layout.autonomous_names.index(name)
        for pose in (target.scheduler.held, target.scheduler.scripted):
            pose.autonomous[index] = clamped
