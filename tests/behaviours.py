"""Running one behaviour on its own, frame by frame, for the behaviour tests."""

from __future__ import annotations

import attrs
import numpy as np

from embr_kernel import Pose, PoseLayout, parameter_defaults
from embr_kernel.contracts.behaviour import BehaviourFrame


@attrs.frozen
class LayoutOnly:
    """A stand-in character for behaviours that only need its pose layout (morph names)."""

    layout: PoseLayout


def run_alone(
    behaviour_type, character, seconds: float, fps: float = 60.0, seed: int = 0, events=None, options=None, **parameters
) -> list[list]:
    """The layers a behaviour makes, frame by frame, over an unmoving rest pose."""
    running = behaviour_type.create(
        character, np.random.default_rng(seed), {**getattr(behaviour_type, "options", {}), **(options or {})}
    )
    values = parameter_defaults(behaviour_type) | parameters
    pose = Pose.rest(character.layout)
    frames = []
    for i in range(int(round(seconds * fps))):
        fired = tuple((events or {}).get(i, ()))
        frame = BehaviourFrame(i / fps, 1 / fps if i else 0.0, values, pose, pose, character, fired)
        frames.append(list(running.update(frame)))
    return frames
