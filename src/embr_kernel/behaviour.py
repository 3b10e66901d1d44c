"""Autonomous behaviours: breathing, blinking, … that run by themselves.

A behaviour plugin registers a :class:`BehaviourType`: a name, the parameters
it declares (scripts ramp them with ``AUTONOMOUS_BEHAVIOR`` / ``BEHAVIOR_KEY``;
these declarations are what such names are checked against) and ``create``,
which gives a running :class:`Behaviour` for one character with its own seeded
random generator. Each frame the engine calls ``update`` and blends what it
returns underneath the scripted motion (priority
:data:`~embr_kernel.blending.AUTONOMOUS_PRIORITY`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Protocol, runtime_checkable

import attrs
import numpy as np

from .blending import Contribution
from .pose import PoseLayout


@attrs.frozen
class Parameter:
    """A behaviour parameter a script may set, with its default and range."""

    name: str
    default: float
    minimum: float = -math.inf
    maximum: float = math.inf
    unit: str = ""
    description: str = ""

    def __attrs_post_init__(self) -> None:
        if not self.minimum <= self.default <= self.maximum:
            raise ValueError(f"parameter {self.name}: default {self.default} is outside "
                             f"[{self.minimum}, {self.maximum}]")

    def clamp(self, value: float) -> float:
        return min(max(value, self.minimum), self.maximum)


@runtime_checkable
class Behaviour(Protocol):
    """One behaviour running on one character."""

    def update(self, time: float, parameters: Mapping[str, float]) -> Sequence[Contribution]:
        """What the behaviour contributes at ``time`` (seconds, non-decreasing
        between calls except after a reset), given the current parameter values."""
        ...


@runtime_checkable
class BehaviourType(Protocol):
    name: str
    parameters: Sequence[Parameter]

    def create(self, layout: PoseLayout, rng: np.random.Generator) -> Behaviour:
        """A running behaviour for a character whose poses have ``layout``."""
        ...


def parameter_defaults(behaviour: BehaviourType) -> dict[str, float]:
    return {p.name: p.default for p in behaviour.parameters}
