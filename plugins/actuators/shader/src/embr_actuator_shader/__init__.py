"""Shader-parameter actuator: ramps the character's shader parameters
(EMBRScript ``SHADER``, e.g. ``blushing``, ``paling``).

The original did not clamp shader values; here a parameter the character
declares with a range is clamped to it.
"""

from collections.abc import Mapping

import embr_kernel as embr
from embr_kernel import Channel, PoseLayout, ScalarRamp


def create(layout: PoseLayout, targets: Mapping[str, float],
           ranges: Mapping[str, tuple[float, float]] | None = None) -> ScalarRamp:
    """A ramp of the named shader parameters from their current values to ``targets``."""
    return ScalarRamp.towards(Channel.SHADER, layout, targets, ranges)


SHADER = embr.ActuatorType(
    name="shader", channel=Channel.SHADER, constraint_kinds=("SHADER",), create=create,
    description="linear ramp of shader parameters, clamped to declared ranges")


@embr.hookimpl
def register_actuators(register):
    register(SHADER)
