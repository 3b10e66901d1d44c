"""The compiled inner loops agree with the vectorised numpy they replace."""

import numpy as np

from embr_kernel.core import kernels, quaternion
from embr_kernel.core.skeleton import Skeleton


def random_skeleton(count=40, seed=0):
    rng = np.random.default_rng(seed)
    parents = np.array([-1] + [int(rng.integers(0, j)) for j in range(1, count)])
    names = [f"j{j}" for j in range(count)]
    rest = quaternion.normalize(rng.normal(size=(count, 4)))
    return Skeleton(tuple(names), parents, rest, rng.normal(size=(count, 3)) * 0.1), rng


def test_forward_kinematics_matches_the_matrix_form_for_poses_and_batches():
    skeleton, rng = random_skeleton()
    rotation = quaternion.normalize(rng.normal(size=(5, len(skeleton), 4)))
    position, world = kernels.forward_kinematics(skeleton.parents, rotation, skeleton.rest_translation)
    matrices = skeleton.world_matrices(rotation)
    assert np.allclose(position, matrices[..., :3, 3])
    assert np.allclose(quaternion.to_matrix(world), matrices[..., :3, :3])
    numpy_position, numpy_world = np.empty_like(position), np.empty_like(world)
    kernels._fk_numpy(
        skeleton.parents,
        rotation,
        np.broadcast_to(skeleton.rest_translation, position.shape),
        numpy_position,
        numpy_world,
    )
    assert np.allclose(numpy_position, position) and np.allclose(numpy_world, world)
    single, _ = kernels.forward_kinematics(skeleton.parents, rotation[0], skeleton.rest_translation)
    assert np.allclose(single, position[0])


def test_interpolation_between_keys_matches_slerp_and_squad():
    rng = np.random.default_rng(2)
    q0, q1, a, b = (quaternion.normalize(rng.normal(size=(7, 4))) for _ in range(4))
    q1 = quaternion.align(q0, q1)
    for tau in (0.0, 0.3, 1.0):
        along = quaternion.slerp(q0, q1, tau)
        assert np.allclose(kernels.between_keys(q0, q1, None, None, tau, "slerp"), along)
        bent = quaternion.slerp(a, b, tau, shortest=False)
        squad = quaternion.slerp(along, bent, 2 * tau * (1 - tau), shortest=False)
        assert np.allclose(kernels.between_keys(q0, q1, a, b, tau, "squad"), squad)
        linear = quaternion.normalize((1 - tau) * q0 + tau * q1)
        assert np.allclose(kernels.between_keys(q0, q1, None, None, tau, "linear"), linear)


def test_the_core_frame_agrees_with_its_numpy_form():
    skeleton, rng = random_skeleton(30, 4)
    keys = quaternion.normalize(rng.normal(size=(2, 10, 30, 4)))
    frame = kernels.CoreFrame(skeleton.parents, np.linspace(0, 2, 10), keys, [0.6, 0.4], skeleton.rest_translation)
    for t in (0.0, 0.37, 1.999):
        position, world = frame(t)
        expected_position, expected_world = frame._numpy(t)
        assert np.allclose(position, expected_position)
        assert np.allclose(np.abs(np.sum(world * expected_world, axis=-1)), 1.0)


def test_small_array_quaternion_loops_match_the_vectorised_forms(monkeypatch):
    rng = np.random.default_rng(4)
    a, b = (quaternion.normalize(rng.normal(size=(9, 4))) for _ in range(2))
    v, t = rng.normal(size=(9, 3)), rng.uniform(0, 1, 9)
    fast = quaternion.multiply(a, b), quaternion.rotate(a, v), quaternion.slerp(a, b, t), quaternion.slerp(a, b, 0.3)
    monkeypatch.setattr(kernels, "BACKEND", "numpy")  # the vectorised numpy forms
    slow = quaternion.multiply(a, b), quaternion.rotate(a, v), quaternion.slerp(a, b, t), quaternion.slerp(a, b, 0.3)
    for x, y in zip(fast, slow, strict=True):
        assert np.allclose(x, y)


def test_layer_offsets_are_post_multiplied_in_order_with_weights(monkeypatch):
    rng = np.random.default_rng(5)
    rotation = quaternion.normalize(rng.normal(size=(6, 4)))
    offsets = quaternion.normalize(rng.normal(size=(4, 4)))
    indices, weights = np.array([1, 3, 1, 5]), np.array([1.0, 0.5, 0.25, 0.0])
    expected = rotation.copy()
    for j, q, w in zip(indices, offsets, weights, strict=True):
        expected[j] = quaternion.multiply(expected[j], quaternion.slerp([0, 0, 0, 1.0], q, w))
    compiled = rotation.copy()
    kernels.post_multiply(compiled, indices, offsets, weights)
    monkeypatch.setattr(kernels, "_kernel", lambda name: None)  # every loop in its numpy form
    plain = rotation.copy()
    kernels.post_multiply(plain, indices, offsets, weights)
    for result in (compiled, plain):  # the same rotations (q and −q are one)
        assert np.allclose(np.abs(np.sum(result * expected, axis=-1)), 1.0)
