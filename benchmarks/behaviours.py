"""What the autonomous behaviours cost per character-frame, each and all together.

The default character, an empty script, every installed behaviour running: 600 frames at 60 fps
after a warm-up. Each behaviour's ``update`` is timed where the scheduler calls it; "all together"
is the whole frame with behaviours minus the same frame without them (which adds laying the layers,
the extra forward kinematics the behaviours ask for and the idle motion's leg IK). Printed in µs and
against a 60 Hz frame (16,667 µs) and one three.js AnimationMixer character-frame (163 joints, 2
layers: 45.9 µs, ``../shared/reference/perf-anchors.md``). Best of three runs (the machine is noisy).

Run: ``python benchmarks/behaviours.py [--frames 600]``
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict

from embr_kernel import Config, Kernel
from embr_kernel.engine import Engine

FRAME_US = 1e6 / 60
THREEJS_CHARACTER_FRAME_US = 45.9


class Timed:
    """A running behaviour whose updates are timed."""

    def __init__(self, behaviour, totals: dict, name: str):
        self.behaviour, self.totals, self.name = behaviour, totals, name
        self.stage = getattr(behaviour, "stage", "body")

    def update(self, frame):
        start = time.perf_counter()
        layers = self.behaviour.update(frame)
        self.totals[self.name] += time.perf_counter() - start
        return layers


def frame_cost(frames: int, behaviours: bool, totals: dict | None = None) -> float:
    overrides = (
        []
        if behaviours
        else [
            (
                "plugins.disable",
                [f"embr-autonomous-{n}" for n in ("breathing", "blinking", "saccades", "gaze", "idle")],
                "benchmark",
            )
        ]
    )
    engine = Engine(Kernel(Config.load(use_working_directory=False, environ={}, overrides=overrides)))
    scheduler = engine.instance("Amber").scheduler
    if not behaviours:
        scheduler.behaviours.clear()  # the character's own (startle) too
    for i in range(60):
        engine.advance(i / 60)
    if totals is not None:
        for name, running in scheduler.behaviours.items():
            running.behaviour = Timed(running.behaviour, totals, name)
    start = time.perf_counter()
    for i in range(60, 60 + frames):
        engine.advance(i / 60)
    return (time.perf_counter() - start) / frames * 1e6


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--frames", type=int, default=600)
    args = parser.parse_args()
    runs = []
    for _ in range(3):
        totals: dict = defaultdict(float)
        bare, alive = frame_cost(args.frames, False), frame_cost(args.frames, True, totals)
        runs.append((alive - bare, bare, alive, {n: v / args.frames * 1e6 for n, v in totals.items()}))
    together, bare, alive, each = min(runs, key=lambda r: r[0])
    print(f"{'behaviour':<34} {'µs/frame':>9} {'/ 60 Hz frame':>14} {'/ three.js char-frame':>22}")
    for name, us in sorted(each.items(), key=lambda item: -item[1]):
        print(f"{name + ' (update)':<34} {us:9.1f} {us / FRAME_US:14.2%} {us / THREEJS_CHARACTER_FRAME_US:21.2f}×")
    print(
        f"{'all together (frame with − without)':<34} {together:9.1f} {together / FRAME_US:14.2%} "
        f"{together / THREEJS_CHARACTER_FRAME_US:21.2f}×"
    )
    print(f"frame without behaviours {bare:.1f} µs, with them {alive:.1f} µs")


if __name__ == "__main__":
    main()
