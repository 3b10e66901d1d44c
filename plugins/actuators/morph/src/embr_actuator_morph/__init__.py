"""Morph-target actuators: ramps of logical morph weights (EMBRScript ``MORPH_TARGET``), and a
speech's viseme curves sampled every frame (``LIPSYNC``, :mod:`.lipsync`).

Weights are clamped to each morph's range from the character, else to the
original engine's [0, 1.51] (``embr_kernel.core.character.DEFAULT_MORPH_RANGE``).
"""

import functools
from collections.abc import Mapping

import embr_kernel as embr
from embr_kernel import Channel, PoseLayout, ScalarRamp
from embr_kernel.contracts.actuator import ActuatorRequest
from embr_kernel.core.character import DEFAULT_MORPH_RANGE
from embr_kernel.core.description import MorphTarget

from . import lipsync


def ramp(
    layout: PoseLayout, targets: Mapping[str, float], ranges: Mapping[str, tuple[float, float]] | None = None
) -> ScalarRamp:
    """A ramp of the named morph weights from their current values to ``targets``."""
    return ScalarRamp.towards(Channel.MORPH, layout, targets, ranges, DEFAULT_MORPH_RANGE)


@functools.lru_cache(maxsize=32)
def _ranges(character) -> dict[str, tuple[float, float]]:
    """Each morph's range (a character is immutable: computed once, not per key pose)."""
    return {m.name: (m.minimum, m.maximum) for m in character.morphs}


def create(request: ActuatorRequest) -> list[ScalarRamp]:
    """The ramp of a key pose's MORPH_TARGETs, in the character's morph ranges."""
    return [
        ScalarRamp.for_request(
            request, Channel.MORPH, MorphTarget, "morph", _ranges(request.character), DEFAULT_MORPH_RANGE
        )
    ]


MORPH = embr.ActuatorType(
    name="morph",
    channel=Channel.MORPH,
    constraint_kinds=("MORPH_TARGET",),
    create=create,
    description="linear ramp of morph-target weights, clamped to each morph's range",
)

LIPSYNC = embr.ActuatorType(
    name="lipsync",
    channel=Channel.MORPH,
    constraint_kinds=("LIPSYNC",),
    create=lipsync.create,
    description="a speech's viseme curves, sampled every frame on the face's viseme morphs (Phon*, ARKit, VRM)",
    priority=-1,  # a script's own MORPH_TARGET on a viseme overrides lip-sync while it runs
)


@embr.hookimpl
def register_actuators(register):
    register(MORPH)
    register(LIPSYNC)
