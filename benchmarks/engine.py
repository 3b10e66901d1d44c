"""The engine's cost per character-frame, and its sampling/blending/FK core against the anchors.

Full pipeline: the default character with 1, 4 and 16 concurrent sequences that keep moving
(arm IK key poses every 0.4 s, look-at, hand shapes, face morphs), blinking running (and once more
with every behaviour: breathing, saccades, gaze reflexes, idle motion); per frame
``Engine.advance`` (scheduling, interpolation, IK, blending, morphs) plus forward kinematics of the
pose. Target: ≤ 250 µs per character-frame at 4 sequences.

Core: the workload of ``../shared/reference/perf-anchors.md`` (163 joints in chains of 4, 2 or 8
layers each a 30-key clip over 2 s, weights 0.6/0.4 or ≈1/8, time advancing 1/60 s and wrapping at
2 s): sample every track, blend the layers, local → model, with ``embr_kernel.core.kernels``. Target:
within 3× of ozz-animation and faster than three.js (their figures from the anchors file).

Run: ``python benchmarks/engine.py [--frames 600]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from embr_kernel import Config, Kernel
from embr_kernel.core import kernels
from embr_kernel.engine import Engine

ANCHORS = {
    (163, 2): {"ozz-animation (C++)": 3.4, "three.js": 45.9, "numpy (anchor)": 174.5},
    (163, 8): {"ozz-animation (C++)": 12.4, "three.js": 173.9, "numpy (anchor)": 255.7},
    (71, 2): {"ozz-animation (C++)": 1.6, "three.js": 20.2, "numpy (anchor)": 221.0},
}

ARM = """BEGIN K_POSE_SEQUENCE
  CHARACTER:Amber
  START:{start}
{keys}END
"""
KEY = """  BEGIN K_POSE
    TIME_POINT:+{time}
    BEGIN POSITION_CONSTRAINT
      BODY_GROUP:{group}
      JOINT:{joint}
      TARGET:{target}
    END
    BEGIN MORPH_TARGET
      MORPH_KEY:{morph}
      MORPH_VALUE:{value}
    END
  END
"""
LOOK = """  BEGIN K_POSE
    TIME_POINT:+{time}
    BEGIN LOOK_AT_CONSTRAINT
      BODY_GROUP:headNeck
      TARGET:{target}
    END
    BEGIN POSE_TARGET
      BODY_GROUP:{hand}
      POSE_KEY:{shape}
    END
  END
"""
MORPHS = ["ExpSmileOpen", "ModBrowUpLeft", "ModBrowUpRight", "ExpSurprise", "ModEyeSquintLeft"]


def workload(sequences: int, seconds: float) -> str:
    """``sequences`` sequences running at once for ``seconds``, each with a key every 0.4 s."""
    rng = np.random.default_rng(sequences)
    text = []
    for s in range(sequences):
        kind = s % 4
        keys = []
        for k in range(1, int(seconds / 0.4)):
            time_ms = k * 400
            if kind < 2:
                side = -1 if kind == 0 else 1
                target = (
                    f"{side * rng.uniform(0.15, 0.3):.3f};{rng.uniform(-0.35, -0.15):.3f};{rng.uniform(0.1, 0.5):.3f}"
                )
                keys.append(
                    KEY.format(
                        time=time_ms,
                        group="rarm" if kind == 0 else "larm",
                        joint="rhand" if kind == 0 else "lhand",
                        target=target,
                        morph=MORPHS[s % len(MORPHS)],
                        value=f"{rng.uniform(0, 1):.2f}",
                    )
                )
            else:
                target = f"{rng.uniform(-0.6, 0.6):.2f};-1.5;{rng.uniform(0.4, 1.0):.2f}"
                keys.append(
                    LOOK.format(
                        time=time_ms,
                        target=target,
                        hand="rhand" if kind == 2 else "lhand",
                        shape=["hands_fist", "hands_index", "hands_open-spread"][k % 3],
                    )
                )
        text.append(ARM.format(start=0, keys="".join(keys)))
    return "".join(text)


def pipeline(sequences: int, frames: int, behaviours: bool = False) -> float:
    """µs per character-frame; ``behaviours``: with every autonomous behaviour plugin running (else
    the scripted motion alone, as measured before there were any but blinking)."""
    plugins = [] if behaviours else [f"embr-autonomous-{n}" for n in ("breathing", "saccades", "gaze", "idle")]
    engine = Engine(
        Kernel(
            Config.load(use_working_directory=False, environ={}, overrides=[("plugins.disable", plugins, "benchmark")])
        )
    )
    engine.submit(workload(sequences, frames / 60 + 2), "bench.embr")
    skeleton = engine.instance("Amber").character.skeleton
    skeleton.world(skeleton.rest_rotation)  # compiled kernels: compiled (or loaded) before timing
    for i in range(30):  # warm up: every segment begun
        engine.advance(i / 60)
    start = time.perf_counter()
    for i in range(30, 30 + frames):
        pose = engine.advance(i / 60)["Amber"]
        skeleton.world(pose.rotation, pose.translation)
    return (time.perf_counter() - start) / frames * 1e6


def anchor_parent(c: int) -> int:
    """The anchors' skeleton: chains of 4 joints, chain c hangs off joint 2 of chain (c − 1) / 3."""
    return -1 if c == 0 else ((c - 1) // 3) * 4 + 2


def anchor_skeleton(joints: int):
    parents = np.array([(j - 1 if j % 4 else anchor_parent(j // 4)) for j in range(joints)], dtype=np.int64)
    parents[0] = -1
    return parents


def anchor_layers(joints: int, layers: int):
    """Each layer a clip: per joint a rotation track of 30 keys over 2 s (a sin/cos formula)."""
    times = np.linspace(0.0, 2.0, 30)
    k, j, layer = np.meshgrid(np.arange(30), np.arange(joints), np.arange(layers), indexing="ij")
    angle = 0.3 * np.sin(0.7 * k + 0.31 * j + 1.3 * layer)
    axis = np.stack([np.sin(0.5 * j + layer), np.cos(0.3 * j), np.sin(0.2 * k + layer)], axis=-1)
    axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
    keys = np.concatenate([axis * np.sin(angle)[..., None], np.cos(angle)[..., None]], axis=-1)  # (K, J, L, 4)
    return times, np.ascontiguousarray(np.moveaxis(keys, 2, 0))  # (L, K, J, 4)


def core(joints: int, layers: int, frames: int) -> float:
    parents = anchor_skeleton(joints)
    times, keys = anchor_layers(joints, layers)
    weights = (
        np.array([0.6, 0.4])
        if layers == 2
        else 1.0 / layers + 0.1 * np.array([(-1) ** i for i in range(layers)]) / layers
    )
    translation = np.tile([0.0, 0.1, 0.0], (joints, 1))
    frame = kernels.CoreFrame(parents, times, keys, weights, translation)
    for i in range(60):
        frame(i / 60 % 2.0)
    runs = []
    for _ in range(7):
        start = time.perf_counter()
        for i in range(frames):
            frame((i / 60) % 2.0)
        runs.append((time.perf_counter() - start) / frames * 1e6)
    return float(np.median(runs))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--frames", type=int, default=600)
    args = parser.parse_args()
    print("full pipeline on the default character (169 joints), per character-frame:")
    for sequences in (1, 4, 16):
        us = min(pipeline(sequences, args.frames) for _ in range(2))  # the better of two runs: noise only adds
        alive = min(pipeline(sequences, args.frames, behaviours=True) for _ in range(2))
        note = "  (target ≤ 250 without behaviours)" if sequences == 4 else ""
        print(
            f"  {sequences:2d} concurrent sequences: {us:7.1f} µs blinking only, {alive:7.1f} µs with every "
            f"behaviour{note}"
        )
    print(f"sampling + blending + FK core, the anchors' workload ({kernels.BACKEND}):")
    for joints, layers in ((163, 2), (163, 8), (71, 2)):
        us = core(joints, layers, args.frames)
        ratios = ", ".join(f"{us / v:.2f}× {name}" for name, v in ANCHORS[(joints, layers)].items())
        print(f"  {joints} joints, {layers} layers: {us:6.1f} µs ({ratios})")


if __name__ == "__main__":
    main()
