"""Load on ``embr serve``: many WebSocket clients sending short feedback scripts to several headless
instances of the default character, in rounds. Prints the ack latency (p50/p95/p99), events
expected / received / duplicated / out of order, the server's resident memory after warm-up and
after each round, and its CPU time. Targets (2 cores): ack p50 ≤ 5 ms, p99 ≤ 50 ms, no lost
event, resident growth ≤ 10 % from round 2 to the last.

Run: ``python benchmarks/network_load.py [--clients 100] [--scripts 10000] [--rounds 5]
[--instances 10]``. It starts its own server (``embr serve`` in a child process, loopback, on
free ports) or uses ``--url`` — loopback only: it refuses any other address — and stops itself
after ``--limit`` seconds (180).
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from urllib.parse import urlsplit

SCRIPT = """BEGIN K_POSE_SEQUENCE
  CHARACTER:{who}
  START:asap
  BEGIN K_POSE
    TIME_POINT:+150
    BEGIN MORPH_TARGET
      MORPH_KEY:ExpSmileOpen
      MORPH_VALUE:0.{n}
      FEEDBACK_ID:{tag}-a
    END
  END
  BEGIN K_POSE
    TIME_POINT:+300
    BEGIN LOOK_AT_CONSTRAINT
      BODY_GROUP:head
      TARGET:0.{n};-1;1.5
      FEEDBACK_ID:{tag}-b
    END
  END
  BEGIN K_POSE
    TIME_POINT:+450
    BEGIN MORPH_TARGET
      MORPH_KEY:ExpSmileOpen
      MORPH_VALUE:0
      FEEDBACK_ID:{tag}-c
    END
  END
END
"""
KEYS = 3


def start_server(instances: int) -> tuple[subprocess.Popen, str, Path]:
    folder = Path(tempfile.mkdtemp(prefix="embr-load-"))
    scene = "".join(
        f'[scene.A{i}]\ncharacter = "default"\nposition = [{i - instances / 2:.1f}, 0, 0]\n' for i in range(instances)
    )
    (folder / "embr.toml").write_text(scene)
    process = subprocess.Popen(
        [sys.executable, "-m", "embr_kernel", "serve", "--ws-port", "0", "--no-tcp"],
        cwd=folder,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
        env={k: v for k, v in os.environ.items() if not k.startswith("EMBR_")},
    )
    line = process.stdout.readline() if process.stdout else ""
    if "ws://" not in line:
        process.kill()
        raise SystemExit(f"embr serve did not start: {line!r}")
    return process, "ws://" + line.split("ws://", 1)[1].split()[0], folder


def resident(pid: int) -> float:
    with open(f"/proc/{pid}/statm") as statm:
        return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def cpu(pid: int) -> float:
    with open(f"/proc/{pid}/stat") as stat:
        fields = stat.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


async def client(url: str, number: int, scripts: int, rate: float, instances: int, record: dict) -> None:
    from websockets.asyncio.client import connect

    async with connect(url, max_size=None, proxy=None) as ws:
        await ws.send(json.dumps({"op": "hello", "id": 0, "name": f"load{number}"}))
        replies: dict[int, asyncio.Future] = {}
        last_seq = 0

        async def read() -> None:
            nonlocal last_seq
            async for message in ws:
                data = json.loads(message)
                if "seq" in data:
                    record["out_of_order"] += data["seq"] != last_seq + 1
                    last_seq = data["seq"]
                    if data["type"] == "keypose_reached":
                        for fid in data.get("feedback_ids", ()):
                            record["duplicated"] += fid in record["seen"]
                            record["seen"].add(fid)
                elif data.get("id") in replies:
                    replies.pop(data["id"]).set_result(data)

        reader = asyncio.create_task(read())
        for n in range(scripts):
            tag = f"c{number}s{record['round']}n{n}"
            text = SCRIPT.format(who=f"A{number % instances}", n=(n % 8) + 1, tag=tag)
            replies[n + 1] = asyncio.get_running_loop().create_future()
            sent = time.perf_counter()
            await ws.send(json.dumps({"op": "submit", "id": n + 1, "text": text}))
            ack = await asyncio.wait_for(replies[n + 1], 30)
            record["acks"].append(time.perf_counter() - sent)
            if ack.get("type") == "ack" and ack["accepted"]:
                record["expected"] += KEYS
            else:
                record["rejected"] += 1
            await asyncio.sleep(max(0.0, 1.0 / rate - (time.perf_counter() - sent)))
        await asyncio.sleep(1.5)  # the last sequences play out
        reader.cancel()


async def load(url: str, clients: int, scripts: int, rounds: int, instances: int, rate: float, pid: int | None):
    per_client = max(1, scripts // rounds // clients)
    figures = []
    for r in range(rounds):
        record = {"round": r, "acks": [], "expected": 0, "seen": set(), "duplicated": 0, "out_of_order": 0}
        record["rejected"] = 0
        started = time.perf_counter()
        await asyncio.gather(*(client(url, c, per_client, rate, instances, record) for c in range(clients)))
        acks = sorted(record["acks"])
        q = statistics.quantiles(acks, n=100) if len(acks) > 1 else acks * 99
        line = {
            "round": r + 1,
            "scripts": len(acks),
            "seconds": round(time.perf_counter() - started, 1),
            "ack_p50_ms": round(1000 * q[49], 2),
            "ack_p95_ms": round(1000 * q[94], 2),
            "ack_p99_ms": round(1000 * q[98], 2),
            "events_expected": record["expected"],
            "events_received": len(record["seen"]),
            "duplicated": record["duplicated"],
            "out_of_order": record["out_of_order"],
            "rejected": record["rejected"],
        }
        if pid is not None:
            line |= {"server_resident_mib": round(resident(pid), 1), "server_cpu_s": round(cpu(pid), 1)}
        print(json.dumps(line), flush=True)
        figures.append(line)
    return figures


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clients", type=int, default=100)
    parser.add_argument("--scripts", type=int, default=10_000)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--instances", type=int, default=10)
    parser.add_argument("--rate", type=float, default=5.0, help="scripts a second per client")
    parser.add_argument("--url", help="a running server's API (loopback only); default: start one")
    parser.add_argument("--limit", type=float, default=180.0, help="seconds before it stops itself")
    args = parser.parse_args(argv)
    process = None
    if args.url:
        host = urlsplit(args.url).hostname or ""
        if host not in ("127.0.0.1", "localhost", "::1"):
            raise SystemExit(f"refusing {host}: this load test runs against loopback only")
        url = args.url
    else:
        process, url, _ = start_server(args.instances)
    try:
        if process is not None:
            print(json.dumps({"warm_up_resident_mib": round(resident(process.pid), 1)}), flush=True)
        figures = asyncio.run(
            asyncio.wait_for(
                load(url, args.clients, args.scripts, args.rounds, args.instances, args.rate, process and process.pid),
                args.limit,
            )
        )
    except TimeoutError:
        print(f"stopped after {args.limit:g} s", flush=True)
        return 1
    finally:
        if process is not None:
            process.terminate()
            process.wait(timeout=15)
    lost = sum(f["events_expected"] - f["events_received"] for f in figures)
    p50 = statistics.median(f["ack_p50_ms"] for f in figures)
    p99 = max(f["ack_p99_ms"] for f in figures)
    print(f"ack p50 {p50:.2f} ms (target ≤ 5), p99 {p99:.2f} ms (target ≤ 50); events lost: {lost} (target 0)")
    if len(figures) > 2 and "server_resident_mib" in figures[1]:
        growth = figures[-1]["server_resident_mib"] / figures[1]["server_resident_mib"] - 1
        print(f"resident growth from round 2 to {len(figures)}: {100 * growth:.1f} % (target ≤ 10 %)")
    return 0 if lost == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
