"""Morph-target actuator: ramps logical morph weights (EMBRScript ``MORPH_TARGET``).

Weights are clamped to each morph's range from the character, else to the
original engine's [0, 1.51].
"""

from collections.abc import Mapping

import embr_kernel as embr
from embr_kernel import Channel, PoseLayout, ScalarRamp
from embr_kernel.actuator import ActuatorRequest
from embr_kernel.description import MorphTarget

DEFAULT_RANGE = (0.0, 1.51)


def ramp(layout: PoseLayout, targets: Mapping[str, float],
         ranges: Mapping[str, tuple[float, float]] | None = None) -> ScalarRamp:
    """A ramp of the named morph weights from their current values to ``targets``."""
    return ScalarRamp.towards(Channel.MORPH, layout, targets, ranges, DEFAULT_RANGE)


def create(request: ActuatorRequest) -> list[ScalarRamp]:
    """The ramp of a key pose's MORPH_TARGETs, in the character's morph ranges."""
    ranges = {m.name: (m.minimum, m.maximum) for m in request.character.morphs}
    return [ScalarRamp.for_request(request, Channel.MORPH, MorphTarget, "morph", ranges, DEFAULT_RANGE)]


MORPH = embr.ActuatorType(
    name="morph", channel=Channel.MORPH, constraint_kinds=("MORPH_TARGET",), create=create,
    description="linear ramp of morph-target weights, clamped to each morph's range")


@embr.hookimpl
def register_actuators(register):
    register(MORPH)
