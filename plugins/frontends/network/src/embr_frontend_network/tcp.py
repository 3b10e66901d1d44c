"""The original's TCP protocol (port 5555): EMBRScript as newline-terminated lines, each
top-level element taking effect at its ``END`` — its semantics, not its bugs.

Each connection has its own reader (``--tcp-shared-state``: the original's one reader for all,
outliving connections), so an element may come in many writes and split anywhere, even inside a
UTF-8 character; ``\\r`` is stripped; a line longer than the limit is skipped to its newline and
rejects its element; a last line without a newline is read at the end with a warning; a bad
element is rejected alone. Silent, as the original was, unless ``--tcp-replies``: then one JSON
line per ack and per event. With a token set, the first line must be ``AUTH:<token>``.
"""

from __future__ import annotations

import asyncio
import codecs
import json
import logging

from .connection import Client, Hub

log = logging.getLogger("embr.serve")
READ = 65_536


async def handle(server: Hub, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
    host, port = writer.get_extra_info("peername")[:2]
    peer = f"{host}:{port}"
    client = server.connect("tcp", peer)
    if client is None:
        await _close(writer, {"type": "error", "code": "limit", "message": "the server is full (clients limit)"})
        return
    sender = asyncio.create_task(_send(client, writer)) if server.settings.tcp_replies else None
    client.listening = server.settings.tcp_replies
    decoder = codecs.getincrementaldecoder("utf-8")("replace")
    pending = ""  # text before authentication
    try:
        while True:
            data = await reader.read(READ)
            text = decoder.decode(data, final=not data)
            if not client.authenticated:
                pending += text
                if "\n" not in pending and data and len(pending) < 4096:
                    continue
                line, _, text = pending.partition("\n")
                line = line.rstrip("\r")
                if not (line.startswith("AUTH:") and server.authenticate(client, line[5:])):
                    refused = {"type": "error", "code": "unauthorized", "message": "first line: AUTH:<token>"}
                    await _close(writer, refused)
                    return
            if server.shutting_down:
                _reply(client, writer, {"type": "error", "code": "shutting_down", "message": "the server is stopping"})
            elif text:
                ack = await server.feed(client, text)
                _answer(client, writer, ack)
            if not data:
                if not server.settings.tcp_shared_state:
                    _answer(client, writer, await server.feed(client, None))
                break
    except (ConnectionError, OSError):
        pass  # an ordinary disconnect: its element not ended is never applied
    finally:
        server.disconnect(client)
        if sender is not None:
            client.queue.put_nowait(None)
            await asyncio.gather(sender, return_exceptions=True)
        await _close(writer)


def _answer(client: Client, writer: asyncio.StreamWriter, ack: dict) -> None:
    for x in ack["errors"]:
        log.info(json.dumps({"event": "reject", "client": client.name, "line": x["line"], "message": x["message"]}))
    if client.server.settings.tcp_replies and (ack["accepted"] or ack["errors"] or ack["warnings"]):
        _reply(client, writer, {"type": "ack", **ack})


def _reply(client: Client, writer: asyncio.StreamWriter, data: dict) -> None:
    if client.server.settings.tcp_replies and not writer.is_closing():
        writer.write((json.dumps(data) + "\n").encode())


async def _send(client: Client, writer: asyncio.StreamWriter) -> None:
    while (data := await client.queue.get()) is not None:
        if writer.is_closing():
            return
        writer.write((json.dumps(data) + "\n").encode())
        await writer.drain()


async def _close(writer: asyncio.StreamWriter, last: dict | None = None) -> None:
    try:
        if last is not None:
            writer.write((json.dumps(last) + "\n").encode())
        writer.close()
        await writer.wait_closed()
    except (ConnectionError, OSError):
        pass
