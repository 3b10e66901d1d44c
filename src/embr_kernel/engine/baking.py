"""Offline bakes: frames at a fixed step until what is scheduled has ended (within the configured
horizon) or for a given duration, as one pose track per instance; :meth:`Engine.bake` and
:meth:`Engine.check_bake` are these."""

from __future__ import annotations

from embr_kernel.core import description as d
from embr_kernel.core.errors import ScriptError, UsageError, shown
from embr_kernel.core.pose import Pose
from embr_kernel.engine.arguments import location, number
from embr_kernel.engine.feedback import EventLog
from embr_kernel.output.soundtrack import with_soundtrack
from embr_kernel.output.track import PoseTrack
from embr_kernel.plugin_system.config_keys import MAX_SECONDS

SETTLE = 0.5  # seconds a bake runs past the last sequence's end
#: The configuration key bounding a bake without a duration (seconds from its start; default 3,600).
MAX_BAKE_KEY = "engine.max_bake_seconds"


def check_bake(engine, duration: float | None = None, since: float | None = None) -> None:
    """Refuse a bake from engine time ``since`` (default now) that could not end in bounded time.
    With a ``duration`` (seconds), that it is a number from 0 to ``config_keys.MAX_SECONDS``
    (:class:`UsageError`); without one — a bake until what is scheduled has ended — that this
    ends within ``[engine] max_bake_seconds`` of ``since``: else a :class:`ScriptError` located
    at the key pose, sequence or marker that lies furthest, suggesting a duration. Bakes call
    it before their first frame, and again whenever what they wait for grows."""
    if duration is not None:
        number(duration, "duration", 0.0, MAX_SECONDS)
        return
    with engine._lock:
        since = engine.time if since is None else number(since, "since")
        limit = float(engine.kernel.config[MAX_BAKE_KEY])
        end = engine.busy_until()
        if end - since <= limit:
            return
        where, what, at = _furthest(engine, since + limit, end)
        raise ScriptError(
            [
                d.Diagnostic(
                    "error",
                    where,
                    (
                        f"{what} {at - since:.6g} s after the bake's start, past [engine] max_bake_seconds = {limit:g} "
                        f"({engine.kernel.config.source(MAX_BAKE_KEY)}): bake a part of it with a duration "
                        f"(embr bake --duration SECONDS) or raise the limit"
                    ),
                )
            ]
        )


def _furthest(engine, horizon: float, end: float) -> tuple[d.Location, str, float]:
    """What keeps the engine busy past ``horizon``: the pending item that lies furthest (for a
    sequence, its start or the key pose whose hold reaches furthest, where beyond), what it is
    and its time."""
    items = [e for e in engine.scheduled() if e.kind in ("mark", "sequence-start", "key", "sequence-end")]
    last = max(items, key=lambda e: e.scheduled + e.hold, default=None)
    if last is None or last.scheduled + last.hold <= horizon:  # a sequence stopped with a long fade
        return d.Location("<engine>", 0), "an interrupted sequence fades out until", end
    if last.kind == "mark":
        return location(last.location), "this marker is due", last.scheduled
    own = [e for e in items if e.sequence == last.sequence]
    start = next((e for e in own if e.kind == "sequence-start"), None)
    if start is not None and start.scheduled > horizon:
        return location(start.location), "this sequence starts", start.scheduled
    key = max((e for e in own if e.kind == "key"), key=lambda e: e.scheduled + e.hold, default=None)
    if key is not None and key.scheduled + key.hold > horizon:
        what = "this key pose is held until" if key.hold else "this key pose is reached"
        return location(key.location), what, key.scheduled + key.hold
    return location(last.location), "this sequence ends", last.scheduled


def bake(
    engine, duration: float | None = None, fps: float | None = None, log: EventLog | None = None
) -> dict[str, PoseTrack]:
    """Frames at a fixed step from now for ``duration`` seconds (default: until every sequence has
    ended, plus half a second — also what a subscriber schedules meanwhile, such as a front-end's
    block that waited for another — refused by :func:`check_bake` beyond ``[engine]
    max_bake_seconds``): one track per instance, with what it said (:meth:`Engine.play`) as its
    audio. Deterministic for a given seed."""
    fps = float(engine.kernel.config["fps"]) if fps is None else number(fps, "fps")
    if fps <= 0:
        raise UsageError(f"fps must be positive, got {fps:g}")
    if log is not None and not callable(log):
        raise UsageError(f"log must be an EventLog (or a subscriber), got {shown(log)}")
    engine.check_bake(duration)  # without one: what is scheduled ends within the horizon
    start, times = engine.time, list[float]()
    heard = log if log is not None else EventLog()  # its sound events: the tracks' audio
    sounds = list(engine.sounds())  # ... and those playing already
    unsubscribe = engine.subscribe(heard)
    horizon = engine.busy_until()  # the last thing scheduled so far
    frames: dict[str, list[Pose]] = {name: [] for name in engine.instances}
    try:
        while True:
            t = start + len(times) / fps
            for name, pose in engine.advance(t).items():
                frames[name].append(pose)
            times.append(t)
            if duration is None:
                busy = engine.busy_until()
                if busy > t + 1e-9 and busy > horizon:
                    horizon = busy
                    engine.check_bake(None, start)  # what a subscriber scheduled meanwhile
            if t >= (start + duration if duration is not None else horizon + SETTLE) - 0.5 / fps:
                break
    finally:
        unsubscribe()
    sounds += [e.sound for e in heard.events if e.sound is not None]
    return {
        name: with_soundtrack(PoseTrack.from_poses(engine.instances[name].character, times, poses, name), sounds, fps)
        for name, poses in frames.items()
    }
