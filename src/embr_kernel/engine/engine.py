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
from collections.abc import Callable, Iterable, Mapping, Sequence

import attrs

from embr_kernel.contracts.behaviour import IDLE_INTENSITY
from embr_kernel.contracts.frontend import Frontend, choose_frontend
from embr_kernel.contracts.segment import Segment
from embr_kernel.core import description as d
from embr_kernel.core.audio import Sound
from embr_kernel.core.character import Character
from embr_kernel.core.errors import ScriptError, UnknownNameError, UsageError, shown
from embr_kernel.core.pose import Pose
from embr_kernel.engine import arguments as check
from embr_kernel.engine import speaking
from embr_kernel.engine.autonomy import disabled_behaviours, enable_behaviour, set_parameter, start_behaviours
from embr_kernel.engine.baking import MAX_BAKE_KEY, bake, check_bake
from embr_kernel.engine.factory import plan, prepared
from embr_kernel.engine.feedback import Event, EventLog, Subscriber, deliver
from embr_kernel.engine.pending import MARK_HANDLES, PendingEvents
from embr_kernel.engine.scene import Instance, InstanceSpec, personality, scene_from_config
from embr_kernel.engine.scheduler import Scheduler
from embr_kernel.engine.sounds import Playing
from embr_kernel.output.track import PoseTrack
from embr_kernel.plugin_system.kernel import Kernel

__all__ = ["MAX_BAKE_KEY", "Engine", "Instance"]

#: Feedback kinds that are also named events for the instance's behaviours (with a key's FEEDBACK_IDs).
BEHAVIOUR_EVENTS = ("sequence-start", "sequence-end", "key", "cancelled")


class Engine:
    """The realizer: the scene's instances, the scripts scheduled on them, their frames.

    Threads: every method that reads or changes the schedule, the sounds or the poses holds the
    engine's re-entrant lock, so they are safe to call from several threads: each runs whole before
    another begins (a front-end reads a script's text before taking it); ``pose``, ``instance``,
    ``sounds`` and ``sequences`` only read what a frame or a submit replaces whole. Frames are
    made from one thread (``advance`` refuses a time before the last one, so two clocks cannot
    interleave unnoticed); a bake takes the lock frame by frame, so scripts submitted meanwhile
    join it. Subscribers are called on the thread that made the event, with the lock held: they may
    call the engine, but must not wait on another thread that does. A subscriber that raises is
    reported (a Python warning) and the rest goes on, so a submit is applied whole or not at all.

    Every public method checks its arguments first and raises ``UsageError`` (a wrong type or
    range), ``UnknownNameError`` (a name the scene lacks) or ``ScriptError`` (a script's located
    errors), having changed nothing (:mod:`embr_kernel.core.errors`).
    """

    def __init__(
        self,
        kernel: Kernel | None = None,
        scene: Sequence[InstanceSpec] | None = None,
        seed: int = 0,
        characters: Mapping[str, Character] | None = None,
    ):
        """``scene``: the instances (default: embr.toml's); ``characters``: character objects the
        application loaded itself (e.g. ``load_character("ben.xml", skeleton=…)``), by the name an
        instance's ``character`` gives, used instead of the installed character packages;
        ``seed``: of every behaviour's random numbers (an integer ≥ 0)."""
        scene = check.engine(kernel, scene, seed, characters)
        self.kernel = kernel or Kernel()
        self.kernel.check_options()  # enabled = "no" is refused here as by every command
        self.seed = int(seed)
        self.time = 0.0
        self.offset = 0.0  # engine time of the last TIME_RESET: the script clock's zero
        self.nuclei: dict[int, d.Nucleus] = {}
        self.instances: dict[str, Instance] = {}
        self._names: dict[str, str] = {}
        self._subscribers: list[Subscriber] = []
        self._pending = PendingEvents()
        self._sequences = 0
        self._marks = 0
        self._playing = Playing()
        self._speeches: dict[str, speaking.Spoken] = {}  # by id: what marks name
        self._lock = threading.RLock()
        self._listeners = list(self.kernel.feedback_listeners.implementations().items())
        self._planning: tuple[Mapping, tuple] | None = None  # the actuators and parameters plans use
        policies = self.kernel.blend_policy_for()
        scene = scene if scene is not None else scene_from_config(self.kernel)
        for spec in scene:
            given = (characters or {}).get(spec.character)
            character = given if given is not None else spec.load(self.kernel)
            behaviours, character, notes = start_behaviours(self.kernel, self.seed, spec.name, character)
            scheduler = Scheduler(
                character.rest_pose(),
                behaviours,
                policies,
                character,
                disabled_behaviours(self.kernel, spec, behaviours),
            )
            self.instances[spec.name] = Instance(spec, character, scheduler)
            for name in spec.names:
                self._names[name] = spec.name
            notes = [*character.warnings, *notes]  # the configuration's located warnings, once per instance
            for note in notes:
                self._pending.push(0.0, -1, Event("warning", 0.0, 0.0, spec.name, message=note))

    # -- autonomous behaviours ------------------------------------------------------------------------
    def behaviours(self, instance: str | None = None) -> dict[str, bool]:
        """The behaviours of an instance (the first by default): name → enabled."""
        with self._lock:
            scheduler = self._instance_or_first(instance).scheduler
            return {name: b.enabled for name, b in scheduler.behaviours.items()}

    def enable_behaviour(self, name: str, enabled: bool = True, instance: str | None = None) -> None:
        """Switch a behaviour on or off on one instance (default: every instance that runs it); it
        fades in or out over ``embr_kernel.contracts.behaviour.ENABLE_FADE`` seconds."""
        check.text(name, "behaviour name")
        enabled = check.flag(enabled, "enabled")
        with self._lock:
            targets = [self.instance(instance)] if instance is not None else list(self.instances.values())
            enable_behaviour(targets, name, enabled, instance)

    def sequences(self) -> int:
        """How many sequences have been scheduled so far (the next one gets this number)."""
        return self._sequences

    def stop(self, sequences: Iterable[int], fade: float = 0.3) -> list[int]:
        """Interrupt these sequences (numbers from :meth:`sequences`' count) now: what runs fades out
        over ``fade`` seconds (≥ 0) back to what is underneath, what has not begun is dropped, keys
        not reached report nothing, each gets an ``interrupted`` event; returns those not ended."""
        fade = check.number(fade, "fade", 0.0)
        with self._lock:
            unknown = f"unknown sequence {{}}: the engine has scheduled {self._sequences} (numbered from 0)"
            wanted = set(check.numbered(sequences, "sequences", 0, self._sequences - 1, unknown))
            owner = dict(self._pending.of(wanted))
            live = sorted(owner)
            for instance in self.instances.values():
                instance.scheduler.stop(wanted, self.time, fade)
            self._pending.drop(wanted)
            for number in live:
                self._emit(Event("interrupted", self.time, self.time, owner[number].character, number))
            return live

    def mark(self, at: float, feedback_ids: Iterable[str], instance: str | None = None, location: str = "") -> int:
        """A marker: a ``mark`` event with ``feedback_ids`` (a sequence of strings) on the first
        frame at or after engine time ``at`` (as a key pose's, with no motion: what a front-end
        reports that nothing moves for, such as a BML wait). Returns a handle for :meth:`unmark`."""
        at, feedback_ids = check.number(at, "at"), check.texts(feedback_ids, "feedback_ids")
        check.text(location, "location")
        with self._lock:
            name = self._instance_or_first(instance).name
            self._marks += 1
            handle = MARK_HANDLES + self._marks  # below -1 (the start-up warnings), in the order set
            self._pending.push(at, handle, Event("mark", at, at, name, None, None, feedback_ids, location=location))
            return handle

    def unmark(self, handles: Iterable[int]) -> None:
        """Drop markers not yet reached (handles from :meth:`mark`; ones already reached are ignored)."""
        with self._lock:
            unknown = "{} is not a marker's handle (mark() returns them)"
            self._pending.drop(
                set(check.numbered(handles, "handles", MARK_HANDLES + 1, MARK_HANDLES + self._marks, unknown))
            )

    def set_parameter(self, name: str, value: float, instance: str | None = None) -> None:
        """Set an autonomous parameter (``idleIntensity``, ``breathingFrequency``, …) now, on one
        instance (default: all), as if a script had ramped it there; values are clamped to the
        declared range."""
        check.text(name, "parameter name")
        value = check.number(value, "value")
        with self._lock:
            targets = [self.instance(instance)] if instance is not None else list(self.instances.values())
            set_parameter(self.kernel, targets, name, value)

    def trigger(self, event: str, instance: str | None = None) -> None:
        """Fire a named event for the behaviours of one instance (default: all); event-based
        behaviours start on the next frame."""
        check.text(event, "event")
        with self._lock:
            for target in [self.instance(instance)] if instance is not None else self.instances.values():
                target.scheduler.events.append(event)

    def _instance_or_first(self, name: str | None) -> Instance:
        return self.instance(name) if name is not None else next(iter(self.instances.values()))

    # -- scripts --------------------------------------------------------------------------------------
    def instance(self, name: str) -> Instance:
        """The instance answering to ``name`` (its name or an alias)."""
        check.text(name, "instance name")
        try:
            return self.instances[self._names[name]]
        except KeyError:
            raise UnknownNameError(
                "character", name, self._names, " in this scene (configure instances with [scene.<name>] in embr.toml)"
            ) from None

    def submit(self, text: str, source: str = "<script>", frontend: str | None = None) -> d.Script:
        """Read ``text`` (``source`` names it in locations; ``frontend``: a front-end's name, default
        the one that claims the text) and schedule it from now. Raises :class:`ScriptError` (every
        error, located) and changes nothing if the script has any error or names anything the
        scene's characters or the installed plugins lack."""
        check.text(
            text, "text", hint=" (decode the file's bytes first)" if isinstance(text, (bytes, bytearray)) else ""
        )
        check.text(source, "source (the script's name in locations)")
        if frontend is not None:
            check.text(frontend, "frontend")
        language = self._frontend(text, source, frontend)
        try:
            script = language.parse(text, source)
        except ScriptError as error:
            with self._lock:
                self._reject(error.diagnostics)
            raise
        return self.submit_description(script)

    def submit_description(self, script: d.Script) -> d.Script:
        """Schedule a motion description (from any front-end) from now; as :meth:`submit`."""
        check.script(script)
        with self._lock:
            planned = self.plan(script)
            if planned.errors:
                self._reject(list(planned.errors) + list(script.warnings) + list(planned.warnings))
                raise ScriptError(list(planned.errors) + list(planned.warnings))
            operations = [prepared(operation) for operation in planned.operations]  # may raise: nothing changed
            for warning in [*script.warnings, *planned.warnings]:
                self._emit(
                    Event("warning", self.time, self.time, message=warning.message, location=str(warning.location))
                )
            first = self._sequences
            for operation in operations:
                self._apply(operation)
            speaking.begin_all(self, planned.speeches, operations, first)
            return script

    def plan(self, script: d.Script):
        """What :meth:`submit_description` would schedule now (an ``engine.factory.Plan``: the
        operations, errors, warnings and what each nucleus changed), without scheduling it."""
        check.script(script)

        def character_for(name: str):
            instance = self.instance(name)
            return instance.name, instance.character

        with self._lock:
            if self._planning is None:  # the kernel's plugins are loaded once: read them once
                behaviours = self.kernel.behaviours.implementations().values()
                self._planning = (
                    self.kernel.actuators.implementations(),
                    (IDLE_INTENSITY, *(p for b in behaviours for p in b.parameters)),
                )
            actuators, parameters = self._planning
            script, speeches, problems = speaking.expand(self, script, character_for)
            planned = plan(
                script,
                self.time,
                self.offset,
                character_for,
                actuators,
                parameters,
                self.nuclei,
                lambda name: self.instances[name].scheduler.scripted,
                lambda name: personality(self.kernel, self.instances[name].character, name),
            )
            return speaking.joined(planned, problems, speeches)

    def _frontend(self, text: str, source: str, name: str | None) -> Frontend:
        return choose_frontend(self.kernel.frontends, source, text, name, default="embrscript")

    def _reject(self, diagnostics: Iterable[d.Diagnostic]) -> None:
        self._emit(Event.rejection(diagnostics, self.time))

    def _apply(self, operation: tuple) -> None:
        kind = operation[0]
        if kind == "reset":
            self.offset = operation[1]
            self.nuclei.clear()
            cancelled = [
                (instance.name, n) for instance in self.instances.values() for n in instance.scheduler.cancel()
            ]
            ended = {e.sequence for e in self._pending if e.kind == "sequence-end" and e.sequence is not None}
            self._pending.drop(ended)
            for name, number in cancelled:  # after: what a subscriber schedules on hearing it stays
                self._emit(Event("cancelled", self.time, self.time, name, number))
        elif kind == "nucleus":
            self.nuclei[operation[1].id] = operation[1]
        elif kind == "message":
            self._emit(Event("message", self.time, self.time, message=operation[1], location=operation[2]))
        else:
            self._schedule(operation[1], operation[2])

    def _schedule(self, planned, segments: list[Segment]) -> None:
        number = self._sequences
        self._sequences += 1
        scheduler = self.instances[planned.instance].scheduler
        for segment in segments:
            scheduler.add(segment, number, number)
        self._pending.push_sequence(planned, number)

    # -- time -----------------------------------------------------------------------------------------
    def advance(self, t: float) -> dict[str, Pose]:
        """Make the frame at engine time ``t`` (seconds, finite, not before the last): every instance's pose."""
        t = check.number(t, "t")
        with self._lock:
            if t < self.time - 1e-12:
                raise UsageError(f"time runs forward: {t} s is before the engine's {self.time} s")
            self.time = t
            poses = {name: instance.scheduler.frame(t) for name, instance in self.instances.items()}
            for name, instance in self.instances.items():
                while instance.scheduler.failures:
                    self._emit(Event("warning", t, t, name, message=instance.scheduler.failures.pop(0)))
            for event in self._pending.due(t):
                error = None
                if event.kind == "key" and event.character is not None and event.sequence is not None:
                    error = self.instances[event.character].scheduler.residual(event.sequence, event.scheduled)
                self._emit(attrs.evolve(event, actual=t, error=error))
            return poses

    def step(self, dt: float) -> dict[str, Pose]:
        """Make the frame ``dt`` seconds (≥ 0) after the last."""
        return self.advance(self.time + check.number(dt, "dt", 0.0))

    def pose(self, name: str | None = None) -> Pose:
        """The current pose of an instance (the first one by default)."""
        return self._instance_or_first(name).pose

    def scheduled(self) -> list[Event]:
        """The events still to come (sequence starts and ends, key poses, markers), in time order,
        at their scheduled times: what a caller can plan around, e.g. to sample a key's exact time."""
        with self._lock:
            return self._pending.events()

    def busy_until(self) -> float:
        """When the last scheduled sequence ends, the last marker is due or the last sound falls
        silent (the current time if none)."""
        with self._lock:
            return max(
                [self.time]
                + [i.scheduler.busy_until() for i in self.instances.values()]
                + [e.scheduled for e in self._pending if e.kind == "mark"]
                + [self._playing.end()]
            )

    def sounds(self) -> tuple[Sound, ...]:
        """The sounds still playing or due (:meth:`play`)."""
        return self._playing.at(self.time)

    def play(self, sound: Sound) -> Sound:
        """Play ``sound`` from its start on its instance (default: the first): a ``sound`` event (bakes
        mix them into the tracks); one of the name of one playing replaces it (a ``cut`` stops it)."""
        with self._lock:
            sound = attrs.evolve(check.sound(sound), instance=self._instance_or_first(sound.instance or None).name)
            self._playing.add(sound, self.time)
            self._emit(Event("sound", sound.start, self.time, sound.instance, message=sound.name, sound=sound))
        return sound

    def check_bake(self, duration: float | None = None, since: float | None = None) -> None:
        """Refuse a bake from ``since`` (default now) that could not end in time (:func:`.baking.check_bake`)."""
        check_bake(self, duration, since)

    def bake(
        self, duration: float | None = None, fps: float | None = None, log: EventLog | None = None
    ) -> dict[str, PoseTrack]:
        """Frames from now for ``duration`` seconds (default: until all has ended): a track per
        instance, with its sound (:func:`.baking.bake`). Deterministic for a given seed."""
        return bake(self, duration, fps, log)

    # -- feedback -------------------------------------------------------------------------------------
    def subscribe(self, subscriber: Subscriber) -> Callable[[], None]:
        """Call ``subscriber(event)`` for every event from now on; returns a function that stops it.
        One that raises is reported as a warning and goes on hearing events."""
        if not callable(subscriber):
            raise UsageError(f"a subscriber must be callable (event → None), got {shown(subscriber)}")
        with self._lock:
            self._subscribers.append(subscriber)

        def unsubscribe() -> None:
            with self._lock:
                if subscriber in self._subscribers:
                    self._subscribers.remove(subscriber)

        return unsubscribe

    def _emit(self, event: Event) -> None:
        if event.character in self.instances:  # behaviours hear feedback as named events
            names = [event.kind, *event.feedback_ids] if event.kind in BEHAVIOUR_EVENTS else []
            self.instances[event.character].scheduler.events.extend(names)
        deliver(event, self._subscribers, self._listeners)
