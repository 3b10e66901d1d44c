"""Retargeting: a Y-up, T-pose mocap skeleton onto the default character; library options."""

import importlib.util
import zipfile
from pathlib import Path

import numpy as np
import pytest

from embr_kernel import Kernel
from embr_kernel.assets.bvh import parse_bvh
from embr_kernel.assets.retarget import clip_from_bvh

pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")

MOCAP = """HIERARCHY
ROOT Hips
{
  OFFSET 0 100 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT LeftArm
    {
      OFFSET 15 40 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      JOINT LeftForeArm
      {
        OFFSET 28 0 0
        CHANNELS 3 Zrotation Xrotation Yrotation
        JOINT LeftHand
        {
          OFFSET 26 0 0
          CHANNELS 3 Zrotation Xrotation Yrotation
          End Site
          {
            OFFSET 8 0 0
          }
        }
      }
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.5
0 100 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0
0 100 0 0 0 0 0 0 0 0 0 0 0 0 -90 0 0 0
"""
MAPPING = {"LeftArm": "lhumerus", "LeftForeArm": "lradius", "LeftHand": "lhand"}


def forearm_direction(character, rotation):
    positions, _ = character.skeleton.world(rotation)
    d = positions[character.joint("lhand")] - positions[character.joint("lradius")]
    return d / np.linalg.norm(d)


def test_a_t_pose_mocap_clip_lands_on_the_character():
    character = Kernel().character()
    bvh = parse_bvh(MOCAP, "mocap.bvh", scale=0.01)
    reference = character.rest_pose().rotation
    character.apply_to(reference, character.pose("tpose"))
    clip = clip_from_bvh(bvh, character, "swing", MAPPING, frames="rest", up="Y", reference=reference)
    rotation = character.rest_pose().rotation
    for frame, expected in ((0, [1, 0, 0]), (1, [0, -1, 0])):  # out to the left, then swung forward
        character.apply_to(rotation, clip.pose("frame", frame))
        assert forearm_direction(character, rotation) @ expected > 0.9


def test_a_configured_mocap_folder_with_reference_pose(tmp_path):
    (tmp_path / "mocap").mkdir()
    (tmp_path / "mocap" / "swing.bvh").write_text(MOCAP)
    config = (Path(importlib.util.find_spec("embr_character_default").origin).parent / "data/character.xml").read_text()
    maps = "".join(f'<embr:map from="{a}" to="{b}"/>' for a, b in MAPPING.items())
    avatar = Path(importlib.util.find_spec("embr_character_default").origin).parent / "data/default.glb"
    config = config.replace(
        '<embr:avatar file="default.glb"/>',
        f'<embr:avatar file="{avatar}"/>'
        f'<embr:clips directory="mocap" frames="rest" up="Y" scale="0.01" reference="tpose">'
        f"{maps}</embr:clips>",
    )
    (tmp_path / "mine.xml").write_text(config)
    from embr_character_default import _clips, _poses

    from embr_kernel.assets.loader import load_character

    character = load_character(tmp_path / "mine.xml", extra_poses=_poses(), extra_clips=_clips())
    clip = character.clip("swing")
    rotation = character.rest_pose().rotation
    character.apply_to(rotation, clip.pose("end", 1))
    assert forearm_direction(character, rotation) @ [0, -1, 0] > 0.9


def load_builder():
    path = Path(__file__).resolve().parents[1] / "characters/default/builder/build.py"
    spec = importlib.util.spec_from_file_location("embr_default_builder", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def fake_wheel(path, licence_text):
    with zipfile.ZipFile(path, "w") as wheel:
        wheel.writestr(
            "anny-0.6.2.dist-info/METADATA",
            "Name: anny\n**data/faceunits01**: by Mika Suominen, licensed under the CC0 1.0 Universal License.\n",
        )
        wheel.writestr("anny/data/mpfb2/LICENSE.md", licence_text)
        wheel.writestr("anny/data/mpfb2/rigs/standard/rig.default.json", "{}")
        wheel.writestr("anny/data/mpfb2/textures/other.jpg", b"")
    return path


def test_the_builder_records_cc0_assets_and_refuses_others(tmp_path):
    pytest.importorskip("PIL")
    builder = load_builder()
    wheel = builder.Wheel(fake_wheel(tmp_path / "ok.whl", "# Creative Commons CC0 1.0 Universal\n"))
    wheel.read("anny/data/mpfb2/rigs/standard/rig.default.json")
    record = wheel.records["anny/data/mpfb2/rigs/standard/rig.default.json"]
    assert record["licence"] == "CC0-1.0" and "LICENSE.md" in record["evidence"] and len(record["sha256"]) == 64
    wheel = builder.Wheel(fake_wheel(tmp_path / "bad.whl", "# GNU Affero General Public License\n"))
    with pytest.raises(SystemExit, match="refusing anny/data/mpfb2/rigs/standard/rig.default.json"):
        wheel.read("anny/data/mpfb2/rigs/standard/rig.default.json")
