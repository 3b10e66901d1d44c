"""The realizer: character instances, each with its scheduler, driven by scripts over time.

::

    from embr_kernel.engine import Engine

    engine = Engine()                      # the configured scene: Amber, the default character
    engine.subscribe(print)                # feedback events
    engine.submit(open("wave.embr").read(), "wave.embr")
    tracks = engine.bake(fps=60)           # offline: {instance: PoseTrack} until every sequence ends
    # or, live: engine.advance(t) each frame (t in seconds, never decreasing), engine.pose("Amber")

A script is read by a front-end, planned whole (every name resolved, every actuator built) and
only then applied, so a rejected script changes nothing. Scripts may arrive at any time, also from
another thread while frames are being made.
"""

from __future__ import annotations

import threading
import warnings
import zlib
from collections.abc import Iterable, Sequence

import attrs
import numpy as np

from .. import description as d
from ..errors import EmbrError, ScriptError, UnknownNameError
from ..frontend import choose_frontend
from ..kernel import Kernel
from ..pose import Pose
from ..segment import Segment
from ..track import PoseTrack
from .factory import plan
from .feedback import Event, EventLog, Subscriber
from .scene import InstanceSpec, scene_from_config
from .scheduler import Scheduler

SETTLE = 0.5  # seconds a bake runs past the last sequence's end


class Instance:
    """A character instance: its name(s), character type, placement and scheduler."""

    def __init__(self, spec: InstanceSpec, character, scheduler: Scheduler):
        self.spec, self.character, self.scheduler = spec, character, scheduler

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def pose(self) -> Pose:
        return self.scheduler.shown


class Engine:
    def __init__(self, kernel: Kernel | None = None, scene: Sequence[InstanceSpec] | None = None, seed: int = 0):
        self.kernel = kernel or Kernel()
        self.seed = seed
        self.time = 0.0
        self.offset = 0.0  # engine time of the last TIME_RESET: the script clock's zero
        self.nuclei: dict[int, d.Nucleus] = {}
        self.instances: dict[str, Instance] = {}
        self._names: dict[str, str] = {}
        self._subscribers: list[Subscriber] = []
        self._pending: list[tuple[float, int, Event]] = []  # (scheduled, sequence or -1, event)
        self._sequences = 0
        self._lock = threading.RLock()
        self._listeners = list(self.kernel.feedback_listeners.implementations().items())
        policies = self.kernel.blend_policy_for()
        for spec in scene if scene is not None else scene_from_config(self.kernel):
            character = self.kernel.character(spec.character)
            scheduler = Scheduler(character.rest_pose(), self._behaviours(spec.name, character), policies)
            self.instances[spec.name] = Instance(spec, character, scheduler)
            for name in spec.names:
                self._names[name] = spec.name

    def _behaviours(self, instance: str, character) -> list:
        running = []
        for name, behaviour in self.kernel.behaviours.implementations().items():
            rng = np.random.default_rng([self.seed, zlib.crc32(instance.encode()), zlib.crc32(name.encode())])
            try:
                running.append(behaviour.create(character.layout, rng))
            except UnknownNameError:
                continue  # the character lacks what the behaviour moves (e.g. eyelid morphs)
        return running

    # -- scripts --------------------------------------------------------------------------------------
    def instance(self, name: str) -> Instance:
        try:
            return self.instances[self._names[name]]
        except KeyError:
            raise UnknownNameError("character", name, self._names,
                                   " in this scene (configure instances with [scene.<name>] in embr.toml)") from None

    def submit(self, text: str, source: str = "<script>", frontend: str | None = None) -> d.Script:
        """Read ``text`` and schedule it from now. Raises :class:`ScriptError` (every error,
        located) and changes nothing if the script has any error or names anything the scene's
        characters or the installed plugins lack."""
        language = self._frontend(text, source, frontend)
        try:
            script = language.parse(text, source)
        except ScriptError as error:
            self._reject(error.diagnostics)
            raise
        return self.submit_description(script)

    def submit_description(self, script: d.Script) -> d.Script:
        """Schedule a motion description (from any front-end) from now; as :meth:`submit`."""
        with self._lock:
            def character_for(name: str):
                instance = self.instance(name)
                return instance.name, instance.character

            behaviours = self.kernel.behaviours.implementations().values()
            planned = plan(script, self.time, self.offset, character_for, self.kernel.actuators.implementations(),
                           [p for b in behaviours for p in b.parameters])
            if planned.errors:
                self._reject(list(planned.errors) + list(script.warnings) + list(planned.warnings))
                raise ScriptError(list(planned.errors) + list(planned.warnings))
            for warning in [*script.warnings, *planned.warnings]:
                self._emit(Event("warning", self.time, self.time, message=warning.message,
                                 location=str(warning.location)))
            for operation in planned.operations:
                self._apply(operation)
            return script

    def _frontend(self, text: str, source: str, name: str | None):
        return choose_frontend(self.kernel.frontends, source, text, name, default="embrscript")

    def _reject(self, diagnostics: Iterable[d.Diagnostic]) -> None:
        errors = [x for x in diagnostics if x.severity == "error"]
        first = errors[0].location if errors else ""
        self._emit(Event("rejected", self.time, self.time, message="; ".join(
            f"{x.location}: {x.message}" for x in errors), location=str(first)))

    def _apply(self, operation: tuple) -> None:
        kind = operation[0]
        if kind == "reset":
            self.offset = operation[1]
            self.nuclei.clear()
            for instance in self.instances.values():
                for number in instance.scheduler.cancel():
                    self._emit(Event("cancelled", self.time, self.time, instance.name, number))
            ended = {n for _, n, e in self._pending if e.kind == "sequence-end"}
            self._pending = [p for p in self._pending if p[1] not in ended]
        elif kind == "nucleus":
            self.nuclei[operation[1].id] = operation[1]
        elif kind == "message":
            self._emit(Event("message", self.time, self.time, message=operation[1], location=operation[2]))
        else:
            self._schedule(operation[1])

    def _schedule(self, planned) -> None:
        number = self._sequences
        self._sequences += 1
        scheduler = self.instances[planned.instance].scheduler
        for p in planned.segments:
            segment = Segment(p.actuators, p.start, p.reach, p.end - p.reach, p.fade_in, p.fade_out, p.priority,
                              p.body_group)
            scheduler.add(segment, number, number)
        self._pending.append((planned.start, number, Event(
            "sequence-start", planned.start, planned.start, planned.instance, number, location=planned.location)))
        for index, key in enumerate(planned.keys):
            self._pending.append((key.time, number, Event("key", key.time, key.time, planned.instance, number, index,
                                                          key.feedback_ids, location=key.location, hold=key.hold)))
        self._pending.append((planned.end, number, Event(
            "sequence-end", planned.end, planned.end, planned.instance, number, location=planned.location)))
        self._pending.sort(key=lambda p: (p[0], p[1]))

    # -- time -----------------------------------------------------------------------------------------
    def advance(self, t: float) -> dict[str, Pose]:
        """Make the frame at engine time ``t`` (seconds, not before the last): every instance's pose."""
        with self._lock:
            if t < self.time - 1e-12:
                raise ValueError(f"time runs forward: {t} s is before the engine's {self.time} s")
            self.time = t
            poses = {name: instance.scheduler.frame(t) for name, instance in self.instances.items()}
            while self._pending and self._pending[0][0] <= t + 1e-9:
                _, _, event = self._pending.pop(0)
                self._emit(attrs.evolve(event, actual=t))
            return poses

    def step(self, dt: float) -> dict[str, Pose]:
        return self.advance(self.time + dt)

    def pose(self, name: str | None = None) -> Pose:
        """The current pose of an instance (the first one by default)."""
        return (self.instance(name) if name else next(iter(self.instances.values()))).pose

    def busy_until(self) -> float:
        """When the last scheduled sequence ends (the current time if none)."""
        return max([self.time] + [i.scheduler.busy_until() for i in self.instances.values()])

    def bake(self, duration: float | None = None, fps: float | None = None,
             log: EventLog | None = None) -> dict[str, PoseTrack]:
        """Frames at a fixed step from now for ``duration`` seconds (default: until every sequence has
        ended, plus half a second): one track per instance. Deterministic for a given seed."""
        fps = float(fps or self.kernel.config["fps"])
        if fps <= 0:
            raise EmbrError(f"fps must be positive, got {fps}")
        if duration is None:
            duration = self.busy_until() - self.time + SETTLE
        unsubscribe = self.subscribe(log) if log is not None else None
        try:
            start = self.time
            count = max(1, int(round(duration * fps)) + 1)
            times = start + np.arange(count) / fps
            frames: dict[str, list[Pose]] = {name: [] for name in self.instances}
            for t in times:
                for name, pose in self.advance(float(t)).items():
                    frames[name].append(pose)
        finally:
            if unsubscribe:
                unsubscribe()
        return {name: PoseTrack.from_poses(self.instances[name].character, times, poses, name)
                for name, poses in frames.items()}

    # -- feedback -------------------------------------------------------------------------------------
    def subscribe(self, subscriber: Subscriber):
        """Call ``subscriber(event)`` for every event from now on; returns a function that stops it."""
        self._subscribers.append(subscriber)
        return lambda: self._subscribers.remove(subscriber) if subscriber in self._subscribers else None

    def _emit(self, event: Event) -> None:
        for subscriber in list(self._subscribers):
            subscriber(event)
        for name, listener in self._listeners:
            try:
                listener.receive(event)
            except Exception as error:  # a plugin's listener: reported, never fatal
                warnings.warn(f"feedback listener '{name}' failed: {error!r}", stacklevel=2)
