"""IK accuracy and speed on the default character.

Accuracy: 10,000 arm targets per arm made by forward kinematics from random joint angles within the
limits (so each is reachable by construction), with the swivel angle and the hand orientation of
the same random pose; the analytic arm solver gets position + swivel + orientation (two axes).
Prints median and maximum position error, swivel error and orientation error, and checks
degenerate inputs for NaN. Speed: the arm solve per target, single and batched, and the iterative
solver on the 5-joint spine chain per solve. (For comparison: ikpy, a general optimiser, takes
200–300 ms per solve, as its maintainer says in ikpy issue 92.)

Limits: the shoulder's flexion range narrowed to 15–100° (leaving the hanging rest pose out, as the
original macBuild rig's humerus range does), targets made by forward kinematics from poses within
those limits: how many the solve meets within 1 cm, and its cost per arm — the analytic step alone
(today's solve before the limit model) beside the whole limited solve (analytic, refinement, swivel
search), and a re-solve warm-started from the last solution (the per-frame case). Target: ≤ 2× the
analytic step.

Run: ``python benchmarks/ik.py [--samples 10000]``
"""

from __future__ import annotations

import argparse
import time

import attrs
import numpy as np
from embr_kinematics import ArmSolver, ChainSolver, PositionTask
from embr_kinematics.model import ChainModel

from embr_kernel import Kernel
from embr_kernel.core import quaternion

Y_AXIS, Z_AXIS = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])


def per_call(call, count: int, rounds: int = 5) -> float:
    """Microseconds per call: the median over ``count`` calls, the best of ``rounds`` rounds (a
    shared machine's noise only ever adds time)."""
    best = np.inf
    for _ in range(rounds):
        times = []
        for i in range(count):
            begin = time.perf_counter()
            call(i)
            times.append(time.perf_counter() - begin)
        best = min(best, float(np.median(times)))
    return best * 1e6


def random_arm_poses(character, solver: ArmSolver, count: int, rng) -> np.ndarray:
    """Rest poses with the arm's shoulder, elbow and wrist at random angles within their limits."""
    m = solver.model
    rotation = np.broadcast_to(character.rest_pose().rotation, (count, len(character.skeleton), 4)).copy()
    for name in ("shoulder", "elbow", "wrist"):
        k = solver.k[name]
        angles = rng.uniform(m.lower[k], m.upper[k], size=(count, 3)) * m.free[k]
        rotation[:, m.joints[k]] = quaternion.from_matrix(m.local_from_angles(k, angles))
    return rotation


def arm_accuracy(character, group: str, count: int, rng) -> dict:
    solver = ArmSolver(character, group)
    m = solver.model
    poses = random_arm_poses(character, solver, count, rng)
    world, position = m.world(m.path_locals(poses))
    hand = m.embr_world(world, solver.wrist)
    target = position[:, solver.wrist]
    up = solver.up(poses)
    swivel = solver.swivel_of(position, up)
    directions = [(Y_AXIS, hand[:, :, 1]), (Z_AXIS, hand[:, :, 2])]
    current = np.broadcast_to(character.rest_pose().rotation, poses.shape)
    runs = []
    for _ in range(3):  # the best of three: a shared machine's noise only ever adds time
        start = time.perf_counter()
        result = solver.solve(current, target, swivel=swivel, orientations=directions)
        runs.append(time.perf_counter() - start)
    batched_us = min(runs) / count * 1e6
    swivel_error = np.abs((result.swivel - swivel + 180) % 360 - 180)
    rest = character.rest_pose().rotation[None]
    single = per_call(
        lambda i: solver.solve(
            rest, target[i : i + 1], swivel=swivel[i : i + 1], orientations=[(n, d[i : i + 1]) for n, d in directions]
        ),
        200,
    )
    return {
        "position": result.position_error,
        "swivel": swivel_error,
        "orientation": np.degrees(result.orientation_error),
        "batched_us": batched_us,
        "single_us": single,
        "nan": bool(np.isnan(result.rotation).any()),
    }


def degenerate(character) -> bool:
    """NaN-free on a target at the shoulder, a zero direction and parallel normals."""
    solver = ArmSolver(character, "rarm")
    rest = character.rest_pose().rotation[None]
    world, position = solver.model.world(solver.model.path_locals(rest))
    shoulder = position[:, solver.shoulder]
    results = [
        solver.solve(rest, shoulder),
        solver.solve(rest, shoulder + 5.0, swivel=np.array([90.0])),
        solver.solve(rest, shoulder - [0, 0.3, 0], orientations=[(Y_AXIS, np.zeros((1, 3)))]),
        solver.solve(
            rest,
            shoulder - [0, 0.3, 0],
            orientations=[(Y_AXIS, np.array([[1.0, 0, 0]])), (Y_AXIS, np.array([[1.0, 0, 0]]))],
        ),
    ]
    return not any(np.isnan(r.rotation).any() or np.isnan(r.position_error).any() for r in results)


def chain_speed(character, count: int, rng) -> tuple[float, float, float]:
    solver = ChainSolver(character, "spine")
    m: ChainModel = solver.model
    rest = character.rest_pose().rotation
    poses = np.broadcast_to(rest, (count, *rest.shape)).copy()
    for k in range(len(m.joints)):
        angles = rng.uniform(m.lower[k], m.upper[k], size=(count, 3)) * m.free[k] * 0.8
        poses[:, m.joints[k]] = quaternion.from_matrix(m.local_from_angles(k, angles))
    _, position = m.world(m.path_locals(poses))
    target = position[:, -1]
    task = m.joints[-1]
    single = per_call(lambda i: solver.solve(rest[None], [PositionTask(task, target[i : i + 1])]), count)
    start = time.perf_counter()
    batched = solver.solve(np.broadcast_to(rest, poses.shape), [PositionTask(task, target)])
    elapsed = (time.perf_counter() - start) / count * 1e6
    # frame after frame along a slow path, each solve warm-started from the last (the engine's case)
    path = target[0] + np.linspace(0, 1, count)[:, None] * (target[1] - target[0])
    state = {"warm": None}

    def follow(i):
        result = solver.solve(rest[None], [PositionTask(task, path[i : i + 1])], warm=state["warm"])
        state["warm"] = result.angles

    warm = per_call(follow, count)
    return single, elapsed, float(np.median(batched.error)), float(np.median(batched.iterations)), warm


def narrowed(character, group: str = "rarm"):
    """``character`` with its ``group`` shoulder's Z range set to 15–100° (excluding the rest pose)."""
    chain = character.chains[group]
    row = ArmSolver(character, group).k["shoulder"] + len(chain.limits.joints) - len(chain.joints)
    lower, upper = chain.limits.lower.copy(), chain.limits.upper.copy()
    lower[row, 2], upper[row, 2] = np.radians([15.0, 100.0])
    chain = attrs.evolve(chain, limits=attrs.evolve(chain.limits, lower=lower, upper=upper))
    return attrs.evolve(character, chains=dict(character.chains, **{group: chain}))


def limited(character, count: int, rng) -> dict:
    from embr_kinematics.arm import _Targets

    character = narrowed(character)
    solver = ArmSolver(character, "rarm")
    m = solver.model
    rest = character.rest_pose().rotation
    goal = np.broadcast_to(rest, (count, *rest.shape)).copy()
    goal[:, m.path[m.offset :]] = quaternion.from_matrix(
        m.local_from_angles(slice(None), rng.uniform(m.low, m.high, size=(count, *m.low.shape)))
    )
    target = m.world(m.path_locals(goal))[1][:, solver.wrist]
    current = np.broadcast_to(rest, goal.shape)
    clamped = solver._analytic(
        _Targets(current, target, int(m.path[solver.wrist]), np.zeros((count, 3)), None, (), None)
    )
    solved = solver.solve(current, target)
    analytic_us = per_call(
        lambda i: solver._analytic(
            _Targets(rest[None], target[i : i + 1], int(m.path[solver.wrist]), np.zeros((1, 3)), None, (), None)
        ),
        count,
    )
    solve_us = per_call(lambda i: solver.solve(rest[None], target[i : i + 1]), count)
    missed = np.flatnonzero(clamped.position_error > 1e-3)
    warm_us = per_call(
        lambda i: solver.solve(
            rest[None], target[missed[i % len(missed)]][None] + 0.002, warm=solved.take(missed[i % len(missed)][None])
        ),
        count,
    )
    return {
        "analytic_met": float(np.mean(clamped.position_error < 0.01)),
        "met": float(np.mean(solved.position_error < 0.01)),
        "max": float(solved.position_error.max()),
        "analytic_us": analytic_us,
        "solve_us": solve_us,
        "warm_us": warm_us,
        "refined": len(missed) / count,
    }


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--samples", type=int, default=10_000)
    args = parser.parse_args()
    rng = np.random.default_rng(7)
    character = Kernel().character()
    print(f"arm IK, {args.samples} reachable targets per arm (position + swivel + hand orientation)")
    for group in ("rarm", "larm"):
        r = arm_accuracy(character, group, args.samples, rng)
        print(
            f"  {group}: position error median {np.median(r['position']) * 1000:.4f} mm, max "
            f"{r['position'].max() * 1000:.4f} mm; swivel error median {np.median(r['swivel']):.4f}°, max "
            f"{r['swivel'].max():.4f}°; orientation error median {np.median(r['orientation']):.4f}°, max "
            f"{r['orientation'].max():.4f}°; NaN: {r['nan']}"
        )
        print(
            f"        {r['single_us']:.0f} µs per solve alone, {r['batched_us']:.1f} µs per target batched "
            f"(target ≤ 50)"
        )
    print(
        f"  degenerate inputs (target at the shoulder, far away, zero direction, parallel axes) NaN-free: "
        f"{degenerate(character)}"
    )
    r = limited(character, 200, rng)
    print(
        f"joint limits (shoulder flexion 15–100°, rest pose outside), 200 targets reachable within them: "
        f"{r['met'] * 100:.0f} % met within 1 cm (max error {r['max'] * 1000:.2f} mm; the clamped analytic "
        f"step alone: {r['analytic_met'] * 100:.0f} %); {r['refined'] * 100:.0f} % needed the refinement"
    )
    print(
        f"        {r['analytic_us']:.0f} µs the analytic step alone, {r['solve_us']:.0f} µs the limited solve "
        f"({r['solve_us'] / r['analytic_us']:.2f}×, target ≤ 2×), {r['warm_us']:.0f} µs a warm re-solve of a "
        f"refined target ({r['warm_us'] / r['analytic_us']:.2f}×)"
    )
    single, batched, error, iterations, warm = chain_speed(character, 300, rng)
    print(
        f"iterative solver, 5-joint spine chain, reachable targets from the rest pose: {single:.0f} µs per "
        f"solve alone (target ≤ 500), {batched:.1f} µs per solve batched ({iterations:.0f} iterations); "
        f"median error {error * 1000:.3f} mm; {warm:.0f} µs per frame warm-started along a path"
    )


if __name__ == "__main__":
    main()
