"""Forward kinematics, stored poses, clips and compound animations."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from embr_kernel.core import quaternion
from embr_kernel.core.animation import Clip, Library, parallel, reverse, sequential
from embr_kernel.core.skeleton import Skeleton


def random_skeleton(joints=12, seed=0):
    rng = np.random.default_rng(seed)
    parents = [-1] + [int(rng.integers(0, i)) for i in range(1, joints)]
    return Skeleton(
        [f"j{i}" for i in range(joints)],
        parents,
        Rotation.random(joints, random_state=seed).as_quat(),
        rng.normal(size=(joints, 3)),
    )


def fk_reference(skeleton, rotation):
    """One joint at a time, with scipy: the definition FK must match."""
    positions, rotations = [], []
    for j, p in enumerate(skeleton.parents):
        local = Rotation.from_quat(rotation[j])
        if p < 0:
            rotations.append(local)
            positions.append(skeleton.rest_translation[j])
        else:
            rotations.append(rotations[p] * local)
            positions.append(positions[p] + rotations[p].apply(skeleton.rest_translation[j]))
    return np.array(positions), np.array([r.as_quat() for r in rotations])


def test_forward_kinematics_matches_the_joint_by_joint_definition():
    skeleton = random_skeleton()
    rotation = Rotation.random(12, random_state=3).as_quat()
    positions, rotations = skeleton.world(rotation)
    ref_positions, ref_rotations = fk_reference(skeleton, rotation)
    assert np.allclose(positions, ref_positions)
    assert np.allclose(np.abs(np.sum(rotations * ref_rotations, axis=1)), 1)


def test_forward_kinematics_is_batched_over_frames():
    skeleton = random_skeleton()
    frames = Rotation.random(5 * 12, random_state=4).as_quat().reshape(5, 12, 4)
    positions, _ = skeleton.world(frames)
    assert positions.shape == (5, 12, 3)
    assert np.allclose(positions[3], skeleton.world(frames[3])[0])


def test_local_from_world_inverts_world():
    skeleton = random_skeleton()
    rotation = Rotation.random(12, random_state=5).as_quat()
    _, world = skeleton.world(rotation)
    local = skeleton.local_from_world(world)
    assert np.allclose(np.abs(np.sum(local * rotation, axis=1)), 1)


def test_skeleton_order_and_lookups():
    with pytest.raises(ValueError, match="parents first"):
        Skeleton(["a", "b"], [1, -1], np.tile([0, 0, 0, 1.0], (2, 1)), np.zeros((2, 3)))
    skeleton = Skeleton(
        ["root", "spine", "arm", "hand", "leg"], [-1, 0, 1, 2, 0], np.tile([0, 0, 0, 1.0], (5, 1)), np.zeros((5, 3))
    )
    assert skeleton.chain(1, 3) == [1, 2, 3]
    assert list(skeleton.descendants(1)) == [1, 2, 3]
    with pytest.raises(ValueError, match="is not below"):
        skeleton.chain(4, 3)
    with pytest.raises(LookupError, match="did you mean 'hand'"):
        skeleton.index("hnd")


def morph_clip(name, values, duration=1.0):
    times = np.linspace(0, duration, len(values))
    return Clip(name, times, morph_names=["inspire"], morph=np.array(values, dtype=float)[:, None])


def test_breathing_is_inspire_then_inspire_reversed():
    inspire = morph_clip("inspire", [0.0, 0.5, 1.0])
    breathing = sequential([inspire, reverse(inspire)])
    assert breathing.duration == 2.0
    assert [float(breathing.sample(t)[2][0]) for t in (0, 0.5, 1.0, 1.5, 2.0)] == [0.0, 0.5, 1.0, 0.5, 0.0]


def test_parallel_combines_channels_and_holds_the_shorter():
    short = morph_clip("a", [0.0, 1.0], 1.0)
    rotations = quaternion.from_euler("z", np.array([[0.0], [90.0]]).repeat(3, axis=1)[:, :1])
    turn = Clip("turn", [0.0, 2.0], ["head"], rotations[:, None, :])
    both = parallel([short, turn])
    rotation, _, morph = both.sample(2.0)
    assert both.joint_names == ("head",) and both.morph_names == ("inspire",)
    assert float(morph[0]) == 1.0
    assert np.isclose(Rotation.from_quat(rotation[0]).magnitude(), np.pi / 2)
    with pytest.raises(ValueError, match="different joints"):
        parallel([turn, turn])


def test_clip_sampling_interpolates_and_clamps():
    clip = morph_clip("ramp", [0.0, 1.0], 2.0)
    assert float(clip.sample(1.0)[2][0]) == 0.5
    assert float(clip.sample(-1.0)[2][0]) == 0.0 and float(clip.sample(9.0)[2][0]) == 1.0
    with pytest.raises(ValueError, match="times must start at 0"):
        Clip("bad", [1.0, 0.5])


def test_library_loads_entries_on_first_use_only():
    calls = []
    library = Library({"fist": lambda: calls.append(1) or "FIST"})
    assert "fist" in library and list(library) == ["fist"] and calls == []
    assert library["fist"] == "FIST" and library["fist"] == "FIST" and calls == [1]
