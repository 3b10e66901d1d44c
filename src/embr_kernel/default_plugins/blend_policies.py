"""Built-in blend policies: ``priority`` and ``weighted`` (see :mod:`embr_kernel.blending`)."""

from embr_kernel.blending import PriorityOverride, WeightedBlend
from embr_kernel.hookspecs import hookimpl


@hookimpl
def register_blend_policies(register):
    register(PriorityOverride())
    register(WeightedBlend())
