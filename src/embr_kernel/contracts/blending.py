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

What a plugin hands over (an actuator's values, a behaviour's layers, a
third-party policy's result) is checked at the boundary with
:func:`entries_problem` / :func:`blend_problem`: an index outside the pose, a
non-finite number or a zero quaternion never reaches a pose.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Protocol, runtime_checkable

import attrs
import numpy as np

from embr_kernel.core import kernels, quaternion
from embr_kernel.core.pose import Channel, Pose

#: Priority of autonomous behaviours: below every scripted segment.
AUTONOMOUS_PRIORITY = -100
#: A rotation whose quaternion is shorter than this has no direction: a plugin handing one over is refused.
MIN_QUATERNION_NORM = 1e-6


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

    def blend(self, base: np.ndarray, contributions: Sequence[Contribution], channel: Channel) -> np.ndarray:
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


def entries_problem(channel: Channel, indices: np.ndarray | None, values: np.ndarray, size: int) -> str | None:
    """What makes ``values`` for entries ``indices`` (``intp``, as contributions and layers hold
    them; None: all of a ``size``-entry channel, in order) unfit for a pose — an index outside the
    channel, which numpy would wrap around or refuse mid-frame, a NaN or infinity, a zero quaternion
    — or None: the check at every plugin boundary, one compiled call where all is well."""
    rotation = channel is Channel.ROTATION
    k = kernels.first_unfit(
        values, _ALL if indices is None else indices, size, MIN_QUATERNION_NORM if rotation else 0.0
    )
    if k < 0:
        return None
    if indices is not None and not 0 <= indices[k] < size:
        return f"{channel.value} index {int(indices[k])}, outside 0..{size - 1}"
    row = np.asarray(values, dtype=float)[k]
    what = "a non-finite value" if not np.isfinite(row).all() else "a zero quaternion"
    return f"{what} {row.tolist()} for {channel.value} entry {k if indices is None else int(indices[k])}"


_ALL = np.empty(0, dtype=np.intp)  # no indices to check: a whole channel's values


def blend_problem(result: object, base: np.ndarray, channel: Channel) -> str | None:
    """What is wrong with a blend policy's ``result`` for ``base`` (not an array shaped like it,
    unfit values), or None."""
    try:
        array = np.asarray(result, dtype=float)
    except (TypeError, ValueError):
        return f"returned {type(result).__name__} {result!r:.60}, not an array of numbers"
    if array.shape != np.shape(base):
        return f"returned shape {array.shape}, expected {np.shape(base)}"
    problem = entries_problem(channel, None, array, len(array))
    return f"returned {problem}" if problem else None


def blend_pose(base: Pose, contributions: Iterable[Contribution], policies: Mapping[Channel, BlendPolicy]) -> Pose:
    """A new pose: ``base`` with every channel's contributions folded in by
    that channel's policy. Channels nobody contributes to are copied."""
    by_channel: dict[Channel, list[Contribution]] = {}
    for c in contributions:
        by_channel.setdefault(c.channel, []).append(c)
    result = base.copy()
    for channel, group in by_channel.items():
        result[channel] = policies[channel].blend(base[channel], group, channel)
    return result
