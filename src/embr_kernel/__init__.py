"""EMBR for Python: the kernel every plugin builds on.

Plugins import what they implement from here::

    import embr_kernel as embr

    @embr.hookimpl
    def register_behaviours(register):
        register(MyBehaviour())
"""

from embr_kernel.contracts.actuator import Actuator, ActuatorType, ScalarRamp
from embr_kernel.contracts.behaviour import Behaviour, BehaviourType, Parameter, parameter_defaults
from embr_kernel.contracts.blending import AUTONOMOUS_PRIORITY, BlendPolicy, Contribution, blend_pose
from embr_kernel.contracts.segment import Segment
from embr_kernel.core.errors import ConfigError, EmbrError, NameConflictError, UnknownNameError
from embr_kernel.core.interpolation import RotationKeys
from embr_kernel.core.pose import Channel, Pose, PoseLayout
from embr_kernel.core.version import __version__
from embr_kernel.plugin_system.config import Config
from embr_kernel.plugin_system.hookspecs import hookimpl
from embr_kernel.plugin_system.kernel import Kernel

__all__ = [
    "AUTONOMOUS_PRIORITY",
    "Actuator",
    "ActuatorType",
    "Behaviour",
    "BehaviourType",
    "BlendPolicy",
    "Channel",
    "Config",
    "ConfigError",
    "Contribution",
    "EmbrError",
    "Kernel",
    "NameConflictError",
    "Parameter",
    "Pose",
    "PoseLayout",
    "RotationKeys",
    "ScalarRamp",
    "Segment",
    "UnknownNameError",
    "__version__",
    "blend_pose",
    "hookimpl",
    "parameter_defaults",
]
