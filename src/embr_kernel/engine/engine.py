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
from collections.abc import Iterable, Mapping, Sequence

import attrs
import numpy as np

from .. import description as d
from ..behaviour import IDLE_INTENSITY, parameter_defaults
from ..character import Character
from ..errors import ConfigError, EmbrError, ScriptError, UnknownNameError, did_you_mean
from ..frontend import choose_frontend
from ..kernel import Kernel
from ..pose import Pose
from ..segment import Segment
from ..track import PoseTrack
from .configured import configured_behaviours
from .expressivity import personality_of
from .factory import plan
from .feedback import Event, EventLog, Subscriber
from .scene import InstanceSpec, scene_from_config
from .scheduler import Scheduler

SETTLE = 0.5  # seconds a bake runs past the last sequence's end
#: Feedback kinds that are also named events for the instance's behaviours (with a key's FEEDBACK_IDs).
BEHAVIOUR_EVENTS = ("sequence-start", "sequence-end", "key", "cancelled")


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
    def __init__(self, kernel: Kernel | None = None, scene: Sequence[InstanceSpec] | None = None, seed: int = 0,
                 characters: Mapping[str, Character] | None = None):
        """``scene``: the instances (default: embr.toml's); ``characters``: character objects the
        application loaded itself (e.g. ``load_character("ben.xml", skeleton=…)``), by the name an
        instance's ``character`` gives, used instead of the installed character packages."""
        self.kernel = kernel or Kernel()
        self.seed = seed
        self.time = 0.0
        self.offset = 0.0  # engine time of the last TIME_RESET: the script clock's zero
        self.nuclei: dict[int, d.Nucleus] = {}
        self.instances: dict[str, Instance] = {}
        self._names: dict[str, str] = {}
        self._subscribers: list[Subscriber] = []
        self._pending: list[tuple[float, int, Event]] = []  # (scheduled, sequence, or < 0: warnings and marks, event)
        self._sequences = 0
        self._marks = 0
        self._lock = threading.RLock()
        self._listeners = list(self.kernel.feedback_listeners.implementations().items())
        policies = self.kernel.blend_policy_for()
        scene = scene if scene is not None else scene_from_config(self.kernel)
        for spec in scene:
            given = (characters or {}).get(spec.character)
            character = given if given is not None else spec.load(self.kernel)
            behaviours, character, notes = self._behaviours(spec.name, character)
            scheduler = Scheduler(character.rest_pose(), behaviours, policies, character,
                                  self._disabled(spec, behaviours))
            self.instances[spec.name] = Instance(spec, character, scheduler)
            for name in spec.names:
                self._names[name] = spec.name
            notes = [*character.warnings, *notes]  # the configuration's located warnings, once per instance
            self._pending += [(0.0, -1, Event("warning", 0.0, 0.0, spec.name, message=note)) for note in notes]

    def _behaviours(self, instance: str, character: Character) -> tuple[dict, Character, list[str]]:
        """The instance's running behaviours by name, its character with every behaviour parameter
        in its pose layout (the character's own initial values win), and what could not be run."""
        def rng_for(name: str) -> np.random.Generator:
            return np.random.default_rng([self.seed, zlib.crc32(instance.encode()), zlib.crc32(name.encode())])

        types = self.kernel.behaviours.implementations()
        defaults = {IDLE_INTENSITY.name: IDLE_INTENSITY.default}
        for behaviour in types.values():
            defaults.update(parameter_defaults(behaviour))
        character = attrs.evolve(character, autonomous_defaults={**defaults, **character.autonomous_defaults})
        running: dict = {}
        notes: list[str] = []
        for name, behaviour in types.items():
            options = self.kernel.options("behaviour", name)
            try:
                running[name] = behaviour.create(character, rng_for(name), options)
            except UnknownNameError:
                continue  # the character lacks what the behaviour moves (e.g. eyelid morphs)
            except Exception as error:  # a plugin's bug: reported, never fatal
                notes.append(f"behaviour '{name}' could not start on {instance}: {error!r}")
        for name, configured in configured_behaviours(character, rng_for).items():
            running[name] = configured  # the character's own definition replaces a plugin's of that name
            notes += configured.notes
        return running, character, notes

    def _disabled(self, spec: InstanceSpec, behaviours: Mapping) -> list[str]:
        instance = spec.name
        scene = self.kernel.config.scene().get(instance, {})
        off = set(scene.get("disabled_behaviours", ()))
        unknown = sorted(off - set(behaviours) - set(self.kernel.behaviours.names()))
        off |= set(spec.disabled_behaviours) & set(behaviours)
        if unknown:
            raise ConfigError(f"[scene.{instance}] disabled_behaviours: unknown behaviour "
                              f"'{unknown[0]}'{did_you_mean(unknown[0], behaviours)}")
        for name in behaviours:
            if name in self.kernel.behaviours and not self.kernel.options("behaviour", name)["enabled"]:
                off.add(name)
        return sorted(off)

    # -- autonomous behaviours ------------------------------------------------------------------------
    def behaviours(self, instance: str | None = None) -> dict[str, bool]:
        """The behaviours of an instance (the first by default): name → enabled."""
        scheduler = self._instance_or_first(instance).scheduler
        return {name: b.enabled for name, b in scheduler.behaviours.items()}

    def enable_behaviour(self, name: str, enabled: bool = True, instance: str | None = None) -> None:
        """Switch a behaviour on or off on one instance (default: every instance that runs it); it
        fades in or out over ``embr_kernel.behaviour.ENABLE_FADE`` seconds."""
        with self._lock:
            targets = [self.instance(instance)] if instance else list(self.instances.values())
            found = [i for i in targets if name in i.scheduler.behaviours]
            if not found:
                known = {n for i in targets for n in i.scheduler.behaviours}
                raise UnknownNameError("behaviour", name, known, " on " + (instance or "any instance"))
            for target in found:
                target.scheduler.behaviours[name].enabled = bool(enabled)

    def sequences(self) -> int:
        """How many sequences have been scheduled so far (the next one gets this number)."""
        return self._sequences

    def stop(self, sequences, fade: float = 0.3) -> list[int]:
        """Interrupt the given sequences now: what runs fades out over ``fade`` seconds back to what
        is underneath, what has not begun is dropped, their key poses not yet reached report
        nothing, and each gets an ``interrupted`` event now. Returns the ones that had not ended."""
        with self._lock:
            wanted = set(sequences)
            live = sorted({n for _, n, e in self._pending if n in wanted})
            owner = {n: e.character for _, n, e in self._pending if n in wanted}
            for instance in self.instances.values():
                instance.scheduler.stop(wanted, self.time, fade)
            self._pending = [p for p in self._pending if p[1] not in wanted]
            for number in live:
                self._emit(Event("interrupted", self.time, self.time, owner.get(number), number))
            return live

    def mark(self, at: float, feedback_ids: tuple[str, ...], instance: str | None = None,
             location: str = "") -> int:
        """A marker: a ``mark`` event with ``feedback_ids`` on the first frame at or after engine time
        ``at`` (as a key pose's, with no motion: what a front-end reports that nothing moves for,
        such as a BML wait). Returns a handle for :meth:`unmark`."""
        with self._lock:
            self._marks += 1
            handle = -(1 << 40) + self._marks  # below -1 (the start-up warnings), in the order set
            name = self._instance_or_first(instance).name
            self._pending.append((float(at), handle, Event("mark", float(at), float(at), name, None, None,
                                                            tuple(feedback_ids), location=location)))
            self._pending.sort(key=lambda p: (p[0], p[1]))
            return handle

    def unmark(self, handles) -> None:
        """Drop markers not yet reached."""
        with self._lock:
            dropped = set(handles)
            self._pending = [p for p in self._pending if p[1] not in dropped]

    def set_parameter(self, name: str, value: float, instance: str | None = None) -> None:
        """Set an autonomous parameter (``idleIntensity``, ``breathingFrequency``, …) now, on one
        instance (default: all), as if a script had ramped it there; values are clamped to the
        declared range."""
        declared = {p.name: p for b in self.kernel.behaviours.implementations().values() for p in b.parameters}
        declared[IDLE_INTENSITY.name] = IDLE_INTENSITY
        with self._lock:
            for target in [self.instance(instance)] if instance else self.instances.values():
                names = target.character.layout.autonomous_names
                if name not in names:
                    raise UnknownNameError("autonomous parameter", name, names, f" on {target.name}")
                clamped = declared[name].clamp(float(value)) if name in declared else float(value)
                index = names.index(name)
                for pose in (target.scheduler.held, target.scheduler.scripted):
                    pose.autonomous[index] = clamped

    def trigger(self, event: str, instance: str | None = None) -> None:
        """Fire a named event for the behaviours of one instance (default: all); event-based
        behaviours start on the next frame."""
        with self._lock:
            for target in [self.instance(instance)] if instance else self.instances.values():
                target.scheduler.events.append(event)

    def _personality(self, instance: str) -> tuple[float, float, float, float]:
        """An instance's default expressivity: ``personality`` of its [scene.<name>] table, else its
        character's ``personality_*`` settings."""
        given = self.kernel.config.scene().get(instance, {}).get("personality")
        if given is not None:
            return tuple(float(v) for v in given)
        return personality_of(self.instances[instance].character)

    def _instance_or_first(self, name: str | None) -> Instance:
        return self.instance(name) if name else next(iter(self.instances.values()))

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
            planned = self.plan(script)
            if planned.errors:
                self._reject(list(planned.errors) + list(script.warnings) + list(planned.warnings))
                raise ScriptError(list(planned.errors) + list(planned.warnings))
            for warning in [*script.warnings, *planned.warnings]:
                self._emit(Event("warning", self.time, self.time, message=warning.message,
                                 location=str(warning.location)))
            for operation in planned.operations:
                self._apply(operation)
            return script

    def plan(self, script: d.Script):
        """What :meth:`submit_description` would schedule now (an ``engine.factory.Plan``: the
        operations, errors, warnings and what each nucleus changed), without scheduling it."""
        def character_for(name: str):
            instance = self.instance(name)
            return instance.name, instance.character

        with self._lock:
            behaviours = self.kernel.behaviours.implementations().values()
            return plan(script, self.time, self.offset, character_for, self.kernel.actuators.implementations(),
                        [IDLE_INTENSITY, *(p for b in behaviours for p in b.parameters)], self.nuclei,
                        lambda name: self.instances[name].scheduler.scripted, self._personality)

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
            cancelled = [(instance.name, n) for instance in self.instances.values() for n in instance.scheduler.cancel()]
            ended = {n for _, n, e in self._pending if e.kind == "sequence-end"}
            self._pending = [p for p in self._pending if p[1] not in ended]
            for name, number in cancelled:  # after: what a subscriber schedules on hearing it stays
                self._emit(Event("cancelled", self.time, self.time, name, number))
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
            for name, instance in self.instances.items():
                while instance.scheduler.failures:
                    self._emit(Event("warning", t, t, name, message=instance.scheduler.failures.pop(0)))
            while self._pending and self._pending[0][0] <= t + 1e-9:
                _, _, event = self._pending.pop(0)
                error = None
                if event.kind == "key":
                    error = self.instances[event.character].scheduler.residual(event.sequence, event.scheduled)
                self._emit(attrs.evolve(event, actual=t, error=error))
            return poses

    def step(self, dt: float) -> dict[str, Pose]:
        return self.advance(self.time + dt)

    def pose(self, name: str | None = None) -> Pose:
        """The current pose of an instance (the first one by default)."""
        return self._instance_or_first(name).pose

    def scheduled(self) -> list[Event]:
        """The events still to come (sequence starts and ends, key poses, markers), in time order,
        at their scheduled times: what a caller can plan around, e.g. to sample a key's exact time."""
        with self._lock:
            return [event for _, _, event in self._pending]

    def busy_until(self) -> float:
        """When the last scheduled sequence ends or the last marker is due (the current time if none)."""
        return max([self.time] + [i.scheduler.busy_until() for i in self.instances.values()] +
                   [t for t, _, e in self._pending if e.kind == "mark"])

    def bake(self, duration: float | None = None, fps: float | None = None,
             log: EventLog | None = None) -> dict[str, PoseTrack]:
        """Frames at a fixed step from now for ``duration`` seconds (default: until every sequence has
        ended, plus half a second — also what a subscriber schedules meanwhile, such as a front-end's
        block that waited for another): one track per instance. Deterministic for a given seed."""
        fps = float(fps or self.kernel.config["fps"])
        if fps <= 0:
            raise EmbrError(f"fps must be positive, got {fps}")
        unsubscribe = self.subscribe(log) if log is not None else None
        start, times = self.time, []
        horizon = self.busy_until()  # the last thing scheduled so far
        frames: dict[str, list[Pose]] = {name: [] for name in self.instances}
        try:
            while True:
                t = start + len(times) / fps
                for name, pose in self.advance(t).items():
                    frames[name].append(pose)
                times.append(t)
                busy = self.busy_until()
                horizon = max(horizon, busy) if busy > t + 1e-9 else horizon
                if t >= (start + duration if duration is not None else horizon + SETTLE) - 0.5 / fps:
                    break
        finally:
            if unsubscribe:
                unsubscribe()
        return {name: PoseTrack.from_poses(self.instances[name].character, np.array(times), poses, name)
                for name, poses in frames.items()}

    # -- feedback -------------------------------------------------------------------------------------
    def subscribe(self, subscriber: Subscriber):
        """Call ``subscriber(event)`` for every event from now on; returns a function that stops it."""
        self._subscribers.append(subscriber)
        return lambda: self._subscribers.remove(subscriber) if subscriber in self._subscribers else None

    def _emit(self, event: Event) -> None:
        if event.character in self.instances:  # behaviours hear feedback as named events
            names = [event.kind, *event.feedback_ids] if event.kind in BEHAVIOUR_EVENTS else []
            self.instances[event.character].scheduler.events.extend(names)
        for subscriber in list(self._subscribers):
            subscriber(event)
        for name, listener in self._listeners:
            try:
                listener.receive(event)
            except Exception as error:  # a plugin's listener: reported, never fatal
                warnings.warn(f"feedback listener '{name}' failed: {error!r}", stacklevel=2)
