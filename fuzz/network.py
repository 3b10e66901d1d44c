"""``python -m fuzz.network [--messages N] [--seed S]``: malformed, truncated and oversized
messages against a live ``embr serve`` (in this process, loopback, offline clock) while a control
client runs a feedback sequence: nothing may crash, hang or log a traceback, the server must answer
``state`` quickly after every batch, and the control client's events must all come.

Messages: mutations of valid requests and of corpus scripts — bad JSON, ``[`` × 100,000, 5,000-digit
integers, wrong types, unknown ops, binary frames with invalid UTF-8, NULs, frames over the size
limit — on WebSocket connections opened one after another, and random bytes on TCP. Prints one
summary line; exit 1 on any finding.
"""

from __future__ import annotations

import argparse
import json
import logging
import random
import resource
import socket
import sys
import time

SCRIPT = """BEGIN K_POSE_SEQUENCE
  CHARACTER:Amber
  START:+0
  BEGIN K_POSE
    TIME_POINT:+300
    BEGIN MORPH_TARGET
      MORPH_KEY:ExpSmileOpen
      MORPH_VALUE:0.5
      FEEDBACK_ID:fz
    END
  END
END
"""
VALID = [
    json.dumps({"op": "submit", "id": 1, "text": SCRIPT}),
    json.dumps({"op": "subscribe", "events": ["keypose_reached"], "scope": "all"}),
    json.dumps({"op": "advance", "ms": 10}),
    json.dumps({"op": "cancel", "ref": 0}),
    json.dumps({"op": "state", "id": "s"}),
    json.dumps({"op": "subscribe", "poses": {"character": "Amber", "fps": 10}}),
]


def mutated(rng: random.Random, scripts: list[str]) -> str | bytes:
    """One malformed (or, now and then, valid) message."""
    text = rng.choice(VALID)
    kind = rng.randrange(11)
    if kind == 0:
        return text[: rng.randrange(len(text))]  # truncated
    if kind == 1:
        at = rng.randrange(len(text))
        return text[:at] + chr(rng.randrange(1, 0x2FFF)) + text[at + 1 :]  # a character changed
    if kind == 2:
        return "[" * rng.choice([10, 1000, 100_000])
    if kind == 3:
        return '{"op": "advance", "ms": ' + "9" * rng.choice([20, 5000]) + "}"
    if kind == 4:
        return json.dumps({"op": rng.choice([1, None, [], "x" * 300, "submit"]), "text": rng.choice([1, [], {}])})
    if kind == 5:
        return bytes(rng.randrange(256) for _ in range(rng.randrange(1, 64)))  # binary, invalid UTF-8
    if kind == 6:
        script = rng.choice(scripts)
        cut = rng.randrange(len(script) + 1)
        return json.dumps({"op": "submit", "text": script[:cut] + rng.choice(["\x00", "END\n", "\r", ""])})
    if kind == 7:
        return json.dumps({"op": "bake", "fps": rng.choice([-1, 0, 1e308, "x"]), "until_ms": rng.choice([-5, "y"])})
    if kind == 8:
        return json.dumps({"op": "submit", "text": "#" * rng.choice([10, 2 << 20])})  # over the message limit
    if kind == 9:
        return json.dumps({"op": "subscribe", "poses": rng.choice([{"character": "Nobody"}, [], {"fps": -3}])})
    return text


def run(messages: int, seed: int, scripts: list[str]) -> list[str]:
    """Findings (empty: none)."""
    from embr_frontend_network import Client
    from embr_frontend_network.server import Background
    from embr_frontend_network.settings import Settings
    from websockets.exceptions import ConnectionClosed
    from websockets.sync.client import connect

    from embr_kernel import Config, Kernel
    from embr_kernel.engine import Engine

    findings: list[str] = []
    tracebacks: list[str] = []

    class Catch(logging.Handler):
        def emit(self, record: logging.LogRecord) -> None:
            if record.exc_info or "Traceback" in record.getMessage():
                tracebacks.append(record.getMessage())

    for name in ("embr.serve", "websockets"):
        logging.getLogger(name).addHandler(Catch())
    quiet = [(f"behaviours.{n}.enabled", False, "fuzz") for n in ("breathing", "idle", "saccades", "gaze", "blinking")]
    engine = Engine(Kernel(Config.load(use_working_directory=False, environ={}, overrides=quiet)))
    rng = random.Random(seed)
    settings = Settings(ws_port=0, tcp_port=0, clock="offline", deny_time_reset=True)
    with Background(engine, settings) as server, Client(f"ws://127.0.0.1:{server.addresses['ws'][1]}/v1") as control:
        url = f"ws://127.0.0.1:{server.addresses['ws'][1]}/v1"
        control.submit(SCRIPT.replace("fz", "control"))
        before = _resident()
        sent, slowest, mark = 0, 0.0, 0
        while sent < messages:
            if sent >= mark:
                print(f"  {sent} messages: resident +{(_resident() - before) / 2**20:.1f} MiB", flush=True)
                mark += max(messages // 10, 1000)
            try:
                with connect(url, max_size=None, max_queue=None, open_timeout=10) as noisy:
                    for _ in range(200):
                        noisy.send(mutated(rng, scripts))
                        sent += 1
            except (ConnectionClosed, OSError):
                pass
            if rng.random() < 0.2:
                with socket.create_connection(server.addresses["tcp"], timeout=10) as raw:
                    raw.sendall(bytes(rng.randrange(256) for _ in range(rng.randrange(1, 5000))) + b"\x00BEGIN")
            started = time.monotonic()
            if control.state()["type"] != "state":
                findings.append("state did not answer")
            slowest = max(slowest, time.monotonic() - started)
        control.advance(1000)
        if not any(e.get("feedback_id") == "control" for e in control.events(1.0)):
            findings.append("the control client's key pose was never reported")
        grown = (_resident() - before) / 2**20
    findings += [f"a traceback was logged: {t[:200]}" for t in tracebacks]
    if grown > 20:
        findings.append(f"resident memory grew {grown:.0f} MiB")
    print(
        f"network: {sent} messages, {len(findings)} findings, state answered within {1000 * slowest:.0f} ms, "
        f"resident +{grown:.1f} MiB"
    )
    return findings


def _resident() -> int:
    """Resident bytes now, after a collection and glibc's trim (freed arenas given back: what stays
    is held, not fragmentation)."""
    import ctypes
    import gc

    gc.collect()
    try:
        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):
        pass
    try:
        with open("/proc/self/statm") as statm:
            return int(statm.read().split()[1]) * resource.getpagesize()
    except OSError:
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def main(argv=None) -> int:
    from .readers import _files

    parser = argparse.ArgumentParser(prog="python -m fuzz.network", description=__doc__.splitlines()[0])
    parser.add_argument("--messages", type=int, default=10_000)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)
    scripts = [SCRIPT, *_files("embr/scripts", "*.embr")[:40]]
    findings = run(args.messages, args.seed, scripts)
    for finding in findings:
        print("finding:", finding)
    return 1 if findings else 0


if __name__ == "__main__":
    sys.exit(main())
