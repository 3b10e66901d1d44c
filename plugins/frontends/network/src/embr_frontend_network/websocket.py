"""The WebSocket JSON API v1 (``ws://127.0.0.1:5557/v1``, ``docs/protocol.md``): one JSON object
per text frame; requests carry ``op`` and an ``id`` echoed in the reply; replies and events carry
``type``. A malformed request gets an ``error`` with a code and the connection stays open.

Browsers are kept from driving a local realizer by the ``Origin`` allowlist (clients that send
none, and the server's own origin) and the ``Host`` check; a token comes as ``Authorization:
Bearer`` or in ``hello`` within ``hello_seconds``.
"""

from __future__ import annotations

import asyncio
import hmac
import json
import logging
import math
from http import HTTPStatus
from typing import Any

from websockets.asyncio.server import ServerConnection, serve
from websockets.datastructures import Headers
from websockets.exceptions import ConnectionClosed
from websockets.http11 import Response

from . import media
from .connection import PROTOCOL, Client, Hub, PoseStream
from .session import LANGUAGES, bml_installed

log = logging.getLogger("embr.serve")
ABUSE = 1_000  # messages refused in a row for the rate, then the connection closes (4008)
OPS = ("hello", "submit", "cancel", "time_reset", "state", "subscribe", "unsubscribe", "ping", "advance", "bake")


async def listen(server: Hub, host: str, port: int):
    def check(connection: ServerConnection, request):
        """Refuse before the handshake: another path, a foreign Host or Origin, a bad bearer token;
        or answer a plain GET of an avatar (:mod:`.media`)."""
        path = request.path.split("?")[0]
        if path != "/v1" and not path.startswith(media.PREFIX):
            return connection.respond(HTTPStatus.NOT_FOUND, "not found: the API is at /v1\n")
        given = request.headers.get("Host", "")
        name = given.rsplit(":", 1)[0].strip("[]") if given else ""
        if name and name not in ("127.0.0.1", "localhost", "::1", server.settings.host):
            return connection.respond(HTTPStatus.FORBIDDEN, "forbidden: unknown Host\n")
        origin = request.headers.get("Origin")
        if origin is not None and origin not in _own_origins(server, port):
            return connection.respond(HTTPStatus.FORBIDDEN, "forbidden: this origin may not drive the realizer\n")
        bearer = request.headers.get("Authorization", "")
        if bearer and server.settings.token is not None:
            good = bearer.startswith("Bearer ") and hmac.compare_digest(
                bearer[7:].encode(), server.settings.token.encode()
            )
            if not good:
                return connection.respond(HTTPStatus.UNAUTHORIZED, "unauthorized\n")
        if path.startswith(media.PREFIX):
            return _avatar(server, connection, path[len(media.PREFIX) :], bool(bearer))
        return None

    return await serve(
        lambda connection: _handle(server, connection),
        host,
        port,
        process_request=check,
        max_size=server.settings.limits.message_bytes,
        max_queue=16,
        ping_interval=20,
        open_timeout=10,
        server_header=None,
    )


def _avatar(server: Hub, connection: ServerConnection, name: str, authorised: bool):
    """``GET /v1/avatar/INSTANCE.glb``: the instance's glTF (with a token set: the bearer's only)."""
    if server.settings.token is not None and not authorised:
        return connection.respond(HTTPStatus.UNAUTHORIZED, "unauthorized: Authorization: Bearer <token>\n")
    instance = server.engine.instances.get(name.removesuffix(".glb"))
    found = media.avatar_path(instance.character) if instance is not None and name.endswith(".glb") else None
    if found is None:
        return connection.respond(HTTPStatus.NOT_FOUND, "no such avatar\n")
    body = media.avatar_bytes(found)
    headers = Headers({"Content-Type": "model/gltf-binary", "Content-Length": str(len(body))})
    return Response(200, "OK", headers, body)


def _own_origins(server: Hub, port: int) -> set[str]:
    hosts = {"127.0.0.1", "localhost", server.settings.host}
    return {f"http://{h}:{port}" for h in hosts} | {f"https://{h}:{port}" for h in hosts}


async def _handle(server: Hub, connection: ServerConnection) -> None:
    host, port = connection.remote_address[:2]
    peer = f"{host}:{port}"
    client = server.connect("ws", peer)
    if client is None:
        await connection.close(1013, "the server is full")
        return
    bearer = connection.request.headers.get("Authorization", "") if connection.request else ""
    if bearer:
        client.authenticated = True  # checked before the handshake
    sender = asyncio.create_task(_send(client, connection))
    try:
        if not client.authenticated:
            try:
                first = await asyncio.wait_for(connection.recv(), server.settings.limits.hello_seconds)
            except TimeoutError:
                first = None
            if first is None or not await _request(server, client, connection, first, before_hello=True):
                client.closing = (4001, "authenticate with hello {token} first" if first is None else "bad token")
                return  # the sender says why, then closes
        client.listening = True
        async for message in connection:
            await _request(server, client, connection, message)
    except ConnectionClosed:
        pass  # an ordinary disconnect
    finally:
        server.disconnect(client)
        client.queue.put_nowait(None)
        await asyncio.gather(sender, return_exceptions=True)
        if client.cancel_on_disconnect and client.session.active and not server.shutting_down:
            refs = sorted(client.session.active)
            await asyncio.gather(asyncio.wrap_future(server.runner.job(lambda: server.engine.stop(refs))))


async def _send(client: Client, connection: ServerConnection) -> None:
    try:
        while (data := await client.queue.get()) is not None:
            if isinstance(data, bytes):  # a pose frame
                client.pending_poses -= 1
                await connection.send(data)
            else:
                await connection.send(json.dumps(data))
        if client.overflowed:
            await connection.close(4009, "too slow: more than queued_events events waiting")
        else:
            await connection.close(*client.closing)
    except ConnectionClosed:
        pass


async def _request(server: Hub, client: Client, connection, message, before_hello: bool = False) -> bool:
    """Answer one message; False only for a ``hello`` whose token is wrong (before one was accepted)."""

    def error(code: str, text: str, id_=None, **more) -> dict[str, Any]:
        return {"type": "error", "id": id_, "code": code, "message": text, **more}

    wait = client.allow()
    if wait is not None:
        client.queue.put_nowait(
            error("rate_limited", "more messages than messages_per_second allows", retry_after_ms=round(wait, 1))
        )
        if client.refused > ABUSE:
            client.closing = (4008, "sustained abuse of the message rate")
            client.queue.put_nowait(None)
        return not before_hello
    if isinstance(message, bytes):
        client.queue.put_nowait(error("bad_request", "binary frames are not requests: send JSON text"))
        return not before_hello
    try:
        request = json.loads(message, parse_constant=_no_constant)
    except (ValueError, RecursionError) as problem:  # RecursionError: '[' × 100,000
        client.queue.put_nowait(error("bad_json", f"not JSON: {str(problem)[:200]}"))
        return not before_hello
    if not isinstance(request, dict) or not isinstance(request.get("op"), str):
        client.queue.put_nowait(error("bad_request", "a request is a JSON object with a string 'op'"))
        return not before_hello
    op, id_ = request["op"], request.get("id")
    if not isinstance(id_, (str, int, type(None))) or isinstance(id_, bool):
        id_ = None
    if before_hello and op != "hello":
        client.queue.put_nowait(error("unauthorized", "authenticate with hello {token} first", id_))
        return False
    if op not in OPS:
        client.queue.put_nowait(error("unknown_op", f"unknown op {op[:50]!r}; ops: {', '.join(OPS)}", id_))
        return True
    try:
        reply = await _OPS[op](server, client, request)
    except _Refused as refused:
        reply = error(refused.code, refused.text, id_)
    if op == "hello" and reply.get("type") == "error":
        client.queue.put_nowait(reply)
        return False
    client.queue.put_nowait({**reply, "id": id_})
    return True


class _Refused(Exception):
    def __init__(self, code: str, text: str):
        super().__init__(text)
        self.code, self.text = code, text


def _no_constant(name: str):
    raise ValueError(f"{name} is not JSON")


def _field(request: dict, name: str, kind, default=None, required: bool = False):
    value = request.get(name, default)
    if value is None and required:
        raise _Refused("bad_request", f"{request['op']} needs '{name}'")
    if value is not None and (not isinstance(value, kind) or isinstance(value, bool) and kind is not bool):
        raise _Refused("bad_request", f"'{name}' must be {getattr(kind, '__name__', kind)}")
    return value


def _number(request: dict, name: str, low: float, high: float, default: float | None = None) -> float:
    value = _field(request, name, (int, float), default, required=default is None)
    try:
        value = float(value)
    except (OverflowError, ValueError):
        raise _Refused("bad_request", f"'{name}' is not a number") from None
    if not math.isfinite(value) or not low <= value <= high:
        raise _Refused("bad_request", f"'{name}' must be {low:g} … {high:g}, got {value:g}")
    return value


async def _hello(server: Hub, client: Client, request: dict) -> dict[str, Any]:
    if not client.authenticated and not server.authenticate(client, request.get("token")):
        raise _Refused("unauthorized", "bad or missing token")
    name = _field(request, "name", str, "")
    client.cancel_on_disconnect = bool(_field(request, "cancel_on_disconnect", bool, False))
    if name:
        client.name = f"{name[:40]}-{client.number}"
    from importlib.metadata import version

    return {
        "type": "welcome",
        "protocol": PROTOCOL,
        "version": version("embr-kernel"),
        "clock": server.settings.clock,
        "time_ms": round(server.engine.time * 1000, 3),
        "characters": sorted(server.engine.instances),
        "languages": _languages(),
        "limits": {
            "message_bytes": server.settings.limits.message_bytes,
            "line_chars": server.settings.limits.line_chars,
            "queued_events": server.settings.limits.queued_events,
        },
    }


def _languages() -> list[str]:
    return [lang for lang in LANGUAGES if lang != "bml" or bml_installed()]


async def _submit(server: Hub, client: Client, request: dict) -> dict[str, Any]:
    if server.shutting_down:
        raise _Refused("shutting_down", "the server is stopping: no new scripts")
    text = _field(request, "text", str, required=True)
    pending = len(client.session.active)
    if pending >= server.settings.limits.pending_elements:
        limit = server.settings.limits.pending_elements
        raise _Refused("limit", f"{pending} of this client's sequences have not ended (pending_elements: {limit})")
    lang = _field(request, "lang", str, "embrscript")
    if lang not in _languages():
        raise _Refused("unknown_language", f"unknown language {lang[:40]!r}; installed: {', '.join(_languages())}")
    if lang == "bml":
        ack = await server.apply(client, lambda: client.session.submit_bml(text))
    else:
        ack = await server.feed(client, text)
    return {"type": "ack", **ack}


async def _cancel(server: Hub, client: Client, request: dict) -> dict[str, Any]:
    ref = request.get("ref")
    if ref == "all":
        wanted = set(client.session.owned)
    elif isinstance(ref, int) and not isinstance(ref, bool):
        if ref not in client.session.owned:
            raise _Refused("bad_request", f"sequence {ref} is not one this client submitted")
        wanted = {ref}
    else:
        raise _Refused("bad_request", "cancel needs 'ref': a sequence number from an ack, or \"all\"")
    live = await asyncio.wrap_future(server.runner.job(lambda: server.engine.stop(sorted(wanted))))
    return {"type": "cancelled", "refs": live}


async def _time_reset(server: Hub, client: Client, request: dict) -> dict[str, Any]:
    if server.settings.deny_time_reset:
        raise _Refused("bad_request", "TIME_RESET is refused by this server (--deny-time-reset)")
    ack = await server.apply(client, lambda: _reset(server))
    return {"type": "ack", **ack}


def _reset(server: Hub) -> dict[str, Any]:
    from embr_kernel.core import description as d

    server.engine.submit_description(d.Script((d.TimeReset(),), source="time_reset"))
    return {"accepted": [{"ref": None, "kind": "TimeReset"}], "errors": [], "warnings": [], "open": False}


async def _state(server: Hub, client: Client, request: dict) -> dict[str, Any]:
    return await asyncio.wrap_future(server.runner.job(server.state))


async def _subscribe(server: Hub, client: Client, request: dict) -> dict[str, Any]:
    if "poses" in request:
        return await _subscribe_poses(server, client, request)
    kinds = _field(request, "events", list)
    scope = _field(request, "scope", str, client.scope)
    characters = _field(request, "characters", list)
    if scope not in ("own", "all"):
        raise _Refused("bad_request", "'scope' is own or all")
    if kinds is not None and not all(isinstance(k, str) for k in kinds):
        raise _Refused("bad_request", "'events' is a list of event types")
    client.kinds = set(kinds) if kinds is not None else None
    client.scope = scope
    client.characters = set(map(str, characters)) if characters is not None else None
    return {"type": "subscribed", "events": sorted(client.kinds) if client.kinds else "all", "scope": scope}


async def _subscribe_poses(server: Hub, client: Client, request: dict) -> dict[str, Any]:
    """``poses: {character, fps}``: that character's poses as binary frames (:mod:`.poses`)."""
    from embr_kernel.core.errors import UnknownNameError

    from .poses import header

    wanted = request["poses"]
    if not isinstance(wanted, dict):
        raise _Refused("bad_request", "'poses' is {character, fps}")
    name = _field(wanted | {"op": "subscribe"}, "character", str, next(iter(server.engine.instances)))
    fps = _number(wanted | {"op": "subscribe"}, "fps", 1.0, server.settings.fps, server.settings.fps)
    try:
        instance = server.engine.instance(name)
    except UnknownNameError as error:
        raise _Refused("bad_request", str(error)) from None
    index = client.poses[instance.name].index if instance.name in client.poses else len(client.poses)
    made: dict[str, Any] = header(instance.name, index, instance.character, fps)
    made["avatar"] = media.url(instance.name, instance.character)  # GET it from this port
    client.poses = {**client.poses, instance.name: PoseStream(instance.name, index, fps, made["root"])}
    return made


async def _unsubscribe(server: Hub, client: Client, request: dict) -> dict[str, Any]:
    if "poses" in request:
        client.poses = {}
        return {"type": "unsubscribed", "poses": True}
    client.kinds = set()
    return {"type": "unsubscribed"}


async def _ping(server: Hub, client: Client, request: dict) -> dict[str, Any]:
    return {"type": "pong", "time_ms": round(server.engine.time * 1000, 3)}


async def _advance(server: Hub, client: Client, request: dict) -> dict[str, Any]:
    if server.settings.clock != "offline":
        raise _Refused("bad_request", "advance needs the offline clock (embr serve --clock offline)")
    ms = _number(request, "ms", 0.0, 600_000.0)

    time_ms = await asyncio.wrap_future(server.runner.job(lambda: server.runner.advance(ms / 1000.0)))
    return {"type": "advanced", "time_ms": round(1000 * time_ms, 3)}


async def _bake(server: Hub, client: Client, request: dict) -> dict[str, Any]:
    from pathlib import Path

    if server.settings.clock != "offline":
        raise _Refused("bad_request", "bake needs the offline clock (embr serve --clock offline)")
    media = server.settings.media_dir
    if media is None:
        raise _Refused("bad_request", "bake writes under --media-dir, and this server has none")
    fps = _number(request, "fps", 1.0, 1000.0, server.settings.fps)
    until = request.get("until_ms")
    name = _field(request, "name", str, f"bake-{client.number}")
    if not name.replace("-", "").replace("_", "").isalnum():
        raise _Refused("bad_request", "'name' is letters, digits, - and _ only")

    def run() -> dict[str, Any]:
        engine = server.engine
        duration = None if until is None else max(0.0, _number(request, "until_ms", 0.0, 1e9) / 1000.0 - engine.time)
        tracks = engine.bake(duration, fps)
        server.runner.baked()
        out = Path(media) / name
        out.mkdir(parents=True, exist_ok=True)
        paths = {}
        for instance, track in tracks.items():
            path = out / f"{instance}.npz"
            track.save(path)
            paths[instance] = str(path)
        return {"type": "baked", "tracks": paths, "time_ms": round(engine.time * 1000, 3)}

    try:
        return await asyncio.wrap_future(server.runner.job(run))
    except _Refused:
        raise
    except Exception as problem:  # noqa: BLE001 - a bake the engine refuses (too long): this request only
        raise _Refused("limit", str(problem)) from None


_OPS = {
    "hello": _hello,
    "submit": _submit,
    "cancel": _cancel,
    "time_reset": _time_reset,
    "state": _state,
    "subscribe": _subscribe,
    "unsubscribe": _unsubscribe,
    "ping": _ping,
    "advance": _advance,
    "bake": _bake,
}
