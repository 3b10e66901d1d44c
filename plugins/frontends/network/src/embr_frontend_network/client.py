"""A Python client of ``embr serve``: :class:`Client` (WebSocket API v1, blocking) and
:func:`send_tcp` (the original's line protocol).

    with Client("ws://127.0.0.1:5557/v1") as embr:
        ack = embr.submit(open("wave.embr").read())
        embr.wait(feedback_id="wave", timeout=5)
"""

from __future__ import annotations

import json
import socket
import time
from collections import deque
from typing import Any

from websockets.sync.client import connect


class ScriptRejected(Exception):
    """A submission with errors (``raise_on_error``): ``ack`` holds them."""

    def __init__(self, ack: dict[str, Any]):
        first = ack["errors"][0]
        super().__init__(f"{first['source']}:{first['line']}:{first['col']}: error: {first['message']}")
        self.ack = ack


class EventsLost(Exception):
    """The server's events skipped a ``seq``: some were lost (a slow consumer)."""


class Client:
    def __init__(self, url: str = "ws://127.0.0.1:5557/v1", token: str | None = None, name: str = "client"):
        from urllib.parse import urlsplit

        from .settings import is_loopback

        headers = {"Authorization": f"Bearer {token}"} if token else None
        local = is_loopback(urlsplit(url).hostname or "")
        self._ws = connect(
            url, additional_headers=headers, max_size=None, open_timeout=10, proxy=None if local else True, legacy=True
        )
        self._ids = 0
        self._events: deque[dict[str, Any]] = deque()
        self._frames: deque[bytes] = deque()  # pose frames, as they came
        self._headers: dict[int, dict[str, Any]] = {}
        self._seq = 0
        self.welcome = self.request("hello", token=token, name=name)

    def __enter__(self) -> Client:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self._ws.close()

    def request(self, op: str, timeout: float = 30.0, **fields) -> dict[str, Any]:
        """Send one request and return its reply (events arriving meanwhile are kept for :meth:`events`)."""
        self._ids += 1
        self._ws.send(json.dumps({"op": op, "id": self._ids, **{k: v for k, v in fields.items() if v is not None}}))
        deadline = time.monotonic() + timeout
        while True:
            message = self._receive(deadline)
            if message.get("id") == self._ids and "seq" not in message:
                return message

    def submit(self, text: str, lang: str = "embrscript", source: str | None = None, raise_on_error: bool = False):
        ack = self.request("submit", text=text, lang=lang, source=source)
        if ack.get("type") == "error":
            raise ValueError(f"{ack['code']}: {ack['message']}")
        if raise_on_error and ack["errors"]:
            raise ScriptRejected(ack)
        return ack

    def events(self, timeout: float = 0.0) -> list[dict[str, Any]]:
        """The events received so far, and those arriving within ``timeout`` seconds."""
        self._read(timeout)
        found = list(self._events)
        self._events.clear()
        return found

    def wait(self, feedback_id: str | None = None, ref: int | None = None, timeout: float = 10.0) -> dict[str, Any]:
        """The first event with this ``feedback_id`` (or the ``sequence_end`` of ``ref``)."""
        deadline = time.monotonic() + timeout
        while True:
            for n, event in enumerate(self._events):
                if (feedback_id is not None and feedback_id in event.get("feedback_ids", ())) or (
                    ref is not None and event.get("ref") == ref and event["type"] == "sequence_end"
                ):
                    del self._events[n]
                    return event
            self._receive(deadline)

    def subscribe_poses(self, character: str | None = None, fps: float | None = None) -> dict[str, Any]:
        """Ask for a character's pose stream; returns its ``pose_header``."""
        made = self.request("subscribe", poses={k: v for k, v in (("character", character), ("fps", fps)) if v})
        if made.get("type") != "pose_header":
            raise ValueError(f"{made.get('code')}: {made.get('message')}")
        self._headers[made["index"]] = made
        return made

    def poses(self, timeout: float = 0.0) -> list[dict[str, Any]]:
        """The pose frames received so far (and within ``timeout`` s), decoded: ``character``,
        ``frame``, ``time``, ``rotation`` (J, 4), ``root``, ``morph``, ``shader`` (float32)."""
        from .poses import HEAD, decode

        self._read(timeout)
        found = []
        while self._frames:
            data = self._frames.popleft()
            index = HEAD.unpack_from(data)[2]
            frame = decode(data, self._headers[index])
            found.append({"character": self._headers[index]["character"], **frame})
        return found

    def state(self) -> dict[str, Any]:
        return self.request("state")

    def cancel(self, ref: int | str = "all") -> dict[str, Any]:
        return self.request("cancel", ref=ref)

    def advance(self, ms: float) -> dict[str, Any]:
        return self.request("advance", ms=ms)

    def bake(self, until_ms: float | None = None, fps: float | None = None, name: str | None = None):
        return self.request("bake", until_ms=until_ms, fps=fps, name=name, timeout=300.0)

    def _read(self, timeout: float) -> None:
        """Keep what arrives within ``timeout`` seconds (events and pose frames)."""
        deadline = time.monotonic() + timeout
        while True:
            try:
                self._receive(deadline)
            except TimeoutError:
                return

    def _receive(self, deadline: float) -> dict[str, Any]:
        left = deadline - time.monotonic()
        if left <= 0:
            raise TimeoutError("no answer from the server in time")
        data = self._ws.recv(timeout=left)
        if isinstance(data, bytes):
            self._frames.append(data)
            return {"type": "pose_frame"}
        message = json.loads(data)
        if "seq" in message:
            if message["seq"] != self._seq + 1:
                raise EventsLost(f"event {self._seq + 1} … {message['seq'] - 1} never came")
            self._seq = message["seq"]
            self._events.append(message)
        return message


def send_tcp(text: str, host: str = "127.0.0.1", port: int = 5555, token: str | None = None) -> None:
    """Send EMBRScript over the original's TCP protocol (silent: nothing comes back)."""
    with socket.create_connection((host, port), timeout=10) as connection:
        if token:
            connection.sendall(f"AUTH:{token}\n".encode())
        connection.sendall(text.encode())
        connection.shutdown(socket.SHUT_WR)
        while connection.recv(65536):
            pass
