"""Autonomous-parameter actuator: ramps a behaviour's parameter over time
(EMBRScript ``AUTONOMOUS_BEHAVIOR``, e.g. ``breathingFrequency``).

Values are clamped to the range the behaviour declares for the parameter.
"""

from collections.abc import Mapping, Sequence

import embr_kernel as embr
from embr_kernel import Channel, Parameter, PoseLayout, ScalarRamp
from embr_kernel.contracts.actuator import ActuatorRequest
from embr_kernel.core.description import AutonomousTarget


def ramp(layout: PoseLayout, targets: Mapping[str, float], parameters: Sequence[Parameter] = ()) -> ScalarRamp:
    """A ramp of the named parameters from their current values to ``targets``;
    ``parameters`` are the declarations of the character's behaviours."""
    ranges = {p.name: (p.minimum, p.maximum) for p in parameters}
    return ScalarRamp.towards(Channel.AUTONOMOUS, layout, targets, ranges)


def create(request: ActuatorRequest) -> list[ScalarRamp]:
    """The ramp of a key pose's AUTONOMOUS_BEHAVIOR targets; ``request.details["parameters"]``:
    the running behaviours' parameter declarations (their ranges clamp the values)."""
    ranges = {p.name: (p.minimum, p.maximum) for p in request.details.get("parameters", ())}
    return [ScalarRamp.for_request(request, Channel.AUTONOMOUS, AutonomousTarget, "parameter", ranges)]


AUTONOMOUS_PARAMETER = embr.ActuatorType(
    name="autonomous-parameter",
    channel=Channel.AUTONOMOUS,
    constraint_kinds=("AUTONOMOUS_BEHAVIOR",),
    create=create,
    description="linear ramp of autonomous-behaviour parameters, clamped to their ranges",
)


@embr.hookimpl
def register_actuators(register):
    register(AUTONOMOUS_PARAMETER)
