"""Arm IK: position with an OFFSET, swivel angle, orientation constraints, within the joint limits.

The arm is the last three joints its body group lists (shoulder, elbow, wrist, as the original
engine took them); joints between them (twist bones) keep their current rotation. All on the
current pose of the rest of the body, batched over targets.

The analytic solve (the original's HAL step, made exact):

1. The elbow's flexion comes from the law of cosines for the shoulder–wrist distance, by turning
   the forearm about the elbow's hinge.
2. The elbow goes on the circle of its possible positions at the **swivel angle**: 0° hangs it
   down (away from the spine's up direction, spine1 → spine4), measured from there about the
   shoulder → wrist axis in the frame (up, axis × up) as the original did; the right arm uses
   −angle, so equal angles are mirror images.
3. The shoulder turns the arm so that elbow and wrist land there (two-vector alignment).
4. The wrist turns so that each constrained local axis (``NORMAL``, in the original's joint frame)
   points along its ``DIRECTION``; twist the wrist's limits refuse goes to the forearm.

Each joint is kept within its limits, so where a limit cuts the analytic solution short it misses.
Then the **limited refinement** takes over, as the original's iterative step did: damped least
squares over every free DOF of the group (the clavicle too), limits as an active set, the
configured gains, warm-started from the analytic solution (or the previous frame's). Where that
still misses, the swivel angle is searched within the limits — the analytic solution at other
swivels, each refined — and the best is kept. So a target the arm can reach within its limits is
met, and one it cannot gets the closest point the limits allow and its residual.
"""

from __future__ import annotations

from collections.abc import Sequence

import attrs
import numpy as np

from embr_kernel.core import quaternion
from embr_kernel.core.character import Character
from embr_kernel.core.conventions import FORWARD

from .iterative import LEVER, AxisTask, ChainSolver, PositionTask
from .model import ALL, ChainModel, axis_rotation, cross, frame_from, normalised

REACHED = 1e-3  # metres: a constrained point this close to its target is met (else refine)
ALIGNED = np.radians(0.5)  # an orientation this close is met
SEARCH = np.arange(45.0, 360.0, 45.0)  # swivel offsets tried (degrees) where a refined solution still misses
SPREAD = 8  # poses within the limits tried as starts there too
WARM_ITERATIONS = 8  # a re-solve from the last solution: the body moved a little, so a few steps


def _wrap(angle: np.ndarray) -> np.ndarray:
    return (angle + np.pi) % (2 * np.pi) - np.pi


@attrs.frozen(eq=False)
class ArmSolution:
    rotation: np.ndarray  # (B, J, 4) the whole pose's local rotations, the arm's replaced
    position_error: np.ndarray  # (B,) metres between the constrained point and its target
    orientation_error: np.ndarray  # (B,) radians, the largest over the orientation constraints
    swivel: np.ndarray  # (B,) degrees, the swivel angle reached
    #: (B, n, 3) the chain's DOF angles where the refinement made the solution (NaN or None where
    #: the analytic step did): a warm start for the next solve of the same targets.
    angles: np.ndarray | None = None
    #: (B,) whether the limited refinement made the solution (the analytic step alone missed).
    refined: np.ndarray | None = None

    def take(self, rows: np.ndarray) -> ArmSolution:
        return ArmSolution(
            self.rotation[rows],
            self.position_error[rows],
            self.orientation_error[rows],
            self.swivel[rows],
            None if self.angles is None else self.angles[rows],
            None if self.refined is None else self.refined[rows],
        )

    @property
    def error(self) -> np.ndarray:
        """(B,) one residual per target, as the original reported it: metres, orientation errors
        weighed as a 10 cm lever (the refinement's measure)."""
        return self.position_error + LEVER * self.orientation_error


def rodrigues(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotation matrices (B, 3, 3) about unit axes (B, 3) by angles (B,)."""
    x, y, z = axis[:, 0], axis[:, 1], axis[:, 2]
    zero = np.zeros_like(x)
    k = np.stack([np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1), np.stack([-y, x, zero], -1)], -2)
    s, c = np.sin(angle)[:, None, None], np.cos(angle)[:, None, None]
    return np.eye(3) + s * k + (1 - c) * (k @ k)


def between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The shortest rotations (B, 3, 3) taking unit vectors a onto b."""
    a, b = normalised(a), normalised(b)
    axis = cross(a, b)
    s = np.linalg.norm(axis, axis=-1)
    c = np.sum(a * b, axis=-1)
    helper = np.where(np.abs(a[:, :1]) < 0.9, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    axis = np.where((s > 1e-9)[:, None], axis, np.where((c < 0)[:, None], cross(a, helper), [1.0, 0.0, 0.0]))
    return rodrigues(normalised(axis), np.arctan2(s, c))


@attrs.frozen(eq=False)
class _Targets:
    """One batch of what a solve is asked for, as arrays of B rows (the swivel may be None)."""

    rotation: np.ndarray  # (B, J, 4) the current poses
    target: np.ndarray  # (B, 3)
    joint: int  # the constrained joint (skeleton index)
    offset: np.ndarray  # (B, 3) in that joint's EMBR frame
    swivel: np.ndarray | None  # (B,) degrees
    orientations: tuple[tuple[np.ndarray, np.ndarray], ...]  # (wrist axis (B, 3), world direction (B, 3))
    translation: np.ndarray | None  # (B, J, 3)

    def take(self, rows: np.ndarray) -> _Targets:
        return _Targets(
            self.rotation[rows],
            self.target[rows],
            self.joint,
            self.offset[rows],
            None if self.swivel is None else self.swivel[rows],
            tuple((n[rows], d[rows]) for n, d in self.orientations),
            None if self.translation is None else self.translation[rows],
        )


def _missed(solution: ArmSolution) -> np.ndarray:
    return (solution.position_error > REACHED) | (solution.orientation_error > ALIGNED)


def _score(solution: ArmSolution) -> np.ndarray:
    """How good a solution is, position first: a point off its target by more than REACHED
    outweighs any orientation (a hand goes where it is sent, then turns as far as it can)."""
    return 1e3 * np.maximum(solution.position_error - REACHED, 0.0) + solution.error


def _merged(solution: ArmSolution, rows: np.ndarray, part: ArmSolution) -> ArmSolution:
    """``solution`` with its ``rows`` replaced by ``part``'s."""
    fields = {}
    for field in attrs.fields(ArmSolution):
        whole, piece = getattr(solution, field.name), getattr(part, field.name)
        if whole is None or piece is None:  # angles the analytic step did not work out: unknown there
            whole = np.full((len(solution.rotation), *np.shape(piece)[1:]), np.nan) if piece is not None else None
        else:
            whole = np.array(whole)
        if whole is not None:
            whole[rows] = piece
        fields[field.name] = whole
    return ArmSolution(**fields)


class ArmSolver:
    """Prepared once for a character's arm chain; ``solve`` takes batches of targets."""

    def __init__(self, character: Character, group: str):
        chain = character.chains[group]
        listed = character.group(group).joints
        if len(listed) < 3:
            raise ValueError(f"arm group '{group}' lists fewer than three joints (shoulder, elbow, wrist)")
        self.model = ChainModel(character, chain)
        self.character = character
        self.shoulder, self.elbow, self.wrist = (self.model.index(j) for j in listed[-3:])
        self.k = {
            name: self.model.index(j) - self.model.offset
            for name, j in zip(("shoulder", "elbow", "wrist"), listed[-3:], strict=False)
        }
        self._group = group
        self._refiner: ChainSolver | None = None
        self._spread: np.ndarray | None = None
        self.side = -1.0 if chain.swivel and self._is_right(group, character) else 1.0
        #: The skeleton joints a solve changes: the group's chain (the analytic solve turns shoulder
        #: to wrist and keeps the clavicle as it is; the limited refinement may turn it too).
        self.driven = self.model.path[self.model.offset :]
        spine = self._spine = (character.joint("spine1"), character.joint("spine4"))
        on_path = [np.flatnonzero(self.model.path == j) for j in spine]
        self._up_on_path = tuple(int(i[0]) for i in on_path) if all(len(i) for i in on_path) else None

    @property
    def refiner(self) -> ChainSolver:
        """The limited iterative solve of the whole group, where the analytic solution misses
        (made when first needed: most solves never need it)."""
        if self._refiner is None:
            self._refiner = ChainSolver(self.character, self._group, iterations=32, tolerance=REACHED / 4)
        return self._refiner

    @staticmethod
    def _is_right(group: str, character: Character) -> bool:
        side = character.group(group).side
        return side == "right" if side else group.startswith("r")

    def solve(
        self,
        rotation: np.ndarray,
        target: np.ndarray,
        joint: int | None = None,
        offset: np.ndarray | None = None,
        swivel: np.ndarray | None = None,
        orientations: Sequence[tuple[np.ndarray, np.ndarray]] = (),
        translation: np.ndarray | None = None,
        warm: ArmSolution | None = None,
    ) -> ArmSolution:
        """Solve B targets on B current poses.

        ``rotation`` (B, J, 4) local rotations of the whole skeleton (the current pose);
        ``target`` (B, 3) where joint ``joint`` (default: the wrist) plus ``offset`` (B, 3, in that
        joint's EMBR frame) should be; ``swivel`` (B,) degrees or None to keep the current one;
        ``orientations``: (local axis (3,) or (B, 3), world direction (B, 3)) pairs for the wrist;
        ``warm``: an earlier solution of the same targets (a re-solve after the body moved a
        little): where the refinement made it, the refinement goes on from it for a few steps
        (no search); elsewhere the analytic step alone."""
        rotation = np.asarray(rotation, dtype=float)
        batch = len(rotation)
        wanted = _Targets(
            rotation,
            np.broadcast_to(np.asarray(target, dtype=float), (batch, 3)),
            self.model.path[self.wrist] if joint is None else int(joint),
            np.zeros((batch, 3)) if offset is None else np.broadcast_to(np.asarray(offset, float), (batch, 3)),
            None if swivel is None else np.broadcast_to(np.asarray(swivel, float), (batch,)),
            tuple(
                (np.broadcast_to(np.asarray(n, float), (batch, 3)), np.broadcast_to(np.asarray(d, float), (batch, 3)))
                for n, d in orientations
            ),
            None if translation is None else np.asarray(translation, float),
        )
        solution = self._analytic(wanted)
        missing = _missed(solution)
        if warm is not None:  # a re-solve: only what the refinement made refines on
            missing = missing & warm.refined
        missed = np.flatnonzero(missing)
        if not len(missed):
            return solution
        part = wanted.take(missed)
        if warm is not None:  # a re-solve: what was refined refines on from there
            assert warm.angles is not None  # the rows the refinement made carry its angles
            refined = self._refine(part, part.rotation, warm.angles[missed], WARM_ITERATIONS)
        else:
            m = self.model
            start = m.angles_from_local(ALL, m.path_locals(solution.rotation[missed])[:, m.offset :])
            refined = self._search(part, self._refine(part, solution.rotation[missed], start))
        better = _score(refined) < _score(solution)[missed]  # (a refinement never makes a solution worse)
        return _merged(solution, missed[better], refined.take(better))

    def _analytic(self, wanted: _Targets, with_angles: bool = False) -> ArmSolution:
        """The analytic step; ``with_angles``: also its DOF angles (a refinement's start)."""
        m = self.model
        rotation, target, offset, swivel, orientations = (
            wanted.rotation,
            wanted.target,
            wanted.offset,
            wanted.swivel,
            wanted.orientations,
        )
        batch = len(rotation)
        joint_p = m.index(wanted.joint)
        locals_ = m.path_locals(rotation)
        translation = None if wanted.translation is None else wanted.translation[:, m.path]
        fixed = m.world(locals_, translation)  # above the shoulder nothing moves
        up = self._up(rotation, fixed, wanted.translation)
        w = self.wrist
        # A point off the wrist moves with the hand, so where the wrist must go depends on the
        # solution: a few passes, each aiming the wrist with the lever the last one left.
        passes = 1 if joint_p == w and not np.any(offset) else 8
        previous = np.full(batch, np.inf)
        for attempt in range(passes + 1):
            world, position = self._fk(locals_, translation, fixed)
            reached = position[:, joint_p] + (m.embr_world(world, joint_p) @ offset[..., None])[..., 0]
            miss = np.linalg.norm(reached - target, axis=-1)
            if attempt == passes or (attempt and np.all((miss < 1e-6) | (previous - miss < 1e-7))):
                break
            previous = miss
            current = m.embr_world(world, w)
            hand = self._oriented(current, orientations) if orientations else current
            lever = hand @ np.swapaxes(current, 1, 2) @ (reached - position[:, w])[..., None]
            locals_ = self._place(locals_, target - lever[..., 0], swivel, up, translation, fixed)
            if orientations:
                locals_ = self._orient(locals_, orientations, translation, fixed)
        out = np.array(rotation)
        out[:, m.path[self.shoulder :]] = quaternion.from_matrix(locals_[:, self.shoulder :])
        angles = m.angles_from_local(ALL, locals_[:, m.offset :]) if with_angles else None
        return ArmSolution(
            out,
            miss,
            self._misaligned(world, orientations),
            self.swivel_of(position, up),
            angles,
            np.zeros(batch, bool),
        )

    def _misaligned(self, world, orientations) -> np.ndarray:
        """(B,) radians: the largest angle between a constrained wrist axis and its direction."""
        hand = self.model.embr_world(world, self.wrist)
        errors = np.zeros(len(world))
        for normal, direction in orientations:
            axis = np.einsum("bij,bj->bi", hand, normal)
            cos = np.sum(normalised(axis) * normalised(direction), axis=-1)
            errors = np.maximum(errors, np.arccos(np.clip(cos, -1, 1)))
        return errors

    def _refine(
        self, wanted: _Targets, rotation: np.ndarray, start: np.ndarray, iterations: int | None = None
    ) -> ArmSolution:
        """The limited iterative solve of every free DOF of the group from DOF angles ``start``."""
        m = self.model
        wrist = int(m.path[self.wrist])
        tasks: list[PositionTask | AxisTask] = [PositionTask(wanted.joint, wanted.target, wanted.offset)]
        tasks += [AxisTask(wrist, normal, direction) for normal, direction in wanted.orientations]
        solved = self.refiner.solve(rotation, tasks, warm=start, translation=wanted.translation, iterations=iterations)
        translation = None if wanted.translation is None else wanted.translation[:, m.path]
        world, position = m.world(m.path_locals(solved.rotation), translation)
        joint_p = m.index(wanted.joint)
        reached = position[:, joint_p] + (m.embr_world(world, joint_p) @ wanted.offset[..., None])[..., 0]
        up = self._up(solved.rotation, (world, position), wanted.translation)
        return ArmSolution(
            solved.rotation,
            np.linalg.norm(reached - wanted.target, axis=-1),
            self._misaligned(world, wanted.orientations),
            self.swivel_of(position, up),
            solved.angles,
            np.ones(len(solved.angles), bool),
        )

    def _search(self, wanted: _Targets, refined: ArmSolution) -> ArmSolution:
        """Where the refined solution still misses: refine again from other starts, all in one
        batch — the analytic solution at other swivel angles, and a fixed spread of poses within
        the limits (local minima at a limit are where damped least squares gets stuck) — and keep
        the best (the first refinement on a tie)."""
        missed = np.flatnonzero(_missed(refined))
        if not len(missed):
            return refined
        part = wanted.take(missed)
        count = len(missed)
        base = part.swivel if part.swivel is not None else refined.swivel[missed]
        swivelled = part.take(np.tile(np.arange(count), len(SEARCH)))
        turned = self._analytic(
            attrs.evolve(swivelled, swivel=np.repeat(SEARCH, count) + np.tile(base, len(SEARCH))), with_angles=True
        )
        assert turned.angles is not None  # asked for with_angles
        spread = self.spread
        starts = np.concatenate([turned.angles, np.repeat(spread, count, axis=0)])
        rows = np.concatenate([np.tile(np.arange(count), len(SEARCH)), np.tile(np.arange(count), len(spread))])
        rotation = np.concatenate([turned.rotation, part.rotation[rows[len(turned.angles) :]]])
        found = self._refine(part.take(rows), rotation, starts)
        tries = len(SEARCH) + len(spread)
        score = np.concatenate([_score(refined)[missed, None], _score(found).reshape(tries, count).T], axis=1)
        best = np.argmin(score - 1e-6 * (np.arange(tries + 1) == 0), axis=1)  # the refined one on a tie
        pick = np.flatnonzero(best > 0)
        if not len(pick):
            return refined
        return _merged(refined, missed[pick], found.take((best[pick] - 1) * count + pick))

    @property
    def spread(self) -> np.ndarray:
        """(S, n, 3) fixed starting poses for the search: the middle of every range and poses
        spread within the limits (the same every run: solutions are deterministic)."""
        if self._spread is None:
            m = self.model
            fractions = np.random.default_rng(0).uniform(size=(SPREAD - 1, *m.low.shape))
            self._spread = m.low + (m.high - m.low) * np.concatenate([np.full((1, *m.low.shape), 0.5), fractions])
        return self._spread

    # -- steps --------------------------------------------------------------------------------------
    def _fk(self, locals_, translation, fixed):
        """World rotations and positions along the path; only the shoulder and below change."""
        return self.model.world(locals_, translation, prefix=fixed, start=self.shoulder)

    def up(self, rotation: np.ndarray, translation: np.ndarray | None = None) -> np.ndarray:
        """The spine's up direction (spine1 → spine4) in poses (B, J, 4): what swivel 0 hangs from."""
        position = self.character.skeleton.world(rotation, translation)[0]
        return normalised(position[:, self._spine[1]] - position[:, self._spine[0]])

    def _up(self, rotation, fixed, translation):
        """:meth:`up`, read off the arm's own path where both spine joints lie on it."""
        if self._up_on_path is not None:
            low, high = self._up_on_path
            return normalised(fixed[1][:, high] - fixed[1][:, low])
        return self.up(rotation, translation)

    def _place(self, locals_, wrist_target, swivel, up, translation, fixed, pole=None):
        m = self.model
        s, e, w = self.shoulder, self.elbow, self.wrist
        world, position = self._fk(locals_, translation, fixed)
        reach = wrist_target - position[:, s]
        # 1. elbow flexion: turn the forearm about the elbow's flexion axis (its EMBR Z) until the
        #    shoulder–wrist distance is the one the target needs (law of cosines, solved exactly)
        k = self.k["elbow"]
        angles = m.angles_from_local(k, locals_[:, e])
        hinge = (world[:, e - 1] @ m.rest_local[e] @ m.frames[e] @ axis_rotation(0, angles[:, 0]))[:, :, 2]
        upper = position[:, e] - position[:, s]
        fore = position[:, w] - position[:, e]
        along = np.sum(fore * hinge, -1, keepdims=True) * hinge
        across = fore - along
        a = np.sum(upper * along, -1)
        b = np.sum(upper * across, -1)
        c = np.sum(upper * cross(hinge, across), -1)
        l1, l2 = np.linalg.norm(upper, axis=-1), np.linalg.norm(fore, axis=-1)
        distance = np.linalg.norm(reach, axis=-1)
        wanted = (distance**2 - l1**2 - l2**2) / 2 - a
        amplitude = np.hypot(b, c)
        base = np.arctan2(c, b)
        spread = np.arccos(np.clip(wanted / np.maximum(amplitude, 1e-12), -1.0, 1.0))
        candidates = np.stack([angles[:, 2] + _wrap(base + spread), angles[:, 2] + _wrap(base - spread)], -1)
        lower, upper_limit = (m.lower[k, 2], m.upper[k, 2]) if m.free[k, 2] else (0.0, 0.0)
        clamped = np.clip(candidates, lower, upper_limit)
        miss = np.abs(clamped - candidates) + 1e-6 * np.abs(candidates - angles[:, 2:3])
        angles[:, 2] = np.take_along_axis(clamped, np.argmin(miss, -1)[:, None], -1)[:, 0]
        locals_ = locals_.copy()
        locals_[:, e] = m.local_from_angles(k, m.clamp(k, angles))
        # 2. the elbow's place on its circle about the shoulder–wrist axis
        world, position = self._fk(locals_, translation, fixed)
        upper = position[:, e] - position[:, s]
        arm = position[:, w] - position[:, s]
        l1, distance = np.linalg.norm(upper, axis=-1), np.linalg.norm(arm, axis=-1)
        l2 = np.linalg.norm(position[:, w] - position[:, e], axis=-1)
        axis = normalised(reach, normalised(arm))
        along = (l1**2 - l2**2 + distance**2) / (2 * np.maximum(distance, 1e-9))
        radius = np.sqrt(np.maximum(l1**2 - along**2, 0.0))
        now = normalised(arm)
        radial_now = normalised(upper - np.sum(upper * now, -1, keepdims=True) * now)
        if pole is not None:  # bend toward a direction (a knee forward)
            radial = normalised(pole - np.sum(pole * axis, -1, keepdims=True) * axis, radial_now)
        elif swivel is None:  # no swivel given: carry the current elbow plane along the shortest turn
            radial = np.einsum("bij,bj->bi", between(now, axis), radial_now)
        else:
            x, y = self._swivel_frame(axis, up)
            angle = np.radians(np.broadcast_to(np.asarray(swivel, float), (len(axis),))) * self.side
            radial = -(np.cos(angle)[:, None] * x + np.sin(angle)[:, None] * y)
        elbow_target = position[:, s] + along[:, None] * axis + radius[:, None] * radial
        wrist_goal = position[:, s] + distance[:, None] * axis
        # 3. the shoulder turns the arm onto them
        current_frame = frame_from(upper, arm)
        goal_frame = frame_from(elbow_target - position[:, s], wrist_goal - position[:, s])
        turn = goal_frame @ np.swapaxes(current_frame, 1, 2)
        k = self.k["shoulder"]
        local = np.swapaxes(world[:, s - 1], 1, 2) @ turn @ world[:, s]
        locals_[:, s] = m.local_from_angles(k, m.clamp(k, m.angles_from_local(k, local)))
        return locals_

    def _swivel_frame(self, axis, up):
        """(x, y) of the swivel frame: x = up ⟂ axis (or forward where up ∥ axis), y = axis × x."""
        x = up - np.sum(up * axis, -1, keepdims=True) * axis
        forward = np.array([0.0, -1.0, 0.0])
        fallback = forward - np.sum(forward * axis, -1, keepdims=True) * axis
        x = normalised(x, normalised(fallback))
        return x, cross(axis, x)

    def _oriented(self, hand, orientations):
        """The wrist's EMBR frame (B, 3, 3) turned to meet the orientation constraints."""
        batch = len(hand)
        pairs = [
            (
                np.einsum("bij,bj->bi", hand, np.broadcast_to(np.asarray(n, float), (batch, 3))),
                normalised(np.broadcast_to(np.asarray(dv, float), (batch, 3))),
            )
            for n, dv in orientations
        ]
        if len(pairs) == 1:
            return between(pairs[0][0], pairs[0][1]) @ hand
        (a1, d1), (a2, d2) = pairs[:2]
        return frame_from(d1, d2) @ np.swapaxes(frame_from(a1, a2), 1, 2) @ hand

    def _orient(self, locals_, orientations, translation, fixed):
        """Turn the wrist to meet the orientation constraints, sharing the twist about the forearm
        between the forearm and the wrist so that both stay within their limits."""
        m = self.model
        e, w = self.elbow, self.wrist
        kw, ke = self.k["wrist"], self.k["elbow"]
        world, _ = self._fk(locals_, translation, fixed)
        goal = self._oriented(m.embr_world(world, w), orientations) @ m.frames[w].T  # wrist world rotation
        elbow = m.angles_from_local(ke, locals_[:, e])
        if m.free[ke, 1]:
            wrist = m.angles_from_local(kw, np.swapaxes(world[:, w - 1], 1, 2) @ goal)
            excess = wrist[:, 1] - m.clamp(kw, wrist)[:, 1]  # twist the wrist cannot take: to the forearm
            guess = np.clip(elbow[:, 1] + excess, m.lower[ke, 1], m.upper[ke, 1])
            best, cost = self._best_twist(locals_, world, goal, elbow, np.stack([elbow[:, 1], guess], 1))
            hard = np.flatnonzero(cost > 1e-9)  # the guess does not fit: search the forearm's range
            if len(hard):
                coarse = np.linspace(m.lower[ke, 1], m.upper[ke, 1], 25)
                rows = (locals_[hard], world[hard], goal[hard], elbow[hard])
                found, _ = self._best_twist(*rows, np.repeat(coarse[None], len(hard), 0))
                step = coarse[1] - coarse[0]
                fine = np.clip(found[:, None] + np.linspace(-step, step, 17)[None], m.lower[ke, 1], m.upper[ke, 1])
                best[hard], _ = self._best_twist(*rows, fine)
            elbow[:, 1] = best
            locals_ = locals_.copy()
            locals_[:, e] = m.local_from_angles(ke, m.clamp(ke, elbow))
            world, _ = self._fk(locals_, translation, fixed)
        local = np.swapaxes(world[:, w - 1], 1, 2) @ goal
        locals_ = locals_.copy()
        locals_[:, w] = m.local_from_angles(kw, m.clamp(kw, m.angles_from_local(kw, local)))
        return locals_

    def _best_twist(self, locals_, world, goal, elbow, twists):
        """Of candidate forearm twists (B, T), the one needing the least wrist-limit violation
        (then the least change)."""
        m = self.model
        e, w = self.elbow, self.wrist
        kw, ke = self.k["wrist"], self.k["elbow"]
        batch, count = twists.shape
        angles = np.repeat(elbow[:, None], count, 1)
        angles[..., 1] = twists
        parent = np.repeat(world[:, e - 1, None], count, 1)
        chain = m.local_from_angles(ke, m.clamp(ke, angles.reshape(-1, 3))).reshape(batch, count, 3, 3)
        current = parent @ chain
        for p in range(e + 1, w):  # the twist bones between forearm and wrist keep their rotations
            current = current @ locals_[:, p, None]
        local = np.swapaxes(current, -1, -2) @ goal[:, None]
        wrist = m.angles_from_local(kw, local.reshape(-1, 3, 3)).reshape(batch, count, 3)
        violation = m.violation(kw, wrist)
        choice = np.argmin(violation + 1e-3 * np.abs(twists - elbow[:, 1:2]), 1)[:, None]
        return (np.take_along_axis(twists, choice, 1)[:, 0], np.take_along_axis(violation, choice, 1)[:, 0])

    def swivel_of(self, position, up) -> np.ndarray:
        """The swivel angle (degrees, this arm's sign) of solved positions along the path."""
        s, e, w = self.shoulder, self.elbow, self.wrist
        axis = normalised(position[:, w] - position[:, s])
        upper = position[:, e] - position[:, s]
        radial = normalised(upper - np.sum(upper * axis, -1, keepdims=True) * axis)
        x, y = self._swivel_frame(axis, up)
        return np.degrees(np.arctan2(np.sum(-radial * y, -1), np.sum(-radial * x, -1))) * self.side


class LegSolver(ArmSolver):
    """Two-bone leg IK (hip, knee, ankle: the last three joints of the leg group) with the knee bent
    forward and the foot kept as it is in the world: a planted foot while the body above it moves."""

    def solve_planted(
        self,
        rotation: np.ndarray,
        ankle: np.ndarray,
        foot_world: np.ndarray,
        translation: np.ndarray | None = None,
        pole: np.ndarray | None = None,
    ) -> ArmSolution:
        """Put the ankle at ``ankle`` (B, 3) with the foot's world rotation ``foot_world`` (B, 3, 3);
        the knee bends toward ``pole`` (B, 3; default: the root's forward)."""
        m = self.model
        rotation = np.asarray(rotation, dtype=float)
        path_translation = None if translation is None else np.asarray(translation, float)[:, m.path]
        locals_ = m.path_locals(rotation)
        fixed = m.world(locals_, path_translation)
        if pole is None:
            pole = fixed[0][:, 0] @ m.rest_local[0].T @ FORWARD  # agent forward, turned as the root is
        # the knee bends toward the pole: no swivel, so the spine's up (a whole-body FK) is not needed
        locals_ = self._place(locals_, np.asarray(ankle, float), None, None, path_translation, fixed, pole=pole)
        world, position = self._fk(locals_, path_translation, fixed)
        k = self.k["wrist"]
        local = np.swapaxes(world[:, self.wrist - 1], 1, 2) @ foot_world
        locals_[:, self.wrist] = m.local_from_angles(k, m.clamp(k, m.angles_from_local(k, local)))
        world, position = self._fk(locals_, path_translation, fixed)
        out = np.array(rotation)
        out[:, m.path[self.shoulder :]] = quaternion.from_matrix(locals_[:, self.shoulder :])
        batch = len(out)
        frame = foot_world @ m.frames[self.wrist]  # the foot's wanted EMBR frame
        axes = tuple((np.broadcast_to(np.eye(3)[a], (batch, 3)), frame[:, :, a]) for a in (1, 2))
        angles = m.angles_from_local(ALL, locals_[:, m.offset :])
        solution = ArmSolution(
            out,
            np.linalg.norm(position[:, self.wrist] - ankle, axis=-1),
            self._misaligned(world, axes),
            np.zeros(batch),
            angles,
            np.zeros(batch, bool),
        )
        missed = np.flatnonzero(_missed(solution))
        if not len(missed):
            return solution
        # a limit cut the analytic solution short: refine within the limits, keep the better
        wanted = _Targets(
            rotation,
            np.asarray(ankle, float),
            int(m.path[self.wrist]),
            np.zeros((batch, 3)),
            None,
            axes,
            None if translation is None else np.asarray(translation, float),
        )
        refined = self._refine(wanted.take(missed), out[missed], angles[missed])
        better = _score(refined) < _score(solution)[missed]
        return _merged(solution, missed[better], attrs.evolve(refined.take(better), swivel=np.zeros(better.sum())))
