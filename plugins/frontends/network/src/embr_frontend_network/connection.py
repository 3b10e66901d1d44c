"""A connection's state, and what the protocol handlers (:mod:`.tcp`, :mod:`.websocket`) need
of the server that accepted it (:class:`Hub`, which :class:`.server.Server` is)."""

from __future__ import annotations

import asyncio
import json
import logging
import time
from collections.abc import Callable
from typing import Any, Protocol

import attrs

from embr_kernel.engine import Engine
from embr_kernel.engine.feedback import Event

from .poses import BACKLOG
from .runner import Runner
from .session import Session
from .settings import Settings

log = logging.getLogger("embr.serve")
PROTOCOL = 1  # the WebSocket API's version (ws://…/v1)


@attrs.define
class PoseStream:
    """One character's poses for one client: ``index`` in its headers, every 1/``fps`` s."""

    instance: str
    index: int
    fps: float
    root: int
    due: float = 0.0
    frames: int = 0


class Hub(Protocol):
    engine: Engine
    settings: Settings
    runner: Runner
    shutting_down: bool

    def connect(self, proto: str, peer: str) -> Client | None: ...
    def disconnect(self, client: Client) -> None: ...
    def authenticate(self, client: Client, token: object) -> bool: ...
    async def feed(self, client: Client, text: str | None) -> dict[str, Any]: ...
    async def apply(self, client: Client, work: Callable[[], dict[str, Any]]) -> dict[str, Any]: ...
    def state(self) -> dict[str, Any]: ...


class Client:
    """A connection: its session (input), what it listens to, its outbound queue."""

    def __init__(self, server: Hub, number: int, proto: str, peer: str, session: Session | None = None):
        self.server, self.number, self.proto, self.peer = server, number, proto, peer
        self.name = f"{proto}-{number}"
        s = server.settings
        self.session = session or Session(server.engine, self.name, s.limits.line_chars, s.deny_time_reset, s.media_dir)
        self.kinds: set[str] | None = None  # None: every kind
        self.scope = "own"
        self.characters: set[str] | None = None
        self.seq = 0
        self.queue: asyncio.Queue[dict[str, Any] | bytes | None] = asyncio.Queue()
        self.listening = False  # events are queued for it
        self.overflowed = False
        self.poses: dict[str, PoseStream] = {}  # by instance: the pose streams it asked for
        self.pending_poses = 0  # pose frames queued, not sent yet
        self.dropped = 0  # pose frames skipped (latest wins)
        self.authenticated = server.settings.token is None
        limits = server.settings.limits
        self._tokens, self._filled = float(limits.burst), time.monotonic()  # the message rate's bucket
        self.refused = 0  # messages refused in a row for the rate
        self.closing = (1001, "the server is stopping")  # how its connection closes, and why
        self.cancel_on_disconnect = False  # hello's: its sequences stop when it goes

    def wants(self, event: Event, data: dict[str, Any]) -> bool:
        if not self.listening or (self.kinds is not None and data["type"] not in self.kinds):
            return False
        if self.characters is not None and event.character not in self.characters:
            return False
        return self.scope == "all" or event.sequence in self.session.owned

    def put(self, data: dict[str, Any]) -> None:
        """Queue an event (numbered: a gap-free ``seq`` per connection); too many waiting: too slow."""
        if self.overflowed:
            return
        if self.queue.qsize() >= self.server.settings.limits.queued_events:
            self.overflowed = True
            log.warning(json.dumps({"event": "slow_consumer", "client": self.name, "peer": self.peer}))
            self.queue.put_nowait(None)  # the sender closes the connection (4009)
            return
        self.seq += 1
        self.queue.put_nowait({**data, "seq": self.seq})

    def allow(self) -> float | None:
        """Take one message from the rate's bucket (``messages_per_second``, ``burst``): None if
        allowed, else the milliseconds until one would be."""
        limits = self.server.settings.limits
        now = time.monotonic()
        self._tokens = min(float(limits.burst), self._tokens + (now - self._filled) * limits.messages_per_second)
        self._filled = now
        if self._tokens >= 1.0:
            self._tokens -= 1.0
            self.refused = 0
            return None
        self.refused += 1
        return 1000.0 * (1.0 - self._tokens) / limits.messages_per_second

    def put_pose(self, data: bytes) -> None:
        """Queue a pose frame, unless ``BACKLOG`` wait already: then it is skipped and counted."""
        if self.pending_poses >= BACKLOG or self.overflowed:
            self.dropped += 1
            return
        self.pending_poses += 1
        self.queue.put_nowait(data)
