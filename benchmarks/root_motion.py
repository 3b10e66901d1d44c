"""What root motion costs per character-frame: walking (procedural steps, both legs solved each
frame on planted feet) and a stance change (crouching), against the same frames standing still.

The default character with its autonomous behaviours off (so only the script differs), 60 fps,
best of three runs. Printed in µs, against a 60 Hz frame (16,667 µs) and one three.js
AnimationMixer character-frame (163 joints, 2 layers: 45.9 µs, ``../shared/reference/perf-anchors.md``;
it has no IK, so the ratio says how much more a walking frame asks than plain sampling).

Run: ``python benchmarks/root_motion.py``
"""

from __future__ import annotations

import time

from embr_kernel import Config, Kernel
from embr_kernel.engine import Engine

FRAME_US = 1e6 / 60
THREEJS_CHARACTER_FRAME_US = 45.9
OFF = [(f"behaviours.{n}.enabled", False, "benchmark") for n in ("breathing", "idle", "saccades", "gaze", "blinking")]


def root(ms: int, lines: str) -> str:
    return (
        f"BEGIN K_POSE_SEQUENCE\nCHARACTER:Amber\nSTART:+0\nBEGIN K_POSE\nTIME_POINT:+{ms}\n"
        f"BEGIN ROOT_CONSTRAINT\n{lines}\nEND\nEND\nEND\n"
    )


SCRIPTS = {
    "standing (a look-at, for the same frame work)": (
        "BEGIN K_POSE_SEQUENCE\nCHARACTER:Amber\nSTART:+0\nBEGIN K_POSE\nTIME_POINT:+10000\n"
        "BEGIN LOOK_AT_CONSTRAINT\nBODY_GROUP:headNeck\nTARGET:0.5;-2;0.7\nEND\nEND\nEND\n"
    ),
    "walking 8 m in 10 s": root(10000, "TARGET:0;-8;0\nGAIT:WALK"),
    "crouching over 10 s": root(10000, "TARGET:0;0.1;-0.3\nLEAN:12"),
}


def frame_us(text: str, frames: int = 300) -> float:
    engine = Engine(Kernel(Config.load(use_working_directory=False, environ={}, overrides=OFF)))
    engine.submit(text, "benchmark.embr")
    for i in range(10):
        engine.advance(i / 60)
    start = time.perf_counter()
    for i in range(10, 10 + frames):
        engine.advance(i / 60)
    return (time.perf_counter() - start) / frames * 1e6


def main() -> None:
    costs = {name: min(frame_us(text) for _ in range(3)) for name, text in SCRIPTS.items()}
    base = costs.pop("standing (a look-at, for the same frame work)")
    print(f"{'script':<24} {'µs/frame':>9} {'extra µs':>9} {'/ 60 Hz frame':>14} {'/ three.js char-frame':>22}")
    print(
        f"{'standing (a look-at)':<24} {base:9.1f} {'':>9} {base / FRAME_US:14.2%} "
        f"{base / THREEJS_CHARACTER_FRAME_US:21.2f}×"
    )
    for name, us in costs.items():
        print(f"{name:<24} {us:9.1f} {us - base:9.1f} {us / FRAME_US:14.2%} {us / THREEJS_CHARACTER_FRAME_US:21.2f}×")


if __name__ == "__main__":
    main()
