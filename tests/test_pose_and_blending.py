"""Poses, quaternion blending and the built-in blend policies."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from embr_kernel import Channel, Contribution, Pose, PoseLayout, UnknownNameError, blend_pose
from embr_kernel.contracts.blending import PriorityOverride, WeightedBlend
from embr_kernel.core import quaternion
from embr_kernel.core.conventions import FORWARD, LEFT, UP

LAYOUT = PoseLayout(
    ["pelvis", "spine", "head"],
    morph_names=["ModBlinkLeft", "ExpSmileOpen"],
    shader_names=["blushing"],
    autonomous_names=["breathingFrequency"],
)


def test_conventions_are_right_handed_agent_space():
    assert np.allclose(np.cross(LEFT, -FORWARD), UP)  # x × y = z: left, back, up


def test_rest_pose_has_identity_rotations_and_named_values():
    pose = Pose.rest(LAYOUT, values={Channel.AUTONOMOUS: {"breathingFrequency": 0.35}})
    assert pose.rotation.shape == (3, 4) and np.allclose(pose.rotation, [0, 0, 0, 1])
    assert pose.named(Channel.AUTONOMOUS) == {"breathingFrequency": 0.35}
    assert pose.named(Channel.MORPH) == {"ModBlinkLeft": 0.0, "ExpSmileOpen": 0.0}


def test_pose_checks_shapes():
    with pytest.raises(ValueError, match=r"pose rotation has shape \(2, 4\), expected \(3, 4\)"):
        Pose(LAYOUT, np.zeros((2, 4)), np.zeros((3, 3)), np.zeros(2), np.zeros(1), np.zeros(1))


def test_layout_rejects_duplicates_and_explains_unknown_names():
    with pytest.raises(ValueError, match="duplicate names in pose layout: head"):
        PoseLayout(["head", "head"])
    with pytest.raises(UnknownNameError, match=r"unknown morph 'ModBlinkLeeft' \(did you mean 'ModBlinkLeft'\?\)"):
        LAYOUT.indices(Channel.MORPH, ["ModBlinkLeeft"])


def test_slerp_matches_scipy():
    rng = np.random.default_rng(1)
    a, b = Rotation.random(50, random_state=rng), Rotation.random(50, random_state=rng)
    t = rng.uniform(size=50)
    ours = Rotation.from_quat(quaternion.slerp(a.as_quat(), b.as_quat(), t))
    theirs = Rotation.concatenate([Slerp([0, 1], Rotation.concatenate([a[i], b[i]]))(t[i]) for i in range(50)])
    assert np.allclose((ours.inv() * theirs).magnitude(), 0, atol=1e-9)


def test_slerp_of_equal_and_opposite_sign_quaternions_is_stable():
    q = Rotation.from_euler("z", 30, degrees=True).as_quat()
    assert np.allclose(quaternion.slerp(q, q, 0.5), q)
    assert np.allclose(np.abs(quaternion.slerp(q, -q, 0.3)), np.abs(q))


def rotation_z(degrees):
    return Rotation.from_euler("z", degrees, degrees=True).as_quat()


def test_matrix_round_trip_is_exact_for_half_turns_too():
    rng = np.random.default_rng(3)
    axes = rng.normal(size=(500, 3))
    half_turns = np.concatenate([axes / np.linalg.norm(axes, axis=1, keepdims=True), np.zeros((500, 1))], 1)
    for q in (Rotation.random(2000, random_state=4).as_quat(), half_turns):
        matrices = Rotation.from_quat(q).as_matrix()
        assert np.allclose(quaternion.to_matrix(q), matrices)
        back = quaternion.from_matrix(matrices)
        assert np.allclose(np.abs(np.sum(back * q, axis=-1)), 1.0)  # the same rotation, sign aside
        assert np.all(back[:, 3] >= 0)


def test_priority_override_layers_by_priority_then_order():
    base = np.tile([0, 0, 0, 1.0], (3, 1))
    low = Contribution(Channel.ROTATION, [1, 2], [rotation_z(10), rotation_z(10)], priority=0, order=5)
    high = Contribution(Channel.ROTATION, [2], [rotation_z(90)], priority=1, order=0)
    result = PriorityOverride().blend(base, [high, low], Channel.ROTATION)
    angles = Rotation.from_quat(result).as_euler("xyz", degrees=True)[:, 2]
    assert np.allclose(angles, [0, 10, 90])
    half = Contribution(Channel.ROTATION, [2], [rotation_z(90)], weight=0.5, priority=1)
    result = PriorityOverride().blend(base, [low, half], Channel.ROTATION)
    assert np.isclose(Rotation.from_quat(result[2]).as_euler("xyz", degrees=True)[2], 50)  # halfway 10 → 90


def test_weighted_blend_averages_and_fills_from_base():
    base = np.array([0.0, 0.0, 1.0])
    a = Contribution(Channel.MORPH, [0, 1], [1.0, 1.0], weight=0.5)
    b = Contribution(Channel.MORPH, [1], [0.0], weight=1.0)
    result = WeightedBlend().blend(base, [a, b], Channel.MORPH)
    assert np.allclose(result, [0.5, 1 / 3, 1.0])  # 0: half of 1 over base 0; 1: (0.5·1 + 1·0) / 1.5


def test_weighted_blend_of_rotations_is_unit_and_sign_safe():
    base = np.tile([0, 0, 0, 1.0], (1, 1))
    a = Contribution(Channel.ROTATION, [0], [-rotation_z(40)], weight=0.5)  # same rotation, other sign
    b = Contribution(Channel.ROTATION, [0], [rotation_z(40)], weight=0.5)
    result = WeightedBlend().blend(base, [a, b], Channel.ROTATION)
    assert np.isclose(np.linalg.norm(result[0]), 1)
    assert np.isclose(Rotation.from_quat(result[0]).as_euler("xyz", degrees=True)[2], 40)


def test_blend_pose_uses_each_channels_policy_and_leaves_base_alone():
    base = Pose.rest(LAYOUT)
    policies = {c: PriorityOverride() for c in Channel} | {Channel.MORPH: WeightedBlend()}
    out = blend_pose(
        base,
        [Contribution(Channel.MORPH, [1], [0.8], weight=0.5), Contribution(Channel.SHADER, [0], [1.0], weight=0.25)],
        policies,
    )
    assert np.isclose(out.named(Channel.MORPH)["ExpSmileOpen"], 0.4)
    assert np.isclose(out.named(Channel.SHADER)["blushing"], 0.25)
    assert base.morph.sum() == 0 and base.shader.sum() == 0


def test_contribution_checks_its_shape_and_weight():
    with pytest.raises(ValueError, match=r"rotation contribution has values of shape \(1, 3\), expected \(1, 4\)"):
        Contribution(Channel.ROTATION, [0], [[0, 0, 0]])
    with pytest.raises(ValueError, match="weight 1.5 is outside"):
        Contribution(Channel.MORPH, [0], [1.0], weight=1.5)
