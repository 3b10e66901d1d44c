"""Shader-parameter actuator: ramps the character's shader parameters
(EMBRScript ``SHADER``, e.g. ``blushing``, ``paling``).

The original did not clamp shader values; here a parameter the character
declares with a range is clamped to it.
"""

from collections.abc import Mapping

import embr_kernel as embr
from embr_kernel import Channel, PoseLayout, ScalarRamp
from embr_kernel.contracts.actuator import ActuatorRequest
from embr_kernel.core.description import ShaderTarget


def ramp(
    layout: PoseLayout, targets: Mapping[str, float], ranges: Mapping[str, tuple[float, float]] | None = None
) -> ScalarRamp:
    """A ramp of the named shader parameters from their current values to ``targets``."""
    return ScalarRamp.towards(Channel.SHADER, layout, targets, ranges)


def create(request: ActuatorRequest) -> list[ScalarRamp]:
    """The ramp of a key pose's SHADER targets, in the ranges the character declares."""
    ranges = {s.name: (s.minimum, s.maximum) for s in request.character.shaders}
    return [ScalarRamp.for_request(request, Channel.SHADER, ShaderTarget, "parameter", ranges)]


SHADER = embr.ActuatorType(
    name="shader",
    channel=Channel.SHADER,
    constraint_kinds=("SHADER",),
    create=create,
    description="linear ramp of shader parameters, clamped to declared ranges",
)


@embr.hookimpl
def register_actuators(register):
    register(SHADER)
