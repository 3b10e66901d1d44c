"""The skeletal actuator: a body group's key poses over a sequence, interpolated in quaternion space.

Each key is made of the group's constraints in one key pose: ``POSITION_CONSTRAINT`` (a joint plus
an ``OFFSET`` reaching a target), ``ORIENTATION_CONSTRAINT`` (a local axis along a direction),
``SWIVEL_CONSTRAINT`` (the elbow's angle about the shoulder–wrist axis), ``LOOK_AT_CONSTRAINT`` (a
head group, with the eyes, or the eyes alone) and ``POSE_TARGET`` (a stored pose, weighed against
the rest pose by ``INFLUENCE``). The key poses are solved together, batched, with the solver the
character's configuration assigns to the group (``embr_kinematics.solver_for``), on the pose the
rest of the body has when the segment starts — and solved again whenever the joints above the
group have moved since by more than :data:`MOVED` (spine bent by another gesture, breathing, idle
sway), so a hand stays on its target (within about 3 mm under the default idle motion).
The keys are then interpolated from the group's pose at activation: TCB squad, slerp or linear
(:class:`embr_kernel.engine.RotationKeys`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

import numpy as np
from embr_kinematics import (
    LEVER,
    ArmSolution,
    ArmSolver,
    AxisTask,
    ChainSolution,
    ChainSolver,
    LookAtSolver,
    PositionTask,
    solver_for,
)

import embr_kernel as embr
from embr_kernel import Channel, Pose, RotationKeys
from embr_kernel.contracts.actuator import ActuatorRequest, KeyTarget
from embr_kernel.core import description as d
from embr_kernel.core import quaternion
from embr_kernel.core.errors import EmbrError

from . import root

S = TypeVar("S")

MOVED = 1e-3  # how far (quaternion components, metres) the joints above may move before a re-solve: 0.1°, 1 mm


class KeyPoses:
    """The actuator: rotations of the joints a group's key poses move."""

    channel = Channel.ROTATION

    def __init__(self, request: ActuatorRequest):
        character = self.character = request.character
        if request.body_group is None:  # the engine sends every key-pose track with its group
            raise EmbrError("the skeletal actuator moves a body group: the request names none")
        self.group = request.body_group
        self.key_targets = request.keys
        self.method, self.tcb = request.interpolation, request.tcb
        skeleton = character.skeleton
        group_joints = set(character.group(self.group).joints)
        self.poses: list[list[tuple[np.ndarray, np.ndarray]]] = []  # per key: (joints, rotations) of its POSE_TARGETs
        #: The group's solvers, made when a key first needs them: its IK, its look-at, the eyes'.
        self.ik: ArmSolver | ChainSolver | None = None
        self.look_at: LookAtSolver | None = None
        self.eyes: LookAtSolver | None = None
        driven: set[int] = set()
        rest = character.rest_pose().rotation
        for key in request.keys:
            targets = []
            for c in key.constraints:
                if isinstance(c, d.PoseTarget):
                    stored = character.pose(c.pose)
                    pairs = [
                        (j, r)
                        for j, r in zip(skeleton.indices(stored.joint_names), stored.rotation, strict=True)
                        if j in group_joints
                    ]
                    if pairs:
                        joints = np.array([j for j, _ in pairs])
                        rotations = quaternion.slerp(rest[joints], np.array([r for _, r in pairs]), c.influence)
                        targets.append((joints, rotations))
                        driven.update(joints.tolist())
                elif isinstance(c, d.LookAtConstraint):
                    if self.look_at is None:
                        self.look_at = self._made(lambda: LookAtSolver(character, self.group))
                    if (
                        self.eyes is None
                        and self.group != "eyes"
                        and any(g in character.chains for g in ("leye", "reye"))
                    ):
                        self.eyes = self._made(lambda: LookAtSolver(character, "eyes"))
                else:
                    if self.ik is None:
                        solver = self._made(lambda: solver_for(character, self.group))
                        if isinstance(solver, LookAtSolver):
                            raise EmbrError(f"body group '{self.group}' only aims: give it a LOOK_AT_CONSTRAINT")
                        self.ik = solver
                    self._check_joint(self.ik, c)
            self.poses.append(targets)
        solvers = [s for s in (self.ik, self.look_at, self.eyes) if s is not None]
        for solver in solvers:
            driven.update(np.asarray(solver.driven).tolist())
        if not driven:
            raise EmbrError(f"body group '{self.group}': its key poses move no joint of this character")
        self.indices = np.array(sorted(driven))  # the skeleton lists parents first
        self.kinematic = bool(solvers)
        root = int(np.flatnonzero(skeleton.parents < 0)[0])
        paths = [skeleton.chain(root, int(j)) for j in self.indices]
        self.watched = np.array(sorted({a for path in paths for a in path[:-1]} - driven), dtype=int)
        self.depth = min(len(path) for path in paths)
        self._seen: tuple[np.ndarray, np.ndarray] | None = None  # the watched rotations and root at the last solve
        self._start: np.ndarray | None = None
        self.keys: RotationKeys | None = None
        #: Per key: what its solve left unmet (metres; orientations and look-ats weighed as a 10 cm
        #: lever), as of the last solve; reported with the key's feedback.
        self.errors = np.zeros(len(self.key_targets))
        self._warm: dict[tuple, ArmSolution] = {}  # an arm batch's last solution: where its re-solve starts

    def _check_joint(self, solver: ArmSolver | ChainSolver, constraint: object) -> None:
        """A constrained joint must lie on the group's chain (it is what the chain moves)."""
        name = getattr(constraint, "joint", None)
        if name is None:
            return
        joint = self.character.joint(name)
        if joint not in solver.model.path:
            raise EmbrError(
                f"joint '{name}' is not on body group '{self.group}' (its chain: "
                f"{', '.join(self.character.skeleton.joint_names[j] for j in solver.model.joints)})"
            )

    def _made(self, make: Callable[[], S]) -> S:
        """A solver for the group; the character's configuration refusing it is the script's error."""
        try:
            return make()
        except (KeyError, ValueError) as error:
            message = error.args[0] if error.args else str(error)
            raise EmbrError(f"body group '{self.group}': {message}") from None

    # -- the actuator contract ----------------------------------------------------------------------
    def begin(self, pose: Pose) -> None:
        self._start = pose.rotation[self.indices].copy()
        self._solve(pose)

    def sample(self, u: float, pose: Pose) -> np.ndarray:
        if self.keys is None:
            raise RuntimeError("KeyPoses.sample() before begin()")
        if self.kinematic and self._moved(pose):
            self._solve(pose)
        return self.keys.sample(u)

    def residual(self, u: float) -> float | None:
        """What the last solve left unmet at the key reached at progress ``u`` (None: no key there)."""
        errors = [e for key, e in zip(self.key_targets, self.errors, strict=True) if abs(key.at - u) < 1e-6]
        return float(max(errors)) if errors else None

    # -- solving ------------------------------------------------------------------------------------
    def _state(self, pose: Pose) -> tuple[np.ndarray, np.ndarray]:
        return pose.rotation[self.watched], pose.translation[0].copy()

    def _moved(self, pose: Pose) -> bool:
        if self._seen is None:
            return True
        rotation, root = self._seen
        return bool(
            np.abs(pose.rotation[self.watched] - rotation).max(initial=0.0) > MOVED
            or np.abs(pose.translation[0] - root).max() > MOVED
        )

    def _solve(self, pose: Pose) -> None:
        """Every key's rotations on ``pose`` (batched per kind of constraint set), then the spline."""
        count = len(self.key_targets)
        rotation = np.repeat(pose.rotation[None], count, axis=0)
        translation = np.repeat(pose.translation[None], count, axis=0)
        for k, targets in enumerate(self.poses):
            for joints, stored in targets:
                rotation[k, joints] = stored
        self.errors = np.zeros(count)
        if self.ik is not None:
            self._solve_ik(self.ik, rotation, translation)
        if self.look_at is not None:
            self._look(self.look_at, rotation, translation)
        if self.eyes is not None:
            self._look(self.eyes, rotation, translation)
        assert self._start is not None  # begin() sets it before the first solve
        times, values, warps, tcb = [0.0], [self._start], [], [self.tcb]
        for key, solved in zip(self.key_targets, rotation[:, self.indices], strict=True):
            times.append(key.at)
            values.append(solved)
            warps.append(key.warp)
            tcb.append(key.tcb or self.tcb)  # a nucleus's spline parameters at its keys
            if key.held_until > key.at:
                times.append(key.held_until)
                values.append(solved)
                warps.append(None)
                tcb.append(tcb[-1])
        self.keys = RotationKeys(times, np.stack(values), self.method, np.array(tcb), warps)
        self._seen = self._state(pose)

    def _look(self, solver: LookAtSolver, rotation, translation) -> None:
        rows = [k for k, key in enumerate(self.key_targets) if _first(key, d.LookAtConstraint)]
        if rows:
            target = np.array([_first(self.key_targets[k], d.LookAtConstraint).target for k in rows])
            solved = solver.solve(rotation[rows], target, translation[rows])
            rotation[rows] = solved.rotation
            self.errors[rows] = np.maximum(self.errors[rows], LEVER * solved.error)

    def _solve_ik(self, solver: ArmSolver | ChainSolver, rotation: np.ndarray, translation: np.ndarray) -> None:
        batches: dict[tuple, list[int]] = {}
        for k, key in enumerate(self.key_targets):
            signature = _signature(key)
            if signature is not None:
                batches.setdefault(signature, []).append(k)
        for signature, rows in batches.items():
            keys = [self.key_targets[k] for k in rows]
            solved: ArmSolution | ChainSolution | None
            if isinstance(solver, ArmSolver):
                solved = self._arm(solver, keys, rotation[rows], translation[rows], signature)
                self._warm[signature] = solved
            else:
                solved = self._chain(solver, keys, rotation[rows], translation[rows])
            if solved is not None:
                rotation[rows] = solved.rotation
                self.errors[rows] = solved.error

    def _arm(self, solver: ArmSolver, keys, rotation, translation, signature) -> ArmSolution:
        character = self.character
        positions = [_first(k, d.PositionConstraint) for k in keys]
        joint = character.joint(positions[0].joint) if positions[0] else None
        if positions[0]:
            target = np.array([p.target for p in positions])
            offset = np.array([p.offset for p in positions])
        else:  # orientation or swivel only: the wrist stays where it is
            world = character.skeleton.world(rotation, translation)[0]
            target, offset = world[:, solver.model.path[solver.wrist]], None
        swivels = [_first(k, d.SwivelConstraint) for k in keys]
        swivel = np.array([s.angle for s in swivels]) if swivels[0] else None
        orientations = []
        for i in range(signature[2]):
            chosen = [[c for c in k.constraints if isinstance(c, d.OrientationConstraint)][i] for k in keys]
            orientations.append((np.array(chosen[0].normal), np.array([c.direction for c in chosen])))
        return solver.solve(
            rotation,
            target,
            joint=joint,
            offset=offset,
            swivel=swivel,
            orientations=orientations,
            translation=translation,
            warm=self._warm.get(signature),
        )

    def _chain(self, solver: ChainSolver, keys, rotation, translation) -> ChainSolution | None:
        character = self.character
        listed = [_ik(k) for k in keys]  # the same kinds, joints and normals in each (the signature)
        tasks: list[PositionTask | AxisTask] = []
        for i, c in enumerate(listed[0]):
            values = [constraints[i] for constraints in listed]
            if isinstance(c, d.PositionConstraint):
                tasks.append(
                    PositionTask(
                        character.joint(c.joint),
                        np.array([v.target for v in values]),
                        np.array([v.offset for v in values]),
                    )
                )
            elif isinstance(c, d.OrientationConstraint):
                tasks.append(
                    AxisTask(character.joint(c.joint), np.array(c.normal), np.array([v.direction for v in values]))
                )
        return solver.solve(rotation, tasks, translation=translation) if tasks else None


def _first(key: KeyTarget, kind):
    return next((c for c in key.constraints if isinstance(c, kind)), None)


def _ik(key: KeyTarget) -> list:
    return [
        c for c in key.constraints if isinstance(c, (d.PositionConstraint, d.OrientationConstraint, d.SwivelConstraint))
    ]


def _signature(key: KeyTarget) -> tuple | None:
    """What a batch of keys must share: the constrained joints, normals and which kinds appear."""
    ik = _ik(key)
    if not ik:
        return None
    position = _first(key, d.PositionConstraint)
    orientations = [c for c in ik if isinstance(c, d.OrientationConstraint)]
    return (
        position.joint if position else None,
        _first(key, d.SwivelConstraint) is not None,
        len(orientations),
        tuple((type(c).__name__, getattr(c, "joint", None), getattr(c, "normal", None)) for c in ik),
    )


def create(request: ActuatorRequest) -> list[KeyPoses]:
    return [KeyPoses(request)]


SKELETAL = embr.ActuatorType(
    name="skeletal",
    channel=Channel.ROTATION,
    constraint_kinds=(
        "POSITION_CONSTRAINT",
        "ORIENTATION_CONSTRAINT",
        "SWIVEL_CONSTRAINT",
        "LOOK_AT_CONSTRAINT",
        "POSE_TARGET",
    ),
    create=create,
    description="a body group's key poses (IK, look-at, stored poses) solved on the current pose, interpolated",
)


ROOT = embr.ActuatorType(
    name="root",
    channel=Channel.ROTATION,
    constraint_kinds=("ROOT_CONSTRAINT",),
    create=root.create,
    description="where the whole body stands (ROOT_CONSTRAINT): the pelvis moved, turned, leant; the legs on "
    "planted feet, or walking there in procedural steps",
)


@embr.hookimpl
def register_actuators(register):
    register(SKELETAL)
    register(ROOT)
