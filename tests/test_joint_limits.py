"""Joint limits that serve the target: an IK solution is the pose within the limits closest to meeting
its constraints, never an unconstrained solution clamped afterwards. Checked on the default character
with the shoulder's flexion range narrowed so that it excludes the rest pose (as the original macBuild
rig's humerus range does): targets made by forward kinematics from poses within those limits are all
met; what cannot be met gets its closest point and the residual; a resting arm never jumps."""

import attrs
import numpy as np
import pytest

from embr_kernel import Kernel
from embr_kernel.core import quaternion

kinematics = pytest.importorskip("embr_kinematics", reason="embr-kinematics is not installed")
pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")

from embr_kinematics import ArmSolver, LegSolver
from embr_kinematics.model import ALL

Y_AXIS = np.array([0.0, 1.0, 0.0])
FLEXION = np.radians([15.0, 100.0])  # a shoulder range that leaves the hanging rest pose out


@pytest.fixture(scope="module")
def amber():
    return Kernel().character("Amber")


def narrowed(character, group: str = "rarm"):
    """``character`` with its ``group`` shoulder's Z range (the original's humerus axis) set to
    FLEXION (mirrored for the left arm)."""
    chain = character.chains[group]
    shoulder = ArmSolver(character, group).k["shoulder"] + (len(chain.limits.joints) - len(chain.joints))
    lower, upper = chain.limits.lower.copy(), chain.limits.upper.copy()
    if group.startswith("r"):
        lower[shoulder, 2], upper[shoulder, 2] = FLEXION
    else:
        lower[shoulder, 2], upper[shoulder, 2] = -FLEXION[::-1]
    limits = attrs.evolve(chain.limits, lower=lower, upper=upper)
    return attrs.evolve(character, chains=dict(character.chains, **{group: attrs.evolve(chain, limits=limits)}))


def poses_within_limits(solver, count: int, rng) -> np.ndarray:
    """Rest poses with every free DOF of the arm's chain (the clavicle too) at random within its limits."""
    m = solver.model
    rest = solver.character.rest_pose().rotation
    rotation = np.broadcast_to(rest, (count, *rest.shape)).copy()
    angles = rng.uniform(m.low, m.high, size=(count, *m.low.shape))
    rotation[:, m.path[m.offset :]] = quaternion.from_matrix(m.local_from_angles(ALL, angles))
    return rotation


def inside(solver, rotation) -> bool:
    m = solver.model
    angles = m.angles_from_local(ALL, m.path_locals(rotation)[:, m.offset :])
    return bool(np.all(angles >= m.low - 1e-6) and np.all(angles <= m.high + 1e-6))


@pytest.mark.parametrize("group", ["rarm", "larm"])
def test_every_target_reachable_within_the_limits_is_met(amber, group):
    character = narrowed(amber, group)
    solver = ArmSolver(character, group)
    m = solver.model
    goal = poses_within_limits(solver, 48, np.random.default_rng(3))
    world, position = m.world(m.path_locals(goal))
    rest = np.repeat(character.rest_pose().rotation[None], len(goal), 0)
    hand = m.embr_world(world, solver.wrist)
    plain = solver.solve(rest, position[:, solver.wrist])
    aimed = solver.solve(rest, position[:, solver.wrist], orientations=[(Y_AXIS, hand[:, :, 1])])
    for result in (plain, aimed):
        assert result.position_error.max() < 0.01, np.sort(result.position_error)[-5:]
        assert inside(solver, result.rotation)
    assert np.degrees(aimed.orientation_error).max() < 2


def test_the_clamped_analytic_step_alone_would_miss_what_the_refinement_meets(amber):
    """The regression the limit model fixes: with the range excluding the rest pose, clamping the
    analytic solution leaves the hand centimetres off a rest-like target."""
    character = narrowed(amber)
    solver = ArmSolver(character, "rarm")
    m = solver.model
    rest = character.rest_pose().rotation[None]
    target = m.world(m.path_locals(rest))[1][:, solver.wrist] + [0.0, -0.03, 0.0]  # 3 cm before the rest hand
    from embr_kinematics.arm import _Targets

    clamped = solver._analytic(_Targets(rest, target, int(m.path[solver.wrist]), np.zeros((1, 3)), None, (), None))
    assert clamped.position_error[0] > 0.03
    assert solver.solve(rest, target).position_error[0] < 1e-3


def test_an_unreachable_target_gets_the_closest_point_and_its_residual(amber):
    character = narrowed(amber)
    solver = ArmSolver(character, "rarm")
    rest = character.rest_pose().rotation[None]
    far = np.array([[-0.9, -0.6, 1.4]])
    result = solver.solve(rest, far)
    hand = character.skeleton.world(result.rotation[0])[0][character.joint("rhand")]
    assert result.position_error[0] == pytest.approx(np.linalg.norm(hand - far[0]), abs=1e-6)
    assert result.error[0] >= result.position_error[0] > 0.1 and inside(solver, result.rotation)
    # no pose within the limits does better (random poses within them, from which the hand is nearer)
    m = solver.model
    tries = poses_within_limits(solver, 2000, np.random.default_rng(11))
    nearest = np.linalg.norm(m.world(m.path_locals(tries))[1][:, solver.wrist] - far, axis=-1).min()
    assert result.position_error[0] <= nearest + 1e-3


def test_a_re_solve_starts_from_the_last_solution(amber):
    character = narrowed(amber)
    solver = ArmSolver(character, "rarm")
    m = solver.model
    rest = character.rest_pose().rotation[None]
    goal = poses_within_limits(solver, 1, np.random.default_rng(8))
    target = m.world(m.path_locals(goal))[1][:, solver.wrist]
    first = solver.solve(rest, target)
    again = solver.solve(rest, target + [0.0, 0.0, 0.005], warm=first)  # the body moved 5 mm
    assert again.position_error[0] < 1e-3 and inside(solver, again.rotation)

    def angles(result):
        return m.angles_from_local(ALL, m.path_locals(result.rotation)[:, m.offset :])

    assert np.abs(angles(again) - angles(first)).max() < np.radians(5)  # the same solution, not another


def test_a_leg_whose_knee_range_excludes_the_rest_pose_still_plants_its_foot(amber):
    chain = amber.chains["lleg"]
    solver = LegSolver(amber, "lleg")
    m = solver.model
    knee = solver.k["elbow"] + (len(chain.limits.joints) - len(chain.joints))
    free = np.flatnonzero(chain.limits.free[knee])
    lower = chain.limits.lower.copy()
    lower[knee, free] = np.maximum(lower[knee, free], np.minimum(chain.limits.upper[knee, free], np.radians(8)))
    character = attrs.evolve(
        amber, chains=dict(amber.chains, lleg=attrs.evolve(chain, limits=attrs.evolve(chain.limits, lower=lower)))
    )
    solver = LegSolver(character, "lleg")
    m = solver.model
    rest = character.rest_pose()
    world, position = m.world(m.path_locals(rest.rotation[None]))
    ankle = position[:, solver.wrist]
    foot = world[:, solver.wrist]
    translation = rest.translation[None].copy()
    translation[0, m.path[0], 2] -= 0.04
    result = solver.solve_planted(rest.rotation[None], ankle, foot, translation)
    assert result.position_error[0] < 0.005 and inside(solver, result.rotation)


def test_a_resting_arm_outside_its_range_moves_into_it_without_a_jump(amber):
    """The rest pose is shown as it is (limits bound IK solutions, not poses); a key then moves
    the arm from the pose shown, continuously, into the range."""
    from embr_kernel.engine import Engine
    from embr_kernel.engine.scene import InstanceSpec

    character = narrowed(amber)

    def engine():
        made = Engine(scene=[InstanceSpec("Amber", "narrowed")], characters={"narrowed": character}, seed=1)
        for behaviour in made.behaviours("Amber"):
            made.enable_behaviour(behaviour, False)
        return made

    still = engine().bake(duration=0.0, fps=50)["Amber"]  # the first frame without the script
    rest = still.world_position[0, character.joint("rhand")]
    engine = engine()
    target = rest + [0.0, -0.03, 0.0]
    engine.submit(
        "BEGIN K_POSE_SEQUENCE\n CHARACTER:Amber\n START:asap\n BEGIN K_POSE\n  TIME_POINT:+800\n"
        "  HOLD:200\n  BEGIN POSITION_CONSTRAINT\n   BODY_GROUP:rarm\n"
        f"   TARGET:{target[0]:.4f};{target[1]:.4f};{target[2]:.4f}\n   JOINT:rhand\n  END\n END\nEND\n"
    )
    track = engine.bake(duration=1.2, fps=50)["Amber"]
    hand = track.world_position[:, character.joint("rhand")]
    assert np.linalg.norm(hand[0] - rest) < 1e-3  # the first frame shows the pose as it was
    assert np.linalg.norm(np.diff(hand, axis=0), axis=1).max() < 0.01  # no frame jumps (50 fps)
    assert np.linalg.norm(hand[40] - target) < 0.01  # the key's target at its time point


def test_the_feedback_of_a_key_pose_carries_its_residual(amber):
    """As the original's ``error value``: what the limits or the reach left unmet at the key."""
    from embr_kernel.engine import Engine
    from embr_kernel.engine.feedback import EventLog

    engine = Engine(seed=1)
    log = EventLog()
    engine.subscribe(log)
    engine.submit(
        "BEGIN K_POSE_SEQUENCE\n CHARACTER:Amber\n START:asap\n"
        " BEGIN K_POSE\n  TIME_POINT:+400\n  BEGIN POSITION_CONSTRAINT\n   BODY_GROUP:rarm\n"
        "   TARGET:-0.25;-0.3;0.3\n   JOINT:rhand\n   FEEDBACK_ID:near\n  END\n END\n"
        " BEGIN K_POSE\n  TIME_POINT:+800\n  BEGIN POSITION_CONSTRAINT\n   BODY_GROUP:rarm\n"
        "   TARGET:-0.3;-0.2;-0.4\n   JOINT:rhand\n   FEEDBACK_ID:far\n  END\n END\nEND\n"
    )
    engine.bake(fps=50)
    keys = {e.feedback_ids[0]: e for e in log.events if e.kind == "key"}
    assert keys["near"].error < 0.005
    assert keys["far"].error > 0.1  # deliberately out of reach, as in the original's calm.embr
    assert '"error":' in keys["far"].to_json()
