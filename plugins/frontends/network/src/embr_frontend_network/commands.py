"""``embr serve`` and ``embr send``: options read and checked here, the work done by
:class:`.server.Server` and :mod:`.client`."""

from __future__ import annotations

import asyncio
import json
import logging
import os
import signal
import sys
from pathlib import Path

import click

from embr_kernel.core.errors import ConfigError, EmbrError

from .settings import Limits, Settings, endpoint


class _JsonLines(logging.Formatter):
    def format(self, record: logging.LogRecord) -> str:
        try:
            fields = json.loads(record.getMessage())
        except ValueError:
            fields = {"event": "message", "message": record.getMessage()}
        return json.dumps({"ts": round(record.created, 3), "level": record.levelname.lower(), **fields})


def _logging(form: str, verbose: bool) -> None:
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(_JsonLines() if form == "json" else logging.Formatter("%(levelname)s %(message)s"))
    logger = logging.getLogger("embr.serve")
    logger.handlers[:] = [handler]
    logger.setLevel(logging.INFO if verbose else logging.WARNING)
    logger.propagate = False


def _token(token_file: Path | None) -> str | None:
    if token_file is not None:
        text = token_file.read_text(encoding="utf-8").strip()
        if not text:
            raise ConfigError(f"{token_file}: the token file is empty")
        return text
    return os.environ.get("EMBR_SERVE_TOKEN") or None


@click.command("serve")
@click.option("--host", default="127.0.0.1", show_default=True, help="Address to listen on (loopback by default).")
@click.option("--ws-port", type=int, default=5557, show_default=True, help="The WebSocket JSON API's port (0: any).")
@click.option("--tcp-port", type=int, default=5555, show_default=True, help="The original's TCP lines (0: any).")
@click.option("--no-tcp", is_flag=True, help="No TCP listener.")
@click.option("--no-ws", is_flag=True, help="No WebSocket listener.")
@click.option(
    "--udp-feedback",
    metavar="[HOST:]PORT",
    is_flag=False,
    flag_value="127.0.0.1:5556",
    default=None,
    help="Send the original's key-pose datagrams there (bare: 127.0.0.1:5556).",
)
@click.option("--allow-remote", is_flag=True, help="Let --host (and --udp-feedback) be beyond loopback; needs a token.")
@click.option("--tcp-remote", is_flag=True, help="With --allow-remote: TCP on --host too (else loopback only).")
@click.option(
    "--token-file",
    type=click.Path(exists=True, dir_okay=False, path_type=Path),
    help="The token clients must give (else $EMBR_SERVE_TOKEN; never on the command line).",
)
@click.option("--insecure-no-auth", is_flag=True, help="Allow --allow-remote without a token (logged loudly).")
@click.option("--clock", type=click.Choice(["realtime", "offline"]), default="realtime", show_default=True)
@click.option("--fps", type=float, default=60.0, show_default=True, help="Frames a second the engine is stepped at.")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the autonomous behaviours.")
@click.option("--tcp-replies", is_flag=True, help="TCP: one JSON line per ack and per event (the original: silent).")
@click.option("--tcp-shared-state", is_flag=True, help="TCP: the original's one reader for every connection.")
@click.option("--deny-time-reset", is_flag=True, help="Refuse TIME_RESET (it resets every client's clock).")
@click.option("--drain-timeout", type=float, default=5.0, show_default=True, help="Seconds to let scripts end.")
@click.option("--media-dir", type=click.Path(file_okay=False, path_type=Path), help="Where bakes are written.")
@click.option(
    "--record",
    type=click.Path(dir_okay=False, path_type=Path),
    help="Keep every frame; write OUT.npz (+ .jsonl feedback), or render OUT.mp4/.gif, when it stops.",
)
@click.option("--max-clients", type=int, default=64, show_default=True)
@click.option("--log-format", type=click.Choice(["json", "text"]), default="json", show_default=True)
@click.option("-v", "--verbose", is_flag=True, help="Log every connection and submission (else warnings only).")
def serve(**options) -> None:
    """Drive the realizer from other programs: WebSocket JSON API, the original's TCP lines."""
    _logging(options["log_format"], options["verbose"])
    settings = Settings(
        host=options["host"],
        ws_port=None if options["no_ws"] else options["ws_port"],
        tcp_port=None if options["no_tcp"] else options["tcp_port"],
        udp_feedback=endpoint(options["udp_feedback"]) if options["udp_feedback"] else None,
        allow_remote=options["allow_remote"],
        tcp_remote=options["tcp_remote"],
        token=_token(options["token_file"]),
        insecure_no_auth=options["insecure_no_auth"],
        clock=options["clock"],
        fps=options["fps"],
        seed=options["seed"],
        tcp_replies=options["tcp_replies"],
        tcp_shared_state=options["tcp_shared_state"],
        deny_time_reset=options["deny_time_reset"],
        drain_timeout=options["drain_timeout"],
        media_dir=str(options["media_dir"]) if options["media_dir"] else None,
        record=str(options["record"]) if options["record"] else None,
        limits=Limits(clients=options["max_clients"]),
    )
    settings.check()
    record = options["record"]
    if record is not None and (record.suffix.lower() not in (".npz", ".mp4", ".gif") or not record.parent.is_dir()):
        raise ConfigError(f"--record {record}: give OUT.npz, OUT.mp4 or OUT.gif in a folder that exists")
    if settings.allow_remote and settings.token is None:
        warning = {"event": "insecure", "message": "no token: anyone who reaches the port may drive"}
        logging.getLogger("embr.serve").error(json.dumps(warning))
    asyncio.run(_serve(settings))


async def _serve(settings: Settings) -> None:
    from embr_kernel.cli import current_kernel
    from embr_kernel.engine import Engine

    from .server import Server

    # the loop, the engine's thread and the job thread hand work to each other many times a
    # submission: with Python's 5 ms default a busy one makes each handoff wait (158 ms acks at
    # ten clients); 0.5 ms keeps them at a few
    sys.setswitchinterval(0.0005)
    server = Server(Engine(current_kernel(), seed=settings.seed), settings, lambda line: click.echo(line))
    try:
        await server.start()
    except OSError as error:
        await server.stop(0.0)
        raise ConfigError(f"cannot listen: {error.strerror or error} (is another server on that port?)") from None
    stopping = asyncio.Event()
    signals = 0

    def stop() -> None:
        nonlocal signals
        signals += 1
        stopping.set()

    loop = asyncio.get_running_loop()
    for number in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(number, stop)
    await stopping.wait()
    click.echo("embr serve: stopping (a second signal skips the drain)")
    drain = asyncio.create_task(server.stop())
    while not drain.done():
        await asyncio.wait({drain}, timeout=0.05)
        if signals > 1 and not drain.done():
            drain.cancel()
            await server.stop(0.0)
            return
    drain.result()  # what failed in stopping, said by the command


@click.command("send")
@click.argument("files", nargs=-1, required=True, type=click.Path(allow_dash=True, dir_okay=False, path_type=Path))
@click.option("--url", default="ws://127.0.0.1:5557/v1", show_default=True, help="embr serve's WebSocket API.")
@click.option("--tcp", "tcp", metavar="HOST:PORT", help="Send over the original's TCP protocol instead (silent).")
@click.option("--lang", type=click.Choice(["auto", "embrscript", "bml"]), default="auto", show_default=True)
@click.option("--chunk-lines", type=int, default=0, help="Send each file in messages of this many lines.")
@click.option("--wait", is_flag=True, help="Print events until every sequence sent has ended.")
@click.option("--timeout", type=float, default=60.0, show_default=True, help="Seconds --wait waits at most.")
def send(files, url, tcp, lang, chunk_lines, wait, timeout) -> None:
    """Send scripts to a running embr serve; errors print as FILE:line:col in the file's own lines."""
    from .client import Client, send_tcp

    token = os.environ.get("EMBR_SERVE_TOKEN") or None
    rejected = False
    for path in files:
        stdin = str(path) == "-"
        text = sys.stdin.read() if stdin else _read(path)
        shown = "<stdin>" if stdin else str(path)
        kind = lang if lang != "auto" else ("bml" if path.suffix in (".bml", ".xml") else "embrscript")
        try:
            if tcp:
                host, port = endpoint(tcp)
                send_tcp(text, host, port, token)
                continue
            with Client(url, token, name="embr-send") as client:
                refs: set[int] = set()
                lines = text.splitlines(keepends=True)
                size = chunk_lines if chunk_lines > 0 and kind == "embrscript" else max(len(lines), 1)
                for start in range(0, max(len(lines), 1), size):
                    ack = client.submit("".join(lines[start : start + size]) if lines else text, kind)
                    for x in ack["errors"]:
                        click.echo(f"{shown}:{x['line']}:{x['col']}: error: {x['message']}", err=True)
                        rejected = True
                    for x in ack["warnings"]:
                        click.echo(f"{shown}:{x['line']}:{x['col']}: warning: {x['message']}", err=True)
                    refs |= {a["ref"] for a in ack["accepted"] if a.get("ref") is not None}
                if wait:
                    _wait(client, refs, timeout)
        except (OSError, TimeoutError) as error:
            raise click.ClickException(f"cannot reach the server: {error}") from None
    if rejected:
        sys.exit(1)


def _wait(client, refs: set[int], timeout: float) -> None:
    import time

    deadline = time.monotonic() + timeout
    while refs:
        for event in client.events(timeout=min(0.2, max(deadline - time.monotonic(), 0.0))):
            click.echo(json.dumps(event))
            if event["type"] == "sequence_end":
                refs.discard(event.get("ref"))
        if time.monotonic() > deadline:
            raise click.ClickException(f"sequences {sorted(refs)} had not ended after {timeout:g} s")


def _read(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise EmbrError(f"{path}: cannot read it: {error}") from None
