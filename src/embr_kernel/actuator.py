"""Actuators: what a segment drives, one channel of the pose each.

An actuator plugin registers an :class:`ActuatorType` per constraint kind it
realises (EMBRScript's ``MORPH_TARGET``, ``POSITION_CONSTRAINT``, …); the
motion factory asks it to ``create`` an :class:`Actuator` for each constraint
and puts it in a :class:`~embr_kernel.segment.Segment`. Per frame the segment
calls ``sample(u, pose)`` with its progress ``u`` in [0, 1].
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any, Protocol, runtime_checkable

import attrs
import numpy as np

from .pose import Channel, Pose, PoseLayout


@runtime_checkable
class Actuator(Protocol):
    """Drives entries ``indices`` of one ``channel`` of a character's pose."""

    channel: Channel
    indices: np.ndarray

    def begin(self, pose: Pose) -> None:
        """Called once when the segment activates, with the pose current then."""
        ...

    def sample(self, u: float, pose: Pose) -> np.ndarray:
        """Values for ``indices`` at progress ``u`` (0 at the segment start, 1 at
        its target), given the pose underneath this frame (read only)."""
        ...


@attrs.frozen
class ActuatorType:
    """A kind of actuator a plugin provides, registered by name."""

    name: str
    channel: Channel
    #: The description's constraint kinds this actuator realises.
    constraint_kinds: tuple[str, ...]
    #: Builds an :class:`Actuator`; its arguments are this type's own contract.
    create: Callable[..., Actuator]
    description: str = ""
    options: Mapping[str, Any] = attrs.field(factory=dict)


@attrs.define
class ScalarRamp:
    """A linear ramp of scalar entries from their values at activation to
    targets: the original's morph, shader and autonomous-parameter actuators."""

    channel: Channel
    indices: np.ndarray
    targets: np.ndarray
    _start: np.ndarray | None = attrs.field(default=None, init=False)

    @classmethod
    def towards(cls, channel: Channel, layout: PoseLayout, targets: Mapping[str, float],
                ranges: Mapping[str, tuple[float, float]] | None = None,
                default_range: tuple[float, float] = (-math.inf, math.inf)) -> ScalarRamp:
        """A ramp to named ``targets``, each clamped to its range.

        Unknown names raise :class:`~embr_kernel.errors.UnknownNameError`."""
        ranges = ranges or {}
        low, high = np.array([ranges.get(name, default_range) for name in targets], dtype=float).reshape(-1, 2).T
        values = np.clip(np.array(list(targets.values()), dtype=float), low, high)
        return cls(channel, layout.indices(channel, targets), values)

    def begin(self, pose: Pose) -> None:
        self._start = pose[self.channel][self.indices].copy()

    def sample(self, u: float, pose: Pose) -> np.ndarray:
        if self._start is None:
            raise RuntimeError("ScalarRamp.sample() before begin()")
        return self._start + (self.targets - self._start) * u
