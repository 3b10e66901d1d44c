"""The motion engine: motion factory → segments with actuators → scheduler → pose blender.

:class:`Engine` is the embedding API (instances, scripts at any time, offline bakes or live
frames, feedback; its argument checks in :mod:`.arguments`, bakes in :mod:`.baking`, behaviour
start-up in :mod:`.autonomy`); :mod:`.factory` turns descriptions into timed segments (names
checked by ``contracts.resolve``, nuclei applied by ``contracts.expressivity``), :mod:`.scheduler`
makes each instance's pose per frame, :mod:`.timewarp` shapes the motion between key poses
(interpolated by ``core.interpolation``), :mod:`.feedback` reports progress, :mod:`.scene`
places instances, :mod:`.configured` runs a character configuration's own behaviours.

Layer 6 of 7: imports the layers below it.
"""

from embr_kernel.core.interpolation import RotationKeys
from embr_kernel.core.timewarp import TimeWarp
from embr_kernel.engine.engine import Engine, Instance
from embr_kernel.engine.feedback import Event, EventLog, FeedbackListener, read_events
from embr_kernel.engine.scene import InstanceSpec

__all__ = [
    "Engine",
    "Event",
    "EventLog",
    "FeedbackListener",
    "Instance",
    "InstanceSpec",
    "RotationKeys",
    "TimeWarp",
    "read_events",
]
