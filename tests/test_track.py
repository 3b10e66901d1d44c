"""Pose tracks and scenes: building, saving, loading, checking against a character."""

import numpy as np
import pytest

from embr_kernel import Kernel
from embr_kernel.core.errors import AssetError
from embr_kernel.core.placement import Placement
from embr_kernel.output.track import PoseTrack, Scene

pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")


@pytest.fixture(scope="module")
def amber():
    return Kernel().character("Amber")


def test_a_track_round_trips_through_npz(amber, tmp_path):
    poses = [amber.rest_pose(), amber.rest_pose()]
    amber.apply(poses[1], amber.pose("hands_fist"))
    poses[1].morph[amber.morph("ExpSmileOpen")] = 0.7
    track = PoseTrack.from_poses(amber, [0.0, 0.5], poses, "Amber")
    track.save(tmp_path / "t.npz")
    loaded = PoseTrack.load(tmp_path / "t.npz")
    assert loaded.character == "Amber" and loaded.character_type == "default"
    assert loaded.frames == 2 and loaded.fps == 2.0 and loaded.joint_names == amber.layout.joint_names
    assert np.allclose(loaded.local_rotation, track.local_rotation)
    assert loaded.morph_weights[1, amber.morph("ExpSmileOpen")] == pytest.approx(0.7)
    positions, _ = amber.skeleton.world(poses[1].rotation)
    assert np.allclose(loaded.world_position[1], positions)  # world transforms are in the file
    assert loaded.check(amber) == []
    assert np.allclose(loaded.pose(1, amber.layout).rotation, poses[1].rotation)


def test_frames_are_chosen_at_or_before_a_time(amber):
    track = PoseTrack.still(amber, amber.rest_pose(), seconds=1.0, fps=10)
    assert track.frames == 11 and track.frame_at(0.05) == 0 and track.frame_at(0.1) == 1 and track.frame_at(5) == 10


def test_loading_reports_what_does_not_match(amber, tmp_path):
    track = PoseTrack.still(amber, amber.rest_pose())
    other = PoseTrack(
        track.time,
        ("a", "b"),
        np.array([-1, 0]),
        np.zeros((1, 2, 4)),
        np.zeros((1, 2, 3)),
        np.zeros((1, 2, 3)),
        np.zeros((1, 2, 4)),
        (),
        np.zeros((1, 0)),
        (),
        np.zeros((1, 0)),
        (),
        np.zeros((1, 0)),
        "X",
        "x",
    )
    problems = other.check(amber)
    assert any(
        p.startswith("joints differ from character 'default': missing ") and "unknown a, b" in p for p in problems
    )
    with pytest.raises(ValueError, match=r"local_rotation has shape \(1, 2, 4\), expected \(1, 3, 4\)"):
        PoseTrack(
            track.time,
            ("a", "b", "c"),
            np.array([-1, 0, 1]),
            np.zeros((1, 2, 4)),
            *([np.zeros((1, 3, 3))] * 2),
            np.zeros((1, 3, 4)),
            (),
            np.zeros((1, 0)),
            (),
            np.zeros((1, 0)),
            (),
            np.zeros((1, 0)),
            "X",
            "x",
        )


def test_bad_files_are_refused_with_reasons(tmp_path):
    (tmp_path / "junk.npz").write_bytes(b"junk")
    with pytest.raises(AssetError, match="junk.npz: not a pose track"):
        PoseTrack.load(tmp_path / "junk.npz")
    np.savez(tmp_path / "other.npz", x=np.zeros(3))
    with pytest.raises(AssetError, match="not an embr-pose-track file"):
        PoseTrack.load(tmp_path / "other.npz")


def test_a_scene_is_a_folder_of_tracks_with_placements(amber, tmp_path):
    a = PoseTrack.still(amber, amber.rest_pose(), instance="Amber")
    b = PoseTrack.still(amber, amber.rest_pose(), seconds=2, instance="Alfonse")
    Scene((a, b), {"Alfonse": Placement((1.2, 0.0, 0.0), -20.0)}).save(tmp_path / "scene")
    scene = Scene.load(tmp_path / "scene")
    assert [t.character for t in scene.tracks] == ["Amber", "Alfonse"]
    assert scene.placement("Alfonse") == Placement((1.2, 0.0, 0.0), -20.0) and scene.duration == 2.0
    assert np.allclose(Placement((0, 0, 0), 90).matrix()[:3, :3] @ [0, -1, 0], [1, 0, 0])  # turned to face +X
