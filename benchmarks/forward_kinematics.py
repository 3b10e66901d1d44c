"""Forward kinematics of the default character: microseconds per call.

Prints one character's FK (all joints, one pose) and batched FK (a track of
frames in one call), with the ratio to the vectorised-numpy FK figure in
``../shared/reference/perf-anchors.md`` (82 µs for 163 joints, one character).

Run: ``python benchmarks/forward_kinematics.py``
"""

from __future__ import annotations

import statistics
import timeit

import numpy as np

from embr_kernel import Kernel

ANCHOR_NUMPY_FK_163_US = 82.0


def per_call_us(function, number: int) -> float:
    return statistics.median(timeit.repeat(function, number=number, repeat=7)) / number * 1e6


def main() -> None:
    character = Kernel().character()
    skeleton = character.skeleton
    pose = character.rest_pose()
    matrices = per_call_us(lambda: skeleton.world_matrices(pose.rotation, pose.translation), 2000)
    single = per_call_us(lambda: skeleton.world(pose.rotation, pose.translation), 2000)
    frames = np.broadcast_to(pose.rotation, (600, *pose.rotation.shape)).copy()
    batched = per_call_us(lambda: skeleton.world(frames), 20) / len(frames)
    joints, levels = len(skeleton), len(skeleton.levels)
    print(f"default character: {joints} joints, {levels} depth levels, {len(skeleton._jumps)} pointer-jumping steps")
    print(
        f"FK to world matrices, one pose:          {matrices:8.1f} µs  ({matrices / ANCHOR_NUMPY_FK_163_US:.2f}× "
        "the numpy anchor: 82 µs for 163 joints)"
    )
    print(f"FK to positions + quaternions, one pose: {single:8.1f} µs  ({single / ANCHOR_NUMPY_FK_163_US:.2f}×)")
    print(f"FK to positions + quaternions, 600 frames in one call: {batched:6.1f} µs per frame")


if __name__ == "__main__":
    main()
