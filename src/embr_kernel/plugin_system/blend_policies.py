"""Built-in blend policies: ``priority`` and ``weighted`` (see :mod:`embr_kernel.contracts.blending`)."""

from embr_kernel.contracts.blending import PriorityOverride, WeightedBlend
from embr_kernel.plugin_system.hookspecs import hookimpl


@hookimpl
def register_blend_policies(register):
    register(PriorityOverride())
    register(WeightedBlend())
