"""Iterative IK for any limited chain: damped least squares on the DOF angles.

Tasks are position targets (a joint plus an OFFSET in its EMBR frame) and axis targets (a joint's
local axis along a world direction, weighed as a 10 cm lever, as the original's 6 cm lever did).
Each iteration builds the analytic Jacobian of every free DOF, takes a gain-weighted damped
least-squares step, and clamps the angles to their limits (so a solution never leaves them). It
stops after ``iterations`` or when every task is within ``tolerance``; a warm start (the previous
frame's angles) makes the next frame's solve short.
"""

from __future__ import annotations

from collections.abc import Sequence

import attrs
import numpy as np

from embr_kernel.core import quaternion
from embr_kernel.core.character import Character

from .model import ALL, ChainModel, cross, dof_axes

LEVER = 0.1  # metres: how orientation errors weigh against position errors
STRIDE = 0.05  # metres: the most of a task's error one step goes after (a linear step stays valid)
STALL = 1e-5  # metres: an iteration that changes the error by less has found the closest point


def _clamped(residual: np.ndarray, batch: int) -> np.ndarray:
    """Each task's error vector (B, 3·tasks) shortened to at most STRIDE (Buss & Kim's clamped
    error: far or unreachable targets are approached, not overshot)."""
    rows = residual.reshape(batch, -1, 3)
    length = np.linalg.norm(rows, axis=-1, keepdims=True)
    return (rows * np.minimum(1.0, STRIDE / np.maximum(length, 1e-12))).reshape(residual.shape)


@attrs.frozen
class PositionTask:
    joint: int  # skeleton index
    target: np.ndarray  # (B, 3)
    offset: np.ndarray | None = None  # (B, 3) in the joint's EMBR frame


@attrs.frozen
class AxisTask:
    joint: int
    normal: np.ndarray  # (3,) local EMBR axis
    direction: np.ndarray  # (B, 3) world


@attrs.frozen(eq=False)
class ChainSolution:
    rotation: np.ndarray  # (B, J, 4)
    angles: np.ndarray  # (B, n, 3) the chain's DOF angles (warm start for the next frame)
    error: np.ndarray  # (B,) the largest task error: metres, or lever-metres for axes
    iterations: int


class ChainSolver:
    def __init__(
        self, character: Character, group: str, iterations: int = 24, tolerance: float = 1e-4, damping: float = 0.02
    ):
        self.model = ChainModel(character, character.chains[group])
        self.iterations, self.tolerance, self.damping = iterations, tolerance, damping
        m = self.model
        self.dof_joint, self.dof_axis = np.nonzero(m.free)  # the free DOFs, joint by joint
        gains = m.gain[m.free].astype(float)
        self.weights = gains / gains.max() if len(gains) else gains
        self.dof_path = m.offset + self.dof_joint  # each DOF's pivot on the path
        self.dof_lower, self.dof_upper = m.lower[m.free], m.upper[m.free]
        self.driven = m.path[m.offset :]  # the skeleton joints a solve changes

    def solve(
        self,
        rotation: np.ndarray,
        tasks: Sequence[PositionTask | AxisTask],
        warm: np.ndarray | None = None,
        translation: np.ndarray | None = None,
        iterations: int | None = None,
    ) -> ChainSolution:
        """Meet ``tasks`` on B current poses (local rotations (B, J, 4)); ``warm``: the previous
        frame's angles (B, n, 3); ``iterations``: this solve's budget (default: the solver's).
        A target that cannot be met stops the solve once its error no longer changes (the
        closest point the limits allow is found)."""
        budget = self.iterations if iterations is None else iterations
        m = self.model
        rotation = np.asarray(rotation, dtype=float)
        batch = len(rotation)
        locals_ = m.path_locals(rotation)
        path_translation = None if translation is None else np.asarray(translation, float)[:, m.path]
        fixed = m.world(locals_, path_translation)  # the joints above the chain do not move
        tasks = [self._prepared(task, batch) for task in tasks]
        start = m.angles_from_local(ALL, locals_[:, m.offset :]) if warm is None else np.asarray(warm, dtype=float)
        angles = m.clamp(ALL, start)
        as_is = warm is None and np.max(np.abs(angles - start), initial=0.0) < 1e-9  # the current pose: first guess
        step = np.zeros_like(angles)
        iteration = 0
        previous = np.full(batch, np.inf)
        while True:
            trig = np.cos(angles), np.sin(angles)
            if as_is:
                world, position = fixed
                as_is = False
            else:
                locals_[:, m.offset :] = m.local_from_angles(ALL, angles, trig)
                world, position = m.world(locals_, path_translation, prefix=fixed, start=m.offset)
            residual, ends = self._residual(world, position, tasks)
            error = np.max(np.linalg.norm(residual.reshape(batch, -1, 3), axis=-1), axis=-1, initial=0.0)
            total = np.linalg.norm(residual, axis=-1)
            active = (error > self.tolerance) & (np.abs(previous - total) > STALL)
            previous = total
            if iteration == budget or not np.any(active) or not len(self.dof_joint):
                break
            iteration += 1
            jacobian = self._jacobian(world, position, trig, tasks, ends)
            jw = jacobian * self._weights(angles, jacobian, residual)
            damping = np.clip(error, 1e-4, self.damping)[:, None, None]  # Levenberg: less as it closes in
            system = jw @ np.swapaxes(jacobian, 1, 2) + damping**2 * np.eye(jacobian.shape[1])
            delta = (np.swapaxes(jw, 1, 2) @ np.linalg.solve(system, _clamped(residual, batch)[..., None]))[..., 0]
            step[:, self.dof_joint, self.dof_axis] = delta * active[:, None]
            angles = m.clamp(ALL, angles + step)
        out = np.array(rotation)
        out[:, m.path[m.offset :]] = quaternion.from_matrix(locals_[:, m.offset :])
        return ChainSolution(out, angles, error, iteration)

    def _weights(self, angles, jacobian, residual):
        """The gains, with DOFs held at a limit that the error pulls further out taken off the
        step (else each step would spend part of itself against the limit and be clamped)."""
        value = angles[:, self.dof_joint, self.dof_axis]
        pull = (np.swapaxes(jacobian, 1, 2) @ residual[..., None])[..., 0]  # steepest descent
        held = ((value <= self.dof_lower + 1e-9) & (pull < 0)) | ((value >= self.dof_upper - 1e-9) & (pull > 0))
        return np.where(held, 1e-6, self.weights)[:, None, :]

    def _prepared(self, task, batch):
        """(path index, kind, goal (B, 3), offset or normal (B, 3), DOF mask (D, 1) or None where
        every DOF moves the task's joint) of a task."""
        p = self.model.index(task.joint)
        mask = None if np.all(self.dof_path <= p) else (self.dof_path <= p).astype(float)[:, None]
        if isinstance(task, PositionTask):
            offset = np.zeros(3) if task.offset is None else np.asarray(task.offset, float)
            return (
                p,
                "position",
                np.broadcast_to(np.asarray(task.target, float), (batch, 3)),
                np.broadcast_to(offset, (batch, 3)),
                mask,
            )
        goal = np.broadcast_to(np.asarray(task.direction, float), (batch, 3))
        goal = goal / np.maximum(np.linalg.norm(goal, axis=-1, keepdims=True), 1e-12)
        return p, "axis", goal, np.broadcast_to(np.asarray(task.normal, float), (batch, 3)), mask

    def _residual(self, world, position, tasks):
        """Stacked task errors (B, 3·tasks) and, per task, the current point or axis (B, 3)."""
        m = self.model
        rows, ends = [], []
        for p, kind, goal, vector, _ in tasks:
            local = ((world[:, p] @ m.frames[p]) @ vector[..., None])[..., 0]
            end = position[:, p] + local if kind == "position" else local
            ends.append(end)
            rows.append(goal - end if kind == "position" else LEVER * (goal - end))
        return (np.concatenate(rows, axis=1) if rows else np.zeros((len(world), 0))), ends

    def _jacobian(self, world, position, trig, tasks, ends):
        """(B, 3·tasks, D): how each task's point or axis moves per radian of each free DOF."""
        m = self.model
        parents = (
            world[:, m.offset - 1 : -1]
            if m.offset
            else np.concatenate([np.broadcast_to(np.eye(3), (len(world), 1, 3, 3)), world[:, :-1]], axis=1)
        )
        axes = parents @ m.rest_frames[m.offset :] @ dof_axes(trig)  # (B, n, 3, xyz): world DOF axes
        axes = np.swapaxes(axes, -1, -2)[:, self.dof_joint, self.dof_axis]  # (B, D, 3)
        pivots = position[:, self.dof_path]
        columns = []
        for (_, kind, _, _, mask), end in zip(tasks, ends, strict=True):
            if kind == "position":
                moved = cross(axes, end[:, None] - pivots)
            else:
                moved = LEVER * cross(axes, end[:, None])
            columns.append(np.swapaxes(moved if mask is None else moved * mask, 1, 2))
        return columns[0] if len(columns) == 1 else np.concatenate(columns, axis=1)
