"""The engine on its own thread: stepped at a fixed rate on the real-time clock (even when nothing
renders), or held on an offline clock that moves only when asked (``advance``, ``bake``).

Everything that changes the engine — a submitted element, a cancel, a time reset, an offline
advance — is a *job*. On the real-time clock the engine's thread runs the jobs waiting before each
frame, in arrival order, so a job waits at most one frame and two clients' scripts are applied
whole, one after the other, between frames; on the offline clock one job thread runs them. What
is slow and needs no engine (reading a script) is done before, on the *reading* thread
(:meth:`read`), in arrival order too, so a long script stalls no frame.
"""

from __future__ import annotations

import concurrent.futures
import logging
import queue
import threading
import time
from collections.abc import Callable
from typing import TypeVar

from embr_kernel.engine import Engine

T = TypeVar("T")
log = logging.getLogger("embr.serve")


class Runner:
    """``engine`` stepped at ``fps`` on the ``clock`` (``realtime`` or ``offline``)."""

    def __init__(self, engine: Engine, fps: float = 60.0, clock: str = "realtime", on_frame: Callable | None = None):
        """``on_frame(t, poses)``: called on the engine's thread after each frame it makes."""
        if clock not in ("realtime", "offline"):
            raise ValueError(f"clock must be realtime or offline, not {clock!r}")
        self.engine, self.fps, self.clock, self.on_frame = engine, float(fps), clock, on_frame
        self.frames = 0  # made on the real-time clock
        self.made: float | None = None  # the offline clock's last frame
        self.offline = 0.0  # the offline clock's time (a frame is made at each step it passes)
        self._origin, self._steps = 0.0, 0  # its frames: origin + steps × 1/fps
        self._reading = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="embr-read")
        self._jobs = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="embr-jobs")  # offline
        self._waiting: queue.SimpleQueue = queue.SimpleQueue()  # real time: (job, future) for the next frame
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self) -> None:
        if self.clock == "realtime":
            self._thread = threading.Thread(target=self._run, name="embr-engine", daemon=True)
            self._thread.start()

    def read(self, fn: Callable[[], T]) -> concurrent.futures.Future[T]:
        """Run ``fn`` (reading, no engine) on the reading thread, after what was read before it."""
        return self._reading.submit(fn)

    def job(self, fn: Callable[[], T]) -> concurrent.futures.Future[T]:
        """Run ``fn`` on the engine: before the next frame (real time), or on the job thread."""
        if self._thread is None:
            return self._jobs.submit(fn)
        future: concurrent.futures.Future[T] = concurrent.futures.Future()
        if self._stop.is_set():
            future.set_exception(RuntimeError("the engine has stopped"))
            return future
        self._waiting.put((fn, future))
        self._wake.set()
        return future

    def advance(self, seconds: float) -> float:
        """The offline clock moved on by ``seconds``: a frame at each step it passes, counted from
        the current time's own frame (as a bake makes them, so a script streamed and then advanced
        plays as ``embr bake`` of it; advances shorter than a frame add up); on the job thread.
        Returns the clock's time."""
        engine, step = self.engine, 1.0 / self.fps
        if self.made is None or self.made < engine.time - 1e-12:  # a start or a bake: from its own frame
            self._frame(engine.time)
            self.made = self.offline = self._origin = engine.time
            self._steps = 0
        self.offline = max(self.offline, engine.time) + seconds
        while self._origin + (self._steps + 1) * step <= self.offline + 1e-9:
            self._steps += 1
            self.made = self._origin + self._steps * step
            self._frame(self.made)
        return self.offline

    def baked(self) -> None:
        """The offline clock after a bake (whose last frame was the engine's time): counted from there."""
        self.made = self.offline = self._origin = self.engine.time
        self._steps = 0

    def _run(self) -> None:
        origin, step = time.perf_counter() - self.engine.time, 1.0 / self.fps
        while not self._stop.is_set():
            self._run_waiting()
            wait = origin + (self.frames + 1) * step - time.perf_counter()
            if wait > 0:
                self._wake.wait(wait)
                self._wake.clear()
                continue  # a job came (or the frame is due): run what waits, then look again
            now = time.perf_counter() - origin
            if now > (self.frames + 11) * step:  # fell behind (a long job, a slow frame): skip, not catch up
                self.frames = int(now / step) - 1
            self.frames += 1
            try:
                self._frame(max(self.frames * step, self.engine.time))
            except Exception:  # noqa: BLE001 - the clock goes on; the engine reported what failed
                log.exception("a frame failed")
        self._run_waiting()

    def _run_waiting(self) -> None:
        while True:
            try:
                fn, future = self._waiting.get_nowait()
            except queue.Empty:
                return
            if future.set_running_or_notify_cancel():
                try:
                    future.set_result(fn())
                except BaseException as error:  # noqa: BLE001 - handed to whoever waits on it
                    future.set_exception(error)

    def _frame(self, t: float) -> None:
        poses = self.engine.advance(t)
        if self.on_frame is not None:
            self.on_frame(t, poses)

    def stop(self) -> None:
        self._stop.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join(timeout=2)
        self._reading.shutdown(wait=True, cancel_futures=True)
        self._jobs.shutdown(wait=True, cancel_futures=True)
