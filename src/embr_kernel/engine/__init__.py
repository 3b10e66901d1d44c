"""The motion engine: motion factory → segments with actuators → scheduler → pose blender.

:class:`Engine` is the embedding API (instances, scripts at any time, offline bakes or live
frames, feedback); :mod:`.factory` turns descriptions into timed segments, :mod:`.scheduler` makes
each instance's pose per frame, :mod:`.interpolation` and :mod:`.timewarp` shape the motion
between key poses, :mod:`.feedback` reports progress, :mod:`.scene` places instances.
"""

from .engine import Engine, Instance
from .feedback import Event, EventLog, FeedbackListener, read_events
from .interpolation import RotationKeys
from .scene import InstanceSpec
from .timewarp import TimeWarp

__all__ = ["Engine", "Event", "EventLog", "FeedbackListener", "Instance", "InstanceSpec", "RotationKeys",
           "TimeWarp", "read_events"]
