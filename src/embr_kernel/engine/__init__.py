"""The motion engine: motion factory → segments with actuators → scheduler → pose blender.

:class:`Engine` is the embedding API (instances, scripts at any time, offline bakes or live
frames, feedback; its argument checks in :mod:`.arguments`, bakes in :mod:`.baking`, behaviour
start-up and switches in :mod:`.autonomy`); :mod:`.factory` turns descriptions into timed segments
(names checked by ``contracts.resolve``, nuclei applied by ``contracts.expressivity``, motion
between key poses shaped by ``core.timewarp`` and ``core.interpolation``); :mod:`.scheduler` makes
each instance's pose per frame (third-party blend policies behind :mod:`.checked_policy`);
:mod:`.feedback` reports progress (what is still to come in :mod:`.pending`); :mod:`.scene` places
instances.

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
