"""BVH reading: channel orders, positions, located errors; the real corpus files."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from embr_kernel.assets.bvh import parse_bvh, read_bvh
from embr_kernel.core.errors import AssetError

TWO_JOINTS = """HIERARCHY
ROOT hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT chest
  {
    OFFSET 0 10 0
    CHANNELS 3 Yrotation Zrotation Xrotation
    End Site
    {
      OFFSET 0 5 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.5
1 2 3 10 20 30 40 50 60
4 5 6 0 0 0 0 0 90
"""


def test_channels_compose_in_their_listed_order():
    bvh = parse_bvh(TWO_JOINTS, "two.bvh", scale=0.01)
    rotation = bvh.local_rotation()
    expected_root = Rotation.from_euler("ZXY", [10, 20, 30], degrees=True)
    expected_chest = Rotation.from_euler("YZX", [40, 50, 60], degrees=True)
    assert np.allclose(np.abs(np.sum(rotation[0, 0] * expected_root.as_quat())), 1)
    assert np.allclose(np.abs(np.sum(rotation[0, 1] * expected_chest.as_quat())), 1)
    translation = bvh.local_translation()
    assert np.allclose(translation[:, 0], [[0.01, 0.02, 0.03], [0.04, 0.05, 0.06]])  # channels, in metres
    assert np.allclose(translation[:, 1], [0, 0.1, 0])
    assert np.allclose(bvh.end_sites[1], [0, 0.05, 0])
    clip = bvh.clip()
    assert clip.duration == 0.5 and clip.joint_names == ("hips", "chest")


@pytest.mark.parametrize(
    "text, line, message",
    [
        (
            TWO_JOINTS.replace("Yrotation Zrotation Xrotation", "Yrotation Zrotation Wrotation"),
            9,
            "unknown channel 'Wrotation'",
        ),
        (TWO_JOINTS.replace("OFFSET 0 10 0", "OFFSET 0 ten 0"), 8, "expected a number, got 'ten'"),
        (TWO_JOINTS.replace("4 5 6 0 0 0 0 0 90\n", "4 5 6\n"), 20, "the file ends before 2 frames of 9 values"),
        (TWO_JOINTS.replace("JOINT chest", "JOINT hips"), 6, "joint 'hips' is defined twice"),
        (TWO_JOINTS.replace("Frame Time: 0.5", "Frame Time: 0"), 18, "frame time must be positive"),
        ("HIERARCHY\nROOT a\n{\n OFFSET 0 0\n", 4, "unexpected end of file"),
    ],
)
def test_errors_name_the_line(text, line, message):
    with pytest.raises(AssetError) as error:
        parse_bvh(text, "bad.bvh")
    assert str(error.value).startswith(f"bad.bvh:{line}: ") and message in str(error.value)


def test_extra_values_after_the_declared_frames_are_a_warning():
    bvh = parse_bvh(TWO_JOINTS + "7 8 9 0 0 0 0 0 0\n", "extra.bvh")
    assert bvh.frame_count == 2 and "9 values after the 2 frames" in bvh.warnings[0]


CORPUS = [
    "hands_fist",
    "hands_index",
    "hands_open-relaxed",
    "hands_ASL_A",
    "hands_DGS_SCH",
    "poseNeutral",
    "shrug",
    "endian",
    "test1",
]


@pytest.mark.parametrize("name", CORPUS)
def test_corpus_files_import(shared, name):
    bvh = read_bvh(shared / "corpus/embr/bvh" / f"{name}.bvh")
    expected = {"endian": (27, 300), "test1": (91, 230)}.get(name, (71, 2))
    assert (len(bvh.joint_names), bvh.frame_count) == expected
    assert np.all(np.isfinite(bvh.local_rotation())) and bvh.clip().duration > 0


def test_every_corpus_bvh_imports(shared):
    files = sorted((shared / "corpus/embr/bvh").glob("*.bvh"))
    assert len(files) >= 80
    for path in files:
        read_bvh(path).local_rotation()


def test_amber_rest_pose_follows_agent_space(shared):
    bvh = read_bvh(shared / "corpus/embr/bvh/poseNeutral.bvh")
    skeleton = bvh.skeleton()
    positions, _ = skeleton.world(bvh.local_rotation()[0], bvh.local_translation()[0])
    at = {n: positions[skeleton.index(n)] for n in ("root", "head", "headEnd", "lhand", "rhand")}
    assert at["head"][2] > at["root"][2] + 0.5  # Z up
    assert at["headEnd"][1] < at["head"][1] - 0.05  # facing -Y
    assert at["lhand"][0] > 0.15 > -0.15 > at["rhand"][0]  # left is +X
