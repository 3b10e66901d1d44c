"""EMBR for Python: the kernel every plugin builds on.

Plugins import what they implement from here::

    import embr_kernel as embr

    @embr.hookimpl
    def register_behaviours(register):
        register(MyBehaviour())
"""

__version__ = "0.1.0"

from .actuator import Actuator, ActuatorType, ScalarRamp  # noqa: E402
from .behaviour import Behaviour, BehaviourType, Parameter, parameter_defaults  # noqa: E402
from .blending import AUTONOMOUS_PRIORITY, BlendPolicy, Contribution, blend_pose  # noqa: E402
from .config import Config  # noqa: E402
from .errors import ConfigError, EmbrError, NameConflictError, UnknownNameError  # noqa: E402
from .hookspecs import hookimpl  # noqa: E402
from .kernel import Kernel  # noqa: E402
from .pose import Channel, Pose, PoseLayout  # noqa: E402
from .segment import Segment  # noqa: E402

__all__ = [
    "AUTONOMOUS_PRIORITY", "Actuator", "ActuatorType", "Behaviour", "BehaviourType", "BlendPolicy",
    "Channel", "Config", "ConfigError", "Contribution", "EmbrError", "Kernel", "NameConflictError",
    "Parameter", "Pose", "PoseLayout", "ScalarRamp", "Segment", "UnknownNameError", "__version__",
    "blend_pose", "hookimpl", "parameter_defaults",
]
