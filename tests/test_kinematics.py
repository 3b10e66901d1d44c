"""Inverse kinematics on the default character: the corpus's rest and unreachable targets, swivel,
orientation in the original's joint frames, look-at, limited chains, legs, batching, limits."""

import attrs
import numpy as np
import pytest

from embr_kernel import Kernel

from .conftest import run_embr

kinematics = pytest.importorskip("embr_kinematics", reason="embr-kinematics is not installed")
pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")

from embr_kinematics import ArmSolver, AxisTask, ChainSolver, LegSolver, LookAtSolver, PositionTask, solver_for
from embr_kinematics.model import ALL, ChainModel

Y_AXIS = np.array([0.0, 1.0, 0.0])


@pytest.fixture(scope="module")
def amber():
    return Kernel().character("Amber")


@pytest.fixture(scope="module")
def rest(amber):
    return amber.rest_pose().rotation[None]


def positions(amber, rotation, translation=None):
    return amber.skeleton.world(rotation[0], None if translation is None else translation[0])[0]


def flexion(amber, at, side):
    """Degrees the elbow is bent (0 = straight)."""
    shoulder, elbow, wrist = (at[amber.joint(f"{side}{j}")] for j in ("humerus", "radius", "hand"))
    upper, fore = elbow - shoulder, wrist - elbow
    return np.degrees(np.arccos(np.dot(upper, fore) / np.linalg.norm(upper) / np.linalg.norm(fore)))


def within_limits(model: ChainModel, rotation) -> bool:
    angles = model.angles_from_local(ALL, model.path_locals(rotation)[:, model.offset :])
    return bool(np.all(angles >= model.low - 1e-6) and np.all(angles <= model.high + 1e-6))


def test_the_configuration_assigns_each_chain_its_solver(amber):
    assert isinstance(solver_for(amber, "rarm"), ArmSolver) and amber.chains["rarm"].swivel
    assert isinstance(solver_for(amber, "lleg"), LegSolver)
    assert isinstance(solver_for(amber, "spine"), ChainSolver)
    assert isinstance(solver_for(amber, "leye"), LookAtSolver)
    # the assignment is data: the same group configured iterative gets the iterative solver
    chains = dict(amber.chains, rarm=attrs.evolve(amber.chains["rarm"], solver="iterative"))
    assert isinstance(solver_for(attrs.evolve(amber, chains=chains), "rarm"), ChainSolver)


@pytest.mark.parametrize(
    "side, target", [("r", (-0.25, 0, 0)), ("l", (0.25, 0, 0)), ("r", (-0.2, -0.03, 0.02)), ("l", (0.2, -0.03, 0.02))]
)
def test_the_corpus_rest_targets_hang_the_hands_at_the_sides(amber, rest, side, target):
    solver = ArmSolver(amber, f"{side}arm")
    result = solver.solve(rest, np.array([target]))
    at = positions(amber, result.rotation)
    assert flexion(amber, at, side) < 30
    assert at[amber.joint(f"{side}hand")][2] < at[amber.joint(f"{side}humerus")][2] - 0.3
    assert result.position_error[0] < 0.03  # the targets were written for Amber's slightly longer arms


@pytest.mark.parametrize("side, target", [("r", (-0.3, -0.2, -0.4)), ("l", (0.3, -0.2, -0.4))])
def test_an_unreachable_target_stretches_the_arm_toward_it_and_reports_the_residual(amber, rest, side, target):
    solver = ArmSolver(amber, f"{side}arm")
    result = solver.solve(rest, np.array([target]))
    at = positions(amber, result.rotation)
    shoulder, wrist = at[amber.joint(f"{side}humerus")], at[amber.joint(f"{side}hand")]
    reach = np.linalg.norm(wrist - shoulder)
    assert flexion(amber, at, side) < 10  # stretched, as far as the elbow's limits allow
    toward = (np.array(target) - shoulder) / np.linalg.norm(np.array(target) - shoulder)
    assert np.dot((wrist - shoulder) / reach, toward) > np.cos(np.radians(3))
    assert result.position_error[0] == pytest.approx(np.linalg.norm(np.array(target) - wrist), abs=1e-6)
    assert result.position_error[0] > 0.1 and not np.isnan(result.rotation).any()


def test_the_swivel_angle_puts_the_elbow_and_the_right_arm_mirrors_it(amber, rest):
    target = {"r": np.array([[-0.25, -0.25, 0.25]]), "l": np.array([[0.25, -0.25, 0.25]])}
    elbows = {}
    for side in "rl":
        solver = ArmSolver(amber, f"{side}arm")
        down = solver.solve(rest, target[side], swivel=np.array([0.0]))
        out = solver.solve(rest, target[side], swivel=np.array([60.0]))
        assert abs(out.swivel[0] - 60) < 0.01 and down.position_error[0] < 1e-4 and out.position_error[0] < 1e-4
        low, raised = (positions(amber, r.rotation)[amber.joint(f"{side}radius")] for r in (down, out))
        assert raised[2] > low[2] + 0.03  # the elbow comes up
        elbows[side] = raised
    assert elbows["r"][0] == pytest.approx(-elbows["l"][0], abs=0.02)  # equal angles, mirror images
    assert np.sign(elbows["r"][0]) == -np.sign(elbows["l"][0])


def test_normal_yaxis_on_the_hand_is_the_forearm_to_fingers_axis(amber, rest):
    at = positions(amber, rest)
    for side, suffix in (("r", "R"), ("l", "L")):
        hand = amber.joint(f"{side}hand")
        world_rotation = amber.skeleton.world(rest[0])[1][hand]
        from embr_kernel.core import quaternion

        frame = quaternion.to_matrix(quaternion.multiply(world_rotation, amber.embr_frame(hand)))
        fingers = at[amber.skeleton.joint_names.index(f"finger3-1.{suffix}")] - at[hand]
        assert np.dot(frame[:, 1], fingers / np.linalg.norm(fingers)) > np.cos(np.radians(10))
        # and an orientation constraint on it points the fingers where it says
        forward = np.array([[0.0, -1.0, 0.0]])
        sign = 1 if side == "l" else -1
        result = ArmSolver(amber, f"{side}arm").solve(
            rest, np.array([[sign * 0.2, -0.3, 0.3]]), orientations=[(Y_AXIS, forward)]
        )
        moved = positions(amber, result.rotation)
        fingers = moved[amber.skeleton.joint_names.index(f"finger3-1.{suffix}")] - moved[hand]
        assert np.degrees(result.orientation_error[0]) < 2
        assert np.dot(fingers / np.linalg.norm(fingers), forward[0]) > np.cos(np.radians(10))


def test_a_held_hand_target_survives_a_spine_bent_by_another_constraint(amber, rest):
    spine = ChainSolver(amber, "spine")
    arm = ArmSolver(amber, "rarm")
    target = np.array([[-0.2, -0.3, 0.35]])
    first = arm.solve(rest, target)
    top = amber.joint("spine4")
    bent_goal = positions(amber, rest)[top] + [0.04, -0.06, -0.01]
    bent = spine.solve(first.rotation, [PositionTask(top, bent_goal[None])])
    assert bent.error[0] < 1e-3 and within_limits(spine.model, bent.rotation)
    drifted = np.linalg.norm(positions(amber, bent.rotation)[amber.joint("rhand")] - target[0])
    assert drifted > 0.02  # without re-solving, the bend carries the hand away
    held = arm.solve(bent.rotation, target)  # re-solved on the current pose
    assert np.linalg.norm(positions(amber, held.rotation)[amber.joint("rhand")] - target[0]) < 0.01


def test_an_offset_point_of_the_hand_reaches_the_target(amber, rest):
    offset = np.array([[0.0, 0.08, 0.0]])  # 8 cm along the hand, toward the fingers
    target = np.array([[-0.25, -0.3, 0.3]])
    result = ArmSolver(amber, "rarm").solve(rest, target, offset=offset)
    hand = amber.joint("rhand")
    from embr_kernel.core import quaternion

    _, world_rotation = amber.skeleton.world(result.rotation[0])
    frame = quaternion.to_matrix(quaternion.multiply(world_rotation[hand], amber.embr_frame(hand)))
    point = positions(amber, result.rotation)[hand] + frame @ offset[0]
    assert np.linalg.norm(point - target[0]) < 1e-3 and result.position_error[0] < 1e-3


def test_look_at_shares_the_turn_and_a_target_behind_turns_as_far_as_the_limits_allow(amber, rest):
    solver = LookAtSolver(amber, "headNeck")
    ahead = solver.solve(rest, np.array([[0.3, -1.0, 0.9]]))
    assert np.degrees(ahead.error[0]) < 1
    behind = solver.solve(rest, np.array([[0.3, 2.0, 0.7]]))
    assert np.degrees(behind.error[0]) > 20 and not np.isnan(behind.rotation).any()
    assert within_limits(solver.model, behind.rotation)
    at = positions(amber, behind.rotation)
    gaze = at[amber.joint("headEnd")] - at[amber.joint("head")]
    assert gaze[0] > 0.02  # turned toward the target's side, as far as it goes
    eyes = LookAtSolver(amber, "eyes")
    aimed = eyes.solve(rest, np.array([[0.2, -1.0, 0.75]]))
    assert np.degrees(aimed.error[0]) < 0.5


def test_solutions_never_leave_the_limits_and_unmet_targets_say_so(amber, rest):
    rng = np.random.default_rng(5)
    targets = rng.uniform([-0.8, -0.8, -0.6], [0.8, 0.8, 1.2], size=(300, 3))
    arm = ArmSolver(amber, "rarm")
    result = arm.solve(
        np.repeat(rest, 300, 0),
        targets,
        swivel=rng.uniform(-180, 180, 300),
        orientations=[(Y_AXIS, rng.normal(size=(300, 3)))],
    )
    assert within_limits(arm.model, result.rotation) and not np.isnan(result.rotation).any()
    reached = np.array([positions(amber, result.rotation[i : i + 1])[amber.joint("rhand")] for i in range(300)])
    assert np.allclose(result.position_error, np.linalg.norm(reached - targets, axis=1), atol=1e-6)
    spine = ChainSolver(amber, "spine")
    solved = spine.solve(np.repeat(rest, 300, 0), [PositionTask(amber.joint("spine4"), targets)])
    assert within_limits(spine.model, solved.rotation) and np.all(solved.error > 0)


def test_batches_solve_each_target_as_it_would_alone(amber, rest):
    rng = np.random.default_rng(9)
    targets = rng.uniform([-0.5, -0.5, 0.0], [0.0, 0.1, 0.6], size=(20, 3))
    swivel = rng.uniform(-30, 90, 20)
    arm = ArmSolver(amber, "rarm")
    batched = arm.solve(np.repeat(rest, 20, 0), targets, swivel=swivel)
    for i in (0, 7, 19):
        alone = arm.solve(rest, targets[i : i + 1], swivel=swivel[i : i + 1])
        assert np.allclose(alone.rotation[0], batched.rotation[i], atol=1e-9)


def test_the_iterative_solver_warm_starts_from_the_previous_frame(amber, rest):
    spine = ChainSolver(amber, "spine")
    top = amber.joint("spine4")
    start = positions(amber, rest)[top]
    path = start + np.linspace(0, 1, 10)[:, None] * [0.05, -0.05, -0.01]
    first = spine.solve(rest, [PositionTask(top, path[:1])])
    warm, iterations = first.angles, []
    for goal in path[1:]:
        step = spine.solve(rest, [PositionTask(top, goal[None])], warm=warm)
        assert step.error[0] < spine.tolerance
        warm = step.angles
        iterations.append(step.iterations)
    assert max(iterations) <= 3
    aimed = spine.solve(rest, [PositionTask(top, path[-1:]), AxisTask(top, Y_AXIS, np.array([[0.0, -0.2, 1.0]]))])
    assert not np.isnan(aimed.rotation).any() and within_limits(spine.model, aimed.rotation)


def test_planted_feet_stay_put_while_the_pelvis_lowers(amber, rest):
    translation = amber.rest_pose().translation[None].copy()
    root = int(np.flatnonzero(amber.skeleton.parents < 0)[0])
    before = positions(amber, rest)
    _, world_rotation = amber.skeleton.world(rest[0])
    translation[0, root, 2] -= 0.06  # a dip in the knees
    from embr_kernel.core import quaternion

    rotation = rest
    for side in ("lleg", "rleg"):
        solver = LegSolver(amber, side)
        ankle = solver.model.path[solver.wrist]
        foot = quaternion.to_matrix(world_rotation[ankle])[None]
        result = solver.solve_planted(rotation, before[ankle][None], foot, translation)
        assert result.position_error[0] < 1e-3
        rotation = result.rotation
        knee = solver.model.path[solver.elbow]
        assert positions(amber, rotation, translation)[knee][1] < before[knee][1] - 0.01  # knees go forward
    assert within_limits(LegSolver(amber, "lleg").model, rotation)


def test_embr_ik_solves_from_the_command_line(embr):
    result = run_embr("ik", "rarm=-0.25;0;0", "spine=0.02;-0.05;0.4", "eyes=0.3;-1;0.7")
    assert result.returncode == 0, result.stderr
    assert (
        "rarm: position error" in result.stdout and "spine: error" in result.stdout and "eyes: looks" in result.stdout
    )
    for bad_input, expected in (
        ("rarm=nowhere", "expected x;y;z"),
        ("rarm", "expected GROUP=x;y;z"),
        ("tail=0;0;0", "'tail' is not a kinematic chain"),
    ):
        bad = embr("ik", bad_input)
        assert bad.returncode != 0 and expected in bad.stderr and "Traceback" not in bad.stderr


def test_embr_iks_work_is_a_plain_function(amber):
    from embr_kinematics.plugin import solve_targets

    from embr_kernel.core.errors import ConfigError

    reports: list[str] = []
    pose = solve_targets(amber, ["rarm=-0.25;-0.4;0.3", "eyes=0.3;-1;0.7"], swivel=20.0, report=reports.append)
    assert reports[0].startswith("rarm: position error") and reports[1].startswith("eyes: looks")
    wrist = amber.skeleton.world(pose.rotation)[0][amber.joint("rhand")]
    assert np.linalg.norm(wrist - [-0.25, -0.4, 0.3]) < 0.02
    reports.clear()
    with pytest.raises(ConfigError, match="'tail' is not a kinematic chain"):
        solve_targets(amber, ["rarm=-0.25;-0.4;0.3", "tail=0;0;0"], report=reports.append)
    assert [r.split(":")[0] for r in reports] == ["rarm"]  # what was solved is reported before the failure
