"""10,000 submits without advancing (issue 18): what one submit costs, split into its parts, and
whether it grows with what is already pending.

The pending events live in a heap (``Engine._pending``): a submit pushes its sequence's start,
keys and end in O(log n); before the heap, every submit re-sorted everything pending (20 s for
10,000). Measured on the default character, one-key scripts (a morph), in three ways: EMBRScript
text (``Engine.submit``: read, plan, schedule), a description read once (``submit_description``:
plan and schedule), and the scheduling alone (``_schedule`` of a planned sequence: the heap and
the character's scheduler). Each as the total for 10,000 and the cost of the first and the last
1,000, whose ratio is ≈ 1 when nothing grows with the queue.

Run: ``python benchmarks/submit.py [--count 10000]``
"""

from __future__ import annotations

import argparse
import time

from embr_kernel import Config, Kernel
from embr_kernel.engine import Engine

TEXT = """BEGIN K_POSE_SEQUENCE
CHARACTER:Amber
START:+{start}
BEGIN K_POSE
TIME_POINT:+500
BEGIN MORPH_TARGET
MORPH_KEY:ExpSmileOpen
MORPH_VALUE:0.5
END
END
END
"""


def timed(count: int, submit) -> tuple[float, float, float]:
    """(total s, first 1,000 ms, last 1,000 ms) of ``count`` calls of ``submit(i)``."""
    stamps = [time.perf_counter()]
    for i in range(count):
        submit(i)
        if (i + 1) % 1000 == 0:
            stamps.append(time.perf_counter())
    return stamps[-1] - stamps[0], (stamps[1] - stamps[0]) * 1e3, (stamps[-1] - stamps[-2]) * 1e3


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--count", type=int, default=10_000)
    count = parser.parse_args().count
    kernel = Kernel(Config.load(use_working_directory=False, environ={}))
    Engine(kernel)  # the character loaded once, outside the timings
    texts = [TEXT.format(start=i % 5000) for i in range(count)]

    engine = Engine(kernel)
    rows = [("EMBRScript text (read, plan, schedule)", *timed(count, lambda i: engine.submit(texts[i], "s.embr")))]
    engine = Engine(kernel)
    descriptions = [engine._frontend(t, "s.embr", None).parse(t, "s.embr") for t in texts]
    rows.append(("a description (plan, schedule)", *timed(count, lambda i: engine.submit_description(descriptions[i]))))
    engine = Engine(kernel)
    planned = [engine.plan(x) for x in descriptions]
    prepared = [[engine._prepared(op) for op in p.operations if op[0] == "sequence"][0] for p in planned]
    rows.append(
        (
            "scheduling alone (heap + scheduler)",
            *timed(count, lambda i: engine._schedule(prepared[i][1], prepared[i][2])),
        )
    )
    print(f"{count:,} submits without advancing (pending at the end: {len(engine._pending):,} events)")
    print(f"{'':<42} {'total s':>8} {'first 1k ms':>12} {'last 1k ms':>11} {'last/first':>10}")
    for name, total, first, last in rows:
        print(f"{name:<42} {total:>8.2f} {first:>12.1f} {last:>11.1f} {last / first:>10.2f}")


if __name__ == "__main__":
    main()
