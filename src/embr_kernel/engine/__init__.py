"""The motion engine: motion factory → segments with actuators → scheduler → pose blender.

:class:`Engine` is the embedding API (instances, scripts at any time, offline bakes or live
frames, feedback); :mod:`.factory` turns descriptions into timed segments, :mod:`.scheduler` makes
each instance's pose per frame, :mod:`.interpolation` and :mod:`.timewarp` shape the motion
between key poses, :mod:`.feedback` reports progress, :mod:`.scene` places instances,
:mod:`.resolve` checks a description's names before anything runs.

Layer 6 of 7: imports the layers below it; only ``cli`` imports it.
"""

from embr_kernel.engine.engine import Engine, Instance
from embr_kernel.engine.feedback import Event, EventLog, FeedbackListener, read_events
from embr_kernel.engine.interpolation import RotationKeys
from embr_kernel.engine.scene import InstanceSpec
from embr_kernel.engine.timewarp import TimeWarp

__all__ = ["Engine", "Event", "EventLog", "FeedbackListener", "Instance", "InstanceSpec", "RotationKeys",
           "TimeWarp", "read_events"]
