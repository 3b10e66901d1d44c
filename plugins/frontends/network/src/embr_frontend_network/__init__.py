"""EMBR for Python's network front-end: ``embr serve`` lets other programs drive the realizer —
the original's TCP line protocol (5555) and UDP key-pose feedback (5556), and a WebSocket JSON
API with acks and events (5557, ``docs/protocol.md``) — and ``embr send`` sends it scripts.
Safe by default: loopback only, a token needed beyond it, every client's input checked and
answered on its own connection.

Pipeline: a connection (:mod:`.tcp`, :mod:`.websocket`) → its :class:`.session.Session` (the
EMBRScript reader, or the BML realizer) on the runner's job thread (:mod:`.runner`) → the engine;
the engine's events → :mod:`.events` → each client's queue, and UDP.
"""

from __future__ import annotations

import click

import embr_kernel as embr

from .client import Client, EventsLost, ScriptRejected, send_tcp
from .server import Server
from .settings import Limits, Settings

__all__ = ["Client", "EventsLost", "Limits", "ScriptRejected", "Server", "Settings", "send_tcp"]


@embr.hookimpl
def register_commands(cli: click.Group) -> None:
    from .commands import send, serve

    cli.add_command(serve)
    cli.add_command(send)
