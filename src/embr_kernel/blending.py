"""Blend policies: how concurrent contributions to one channel combine.

Each frame every active segment and behaviour proposes values for some entries
of a channel (a :class:`Contribution`). A :class:`BlendPolicy`, chosen per
channel by name (``[blending]`` in ``embr.toml``), folds them onto the
underlying pose. The two built-ins are registered through the
``register_blend_policies`` hook like any plugin's:

``priority``
    Contributions are laid on top of each other in (priority, order) order,
    each mixed in by its fade weight: a higher priority (an ``asap`` sequence,
    a kinematic constraint) overrides what runs below it and, as its weight
    fades, hands back smoothly.
``weighted``
    A weighted average by fade weight, ignoring priority; where the weights
    sum to less than one the underlying pose fills the rest.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Protocol, runtime_checkable

import attrs
import numpy as np

from . import quaternion
from .pose import Channel, Pose

#: Priority of autonomous behaviours: below every scripted segment.
AUTONOMOUS_PRIORITY = -100


def _indices(value) -> np.ndarray:
    return np.asarray(value, dtype=np.intp).reshape(-1)


@attrs.frozen(eq=False)
class Contribution:
    """Values proposed for entries ``indices`` of ``channel``.

    ``values`` has shape ``(K, 4)`` for rotations, ``(K, 3)`` for translations
    and ``(K,)`` for scalar channels. ``weight`` is the fade weight in [0, 1];
    ``order`` breaks priority ties (the larger, usually the later start, wins).
    """

    channel: Channel
    indices: np.ndarray = attrs.field(converter=_indices)
    values: np.ndarray = attrs.field(converter=lambda v: np.asarray(v, dtype=float))
    weight: float = 1.0
    priority: int = 0
    order: int = 0

    def __attrs_post_init__(self) -> None:
        self.channel.check_values(self.indices, self.values, "contribution")
        if not 0.0 <= self.weight <= 1.0:
            raise ValueError(f"contribution weight {self.weight} is outside [0, 1]")


@runtime_checkable
class BlendPolicy(Protocol):
    """Combines one channel's contributions onto the underlying values."""

    name: str
    description: str

    def blend(self, base: np.ndarray, contributions: Sequence[Contribution],
              channel: Channel) -> np.ndarray:
        """Return a new array shaped like ``base``; never modify ``base``."""
        ...


def mix(current: np.ndarray, target: np.ndarray, weight: float, channel: Channel) -> np.ndarray:
    """``current`` moved ``weight`` of the way to ``target`` (slerp for rotations)."""
    if weight >= 1.0:
        return target
    if channel is Channel.ROTATION:
        return quaternion.slerp(current, target, weight)
    return current + (target - current) * weight


@attrs.frozen
class PriorityOverride:
    name: str = "priority"
    description: str = "higher priority (then later start) overrides, mixed in by its fade weight"

    def blend(self, base, contributions, channel):
        result = np.array(base, dtype=float)
        for c in sorted(contributions, key=lambda c: (c.priority, c.order)):
            result[c.indices] = mix(result[c.indices], c.values, c.weight, channel)
        return result


@attrs.frozen
class WeightedBlend:
    name: str = "weighted"
    description: str = "average weighted by fade weights; the underlying pose fills any remainder"

    def blend(self, base, contributions, channel):
        base = np.asarray(base, dtype=float)
        total = np.zeros(len(base))
        accumulated = np.zeros_like(base)
        for c in contributions:
            values = c.values
            if channel is Channel.ROTATION:
                values = quaternion.align(base[c.indices], values)
            np.add.at(total, c.indices, c.weight)
            np.add.at(accumulated, c.indices, c.weight * values)
        scale = np.maximum(total, 1.0)
        remainder = np.clip(1.0 - total, 0.0, 1.0)
        if base.ndim > 1:
            scale, remainder = scale[:, None], remainder[:, None]
        result = accumulated / scale + base * remainder
        return quaternion.normalize(result) if channel is Channel.ROTATION else result


def blend_pose(base: Pose, contributions: Iterable[Contribution],
               policies: Mapping[Channel, BlendPolicy]) -> Pose:
    """A new pose: ``base`` with every channel's contributions folded in by
    that channel's policy. Channels nobody contributes to are copied."""
    by_channel: dict[Channel, list[Contribution]] = {}
    for c in contributions:
        by_channel.setdefault(c.channel, []).append(c)
    result = base.copy()
    for channel, group in by_channel.items():
        result[channel] = policies[channel].blend(base[channel], group, channel)
    return result
