"""A third-party blend policy behind the scheduler's boundary: checked on every result, replaced by
the built-in ``priority`` for the run where it fails."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from embr_kernel.contracts.blending import BlendPolicy, Contribution, PriorityOverride, blend_problem
from embr_kernel.core.pose import Channel
from embr_kernel.plugin_system.plugins import owner_of


class CheckedPolicy:
    """A third-party blend policy behind the boundary: a result that is not an array shaped
    like the channel, or holds a NaN, an infinity or a zero quaternion, is refused, reported once,
    and the built-in ``priority`` blends that channel on this character for the rest of the run."""

    def __init__(self, policy: BlendPolicy, failures: list[str]):
        self.policy, self.failures, self.stopped = policy, failures, False
        self.name, self.description = policy.name, getattr(policy, "description", "")

    def blend(self, base: np.ndarray, contributions: Sequence[Contribution], channel: Channel) -> np.ndarray:
        if not self.stopped:
            try:
                result = self.policy.blend(base.copy(), contributions, channel)  # the held pose stays its own
                problem = blend_problem(result, base, channel)
            except Exception as error:  # a plugin's bug: the built-in takes over, the character goes on
                problem = f"raised {error!r}"
            if problem is None:
                return np.asarray(result, dtype=float)
            self.stopped = True
            self.failures.append(
                f"blend policy '{self.name}' failed on channel {channel.value} and was replaced by 'priority' "
                f"for this run: {problem}; from {owner_of(self.policy)}"
            )
        return _PRIORITY.blend(base, contributions, channel)


_PRIORITY = PriorityOverride()
