"""Segments: timed pieces of motion over a body group.

A segment moves its actuators from the pose current at ``start`` to their
targets at ``reach``, holds them for ``hold`` seconds and ends at
``end = reach + hold`` (the original's timing: a key pose's ``TIME_POINT`` is
``reach``, its ``HOLD`` is ``hold``). Its fade weight ramps 0 → 1 over
``fade_in`` after ``start`` and 1 → 0 over ``fade_out`` before ``end``.
"""

from __future__ import annotations

from collections.abc import Iterable

import attrs

from embr_kernel.contracts.actuator import Actuator
from embr_kernel.contracts.blending import Contribution
from embr_kernel.core.pose import Pose


def _non_negative(instance, attribute, value) -> None:
    if not value >= 0.0:
        raise ValueError(f"segment {attribute.name} must be >= 0, got {value}")


def _actuators(values: Iterable[Actuator]) -> tuple[Actuator, ...]:
    return tuple(values)  # a typed converter: mypy cannot type converter=tuple


@attrs.frozen(eq=False)
class Segment:
    actuators: tuple[Actuator, ...] = attrs.field(converter=_actuators)
    start: float
    reach: float
    hold: float = attrs.field(default=0.0, validator=_non_negative)
    fade_in: float = attrs.field(default=0.0, validator=_non_negative)
    fade_out: float = attrs.field(default=0.0, validator=_non_negative)
    priority: int = 0
    body_group: str = "all"

    def __attrs_post_init__(self) -> None:
        if self.reach < self.start:
            raise ValueError(f"segment reaches its target at {self.reach} s, before its start {self.start} s")

    @property
    def end(self) -> float:
        return self.reach + self.hold

    def is_active(self, t: float) -> bool:
        return self.start <= t <= self.end

    def progress(self, t: float) -> float:
        """0 at ``start``, 1 from ``reach`` on (through the hold)."""
        if t >= self.reach:
            return 1.0
        return max(0.0, (t - self.start) / (self.reach - self.start))

    def weight(self, t: float) -> float:
        """The fade weight at ``t``: 0 outside the segment."""
        if not self.is_active(t):
            return 0.0
        w = 1.0
        if self.fade_in > 0.0:
            w = min(w, (t - self.start) / self.fade_in)
        if self.fade_out > 0.0:
            w = min(w, (self.end - t) / self.fade_out)
        return min(max(w, 0.0), 1.0)

    def begin(self, pose: Pose) -> None:
        """Capture the pose current when the segment activates."""
        for actuator in self.actuators:
            actuator.begin(pose)

    def contributions(self, t: float, pose: Pose, order: int = 0) -> list[Contribution]:
        """What the segment proposes at ``t`` over ``pose`` (empty when inactive)."""
        weight = self.weight(t)
        if weight <= 0.0:
            return []
        u = self.progress(t)
        return [
            Contribution(a.channel, a.indices, a.sample(u, pose), weight, self.priority, order) for a in self.actuators
        ]
