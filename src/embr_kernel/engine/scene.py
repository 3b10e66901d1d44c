"""Character instances as the engine runs them: each with its character and scheduler. The scene
they come from (``[scene.<instance>]`` in embr.toml, :class:`InstanceSpec`) is read by
:mod:`embr_kernel.plugin_system.scene_config`, re-exported here."""

from __future__ import annotations

from typing import TYPE_CHECKING

from embr_kernel.contracts.expressivity import personality_of
from embr_kernel.core.character import Character
from embr_kernel.plugin_system.scene_config import InstanceSpec, character_instances, scene_from_config

if TYPE_CHECKING:
    from embr_kernel.core.pose import Pose
    from embr_kernel.engine.scheduler import Scheduler
    from embr_kernel.plugin_system.kernel import Kernel

__all__ = ["Instance", "InstanceSpec", "character_instances", "personality", "scene_from_config"]


class Instance:
    """A character instance: its name(s), character type, placement and scheduler."""

    def __init__(self, spec: InstanceSpec, character: Character, scheduler: Scheduler):
        self.spec, self.character, self.scheduler = spec, character, scheduler

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def pose(self) -> Pose:
        return self.scheduler.shown


def personality(kernel: Kernel, character: Character, instance: str) -> tuple[float, float, float, float]:
    """An instance's default expressivity: ``personality`` of its [scene.<name>] table, else its
    character's ``personality_*`` settings."""
    given = kernel.config.scene().get(instance, {}).get("personality")
    if given is not None:
        spatial, temporal, power, fluidity = (float(v) for v in given)  # checked: four numbers
        return spatial, temporal, power, fluidity
    return personality_of(character)
