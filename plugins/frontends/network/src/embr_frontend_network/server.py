"""``embr serve``: one asyncio loop owns every socket — the original's TCP line protocol, UDP
key-pose feedback, the WebSocket JSON API — while the engine runs on its own thread
(:mod:`.runner`).

Input is parsed and applied on the runner's job thread, in arrival order, between frames; a
connection waits for its own input to be applied before it reads more (so a client that sends
faster than the engine takes it is not buffered without bound). Feedback comes from the engine's
thread through ``call_soon_threadsafe`` into each client's bounded queue. Nothing one client sends
can stop the server: every request is checked, every failure answered on that connection only.
"""

from __future__ import annotations

import asyncio
import hmac
import json
import logging
import time
from collections.abc import Callable
from typing import Any

from embr_kernel.core.errors import EmbrError
from embr_kernel.engine import Engine
from embr_kernel.engine.feedback import Event

from . import tcp, websocket
from .connection import Client
from .events import as_json, datagrams
from .poses import frame as poses_frame
from .recording import Recorder
from .runner import Runner
from .session import Session
from .settings import Settings

log = logging.getLogger("embr.serve")


class Server:
    """The listeners around one engine."""

    def __init__(self, engine: Engine, settings: Settings, say: Callable[[str], None] = print):
        settings.check()
        self.engine, self.settings, self.say = engine, settings, say
        self.runner = Runner(engine, settings.fps, settings.clock, self._frame)
        self.recorder = Recorder(engine, settings.record) if settings.record else None
        self.clients: dict[int, Client] = {}
        self._numbers = 0
        self._loop: asyncio.AbstractEventLoop | None = None
        self._servers: list = []
        self._udp: asyncio.DatagramTransport | None = None
        self._unsubscribe: Callable[[], None] | None = None
        self._shared: Session | None = None  # --tcp-shared-state: the original's one parser
        self._failures: dict[str, list[float]] = {}  # peer → failed authentications (times)
        self.shutting_down = False
        self.addresses: dict[str, tuple[str, int]] = {}

    # -- life ---------------------------------------------------------------------------------------
    async def start(self) -> None:
        self._loop = asyncio.get_running_loop()
        self._unsubscribe = self.engine.subscribe(self._heard)
        s = self.settings
        if s.ws_port is not None:
            server = await websocket.listen(self, s.host, s.ws_port)
            self._servers.append(server)
            self.addresses["ws"] = server.sockets[0].getsockname()[:2]
            self.say(f"embr serve: WebSocket API on ws://{_shown(self.addresses['ws'])}/v1")
        if s.tcp_port is not None:
            server = await asyncio.start_server(lambda r, w: tcp.handle(self, r, w), s.tcp_host, s.tcp_port)
            self._servers.append(server)
            self.addresses["tcp"] = server.sockets[0].getsockname()[:2]
            self.say(f"embr serve: EMBRScript lines on tcp://{_shown(self.addresses['tcp'])} (the original's 5555)")
        if s.udp_feedback is not None:
            self._udp, _ = await self._loop.create_datagram_endpoint(
                asyncio.DatagramProtocol, remote_addr=s.udp_feedback
            )
            self.say(f"embr serve: key-pose feedback to udp://{_shown(s.udp_feedback)} (the original's 5556)")
        self.runner.start()

    async def stop(self, drain: float | None = None) -> None:
        """Stop listening, tell every client ``bye``, let what is scheduled play out for up to
        ``drain`` seconds (default ``--drain-timeout``) with its events, then close."""
        self.shutting_down = True
        for server in self._servers:  # no new connections; the open ones stay for the drain
            if isinstance(server, asyncio.Server):
                server.close()
            else:
                server.close(close_connections=False)
        drain = self.settings.drain_timeout if drain is None else drain
        for client in list(self.clients.values()):
            client.queue.put_nowait({"type": "bye", "reason": "shutdown", "drain_ms": round(drain * 1000)})
        if self.settings.clock == "realtime":
            deadline = time.monotonic() + drain
            while time.monotonic() < deadline and self.engine.busy_until() > self.engine.time:
                await asyncio.sleep(0.02)
        await asyncio.sleep(0.05)  # the last events reach the queues
        for client in list(self.clients.values()):
            client.queue.put_nowait(None)
        for server in self._servers:
            await server.wait_closed()
        self.runner.stop()
        if self.recorder is not None:  # on this thread: rendering needs the command's context
            try:
                written = self.recorder.write()
            except (EmbrError, OSError) as error:
                log.error(json.dumps({"event": "record_failed", "message": str(error)}))
            else:
                if written is not None:
                    self.say(f"embr serve: recorded {written}")
            self.recorder = None
        if self._unsubscribe is not None:
            self._unsubscribe()
        if self._udp is not None:
            self._udp.close()

    # -- clients ------------------------------------------------------------------------------------
    def connect(self, proto: str, peer: str) -> Client | None:
        """A new client, or None where the server is full (``clients`` limit)."""
        if len(self.clients) >= self.settings.limits.clients:
            log.warning(json.dumps({"event": "limit", "limit": "clients", "proto": proto, "peer": peer}))
            return None
        self._numbers += 1
        shared = proto == "tcp" and self.settings.tcp_shared_state
        if shared and self._shared is None:
            s = self.settings
            self._shared = Session(self.engine, "tcp", s.limits.line_chars, s.deny_time_reset, s.media_dir)
        client = Client(self, self._numbers, proto, peer, self._shared if shared else None)
        self.clients[client.number] = client
        log.info(json.dumps({"event": "connect", "client": client.name, "proto": proto, "peer": peer}))
        return client

    def disconnect(self, client: Client) -> None:
        self.clients.pop(client.number, None)
        log.info(json.dumps({"event": "disconnect", "client": client.name, "peer": client.peer}))

    def authenticate(self, client: Client, token: object) -> bool:
        """Whether ``token`` is the server's (compared in constant time); ten failures a minute
        from one address lock it out for 60 s."""
        if self.settings.token is None:
            client.authenticated = True
            return True
        now = time.monotonic()
        failures = [t for t in self._failures.get(client.peer, []) if now - t < 60.0]
        given = token if isinstance(token, str) else ""
        good = len(failures) < 10 and hmac.compare_digest(given.encode(), self.settings.token.encode())
        if not good:
            failures.append(now)
            log.warning(json.dumps({"event": "auth_fail", "client": client.name, "peer": client.peer}))
        self._failures[client.peer] = failures
        client.authenticated = good
        return good

    async def feed(self, client: Client, text: str | None) -> dict[str, Any]:
        """A client's EMBRScript (None: the end of its input): read on the reading thread, then
        scheduled before the next frame; its ack."""
        session = client.session
        read = await asyncio.wrap_future(self.runner.read(lambda: session.read(text)))
        return await self.apply(client, lambda: session.take(read))

    async def apply(self, client: Client, work: Callable[[], dict[str, Any]]) -> dict[str, Any]:
        """Run ``work`` on the engine (:meth:`Runner.job`) and wait for its ack."""
        started = time.perf_counter()
        ack = await asyncio.wrap_future(self.runner.job(work))
        log.info(
            json.dumps(
                {
                    "event": "ack" if not ack.get("errors") else "reject",
                    "client": client.name,
                    "accepted": len(ack.get("accepted", ())),
                    "errors": len(ack.get("errors", ())),
                    "latency_ms": round(1000 * (time.perf_counter() - started), 2),
                }
            )
        )
        return ack

    def state(self) -> dict[str, Any]:
        """Engine time, and per character its active and pending sequences with their owners."""
        owners = {n: c.name for c in self.clients.values() for n in c.session.owned}
        characters: dict[str, dict[str, list]] = {name: {"active": [], "pending": []} for name in self.engine.instances}
        started = set()
        for event in self.engine.scheduled():
            if event.sequence is None or event.character not in characters:
                continue
            entry = {"ref": event.sequence, "owner": owners.get(event.sequence)}
            if event.kind == "sequence-start":
                started.add(event.sequence)
                characters[event.character]["pending"].append(entry | {"start_ms": round(event.scheduled * 1000, 3)})
            elif event.kind == "sequence-end" and event.sequence not in started:
                characters[event.character]["active"].append(entry | {"end_ms": round(event.scheduled * 1000, 3)})
        return {
            "type": "state",
            "time_ms": round(self.engine.time * 1000, 3),
            "clock": self.settings.clock,
            "characters": characters,
            "clients": [
                {"name": c.name, "proto": c.proto, "queued": c.queue.qsize(), "dropped_pose_frames": c.dropped}
                for c in self.clients.values()
            ],
        }

    # -- feedback -----------------------------------------------------------------------------------
    def _heard(self, event: Event) -> None:
        """On the engine's thread, its lock held: hand the event to the loop, never wait."""
        if self._loop is not None and not self._loop.is_closed():
            offset = self.engine.offset
            try:
                self._loop.call_soon_threadsafe(self._fan_out, event, offset)
            except RuntimeError:  # the loop closed meanwhile
                pass

    def _frame(self, t: float, poses) -> None:
        """On the engine's thread: the recording and each pose stream due at ``t`` get the frame."""
        if self.recorder is not None:
            self.recorder.frame(t, poses)
        if self._loop is None or self._loop.is_closed():
            return
        for client in list(self.clients.values()):
            for stream in list(client.poses.values()):
                if t + 1e-9 >= stream.due and stream.instance in poses:
                    data = poses_frame(stream.index, stream.frames, t, poses[stream.instance], stream.root)
                    stream.frames += 1
                    stream.due = max(stream.due + 1.0 / stream.fps, t)
                    try:
                        self._loop.call_soon_threadsafe(client.put_pose, data)
                    except RuntimeError:
                        return

    def _fan_out(self, event: Event, offset: float) -> None:
        data = as_json(event)
        ended = data["type"] == "sequence_end"
        for client in list(self.clients.values()):
            if ended:
                client.session.active.discard(event.sequence)
            if client.wants(event, data):
                client.put(data)
        if self._udp is not None:
            for datagram in datagrams(event, offset):
                self._udp.sendto(datagram)


def _shown(address) -> str:
    host, port = address[:2]
    return f"[{host}]:{port}" if ":" in host else f"{host}:{port}"


class Background:
    """A server on a thread and event loop of its own, for an application that embeds it (and for
    tests): ``with Background(engine, settings) as server: …`` — ``server.addresses`` says where
    it listens; leaving the block stops it (``drain`` seconds for what is scheduled)."""

    def __init__(self, engine: Engine, settings: Settings, drain: float = 0.0, say: Callable[[str], None] = log.info):
        import threading

        self.server = Server(engine, settings, say)
        self.drain = drain
        self._loop = asyncio.new_event_loop()
        self._ready = threading.Event()
        self._failed: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="embr-serve", daemon=True)

    def __enter__(self) -> Server:
        self._thread.start()
        self._ready.wait(30)
        if self._failed is not None:
            raise self._failed
        return self.server

    def __exit__(self, *exc) -> None:
        asyncio.run_coroutine_threadsafe(self.server.stop(self.drain), self._loop).result(timeout=30)
        self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join(timeout=10)

    def _run(self) -> None:
        asyncio.set_event_loop(self._loop)
        try:
            self._loop.run_until_complete(self.server.start())
        except BaseException as error:  # noqa: BLE001 - handed to the thread that entered
            self._failed = error
            self._ready.set()
            return
        self._ready.set()
        self._loop.run_forever()
        self._loop.close()
