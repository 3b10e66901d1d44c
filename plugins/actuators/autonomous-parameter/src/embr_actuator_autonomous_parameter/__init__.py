"""Autonomous-parameter actuator: ramps a behaviour's parameter over time
(EMBRScript ``AUTONOMOUS_BEHAVIOR``, e.g. ``breathingFrequency``).

Values are clamped to the range the behaviour declares for the parameter.
"""

from collections.abc import Mapping, Sequence

import embr_kernel as embr
from embr_kernel import Channel, Parameter, PoseLayout, ScalarRamp


def create(layout: PoseLayout, targets: Mapping[str, float],
           parameters: Sequence[Parameter] = ()) -> ScalarRamp:
    """A ramp of the named parameters from their current values to ``targets``;
    ``parameters`` are the declarations of the character's behaviours."""
    ranges = {p.name: (p.minimum, p.maximum) for p in parameters}
    return ScalarRamp.towards(Channel.AUTONOMOUS, layout, targets, ranges)


AUTONOMOUS_PARAMETER = embr.ActuatorType(
    name="autonomous-parameter", channel=Channel.AUTONOMOUS, constraint_kinds=("AUTONOMOUS_BEHAVIOR",),
    create=create, description="linear ramp of autonomous-behaviour parameters, clamped to their ranges")


@embr.hookimpl
def register_actuators(register):
    register(AUTONOMOUS_PARAMETER)
