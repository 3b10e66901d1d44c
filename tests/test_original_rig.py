"""Any rig from the command line: the original EMBR's configuration on its own skeleton (a BVH
frame as the rest pose), skeleton-only characters, BVH folders as poses and clips, and the errors."""

import os
from pathlib import Path

import numpy as np
import pytest

from embr_kernel.assets.bvh import read_bvh, read_skeleton
from embr_kernel.assets.embr_config import parse_config
from embr_kernel.assets.embr_names import ORIGINAL_MORPHS
from embr_kernel.assets.loader import load_character
from embr_kernel.cli import main
from embr_kernel.core.errors import AssetError, ScriptError
from embr_kernel.engine import Engine
from embr_kernel.engine.scene import scene_from_config
from embr_kernel.output.track import PoseTrack, Scene
from embr_kernel.plugin_system.config import Config
from embr_kernel.plugin_system.kernel import Kernel

pytest.importorskip("embr_actuator_skeletal", reason="embr-actuator-skeletal is not installed")

ROOT = Path(__file__).resolve().parents[1]
CONFIG = "../shared/corpus/embr/config/macBuild-characterConfiguration.xml"
NEUTRAL = "../shared/corpus/embr/bvh/poseNeutral.bvh"
THE_COMMAND = [
    "bake",
    "../shared/corpus/embr/scripts/Amber/index.embr",
    "--character",
    CONFIG,
    "--skeleton",
    NEUTRAL,
    "--poses",
    "../shared/corpus/embr/bvh",
    "-o",
    "index.npz",
    "--fps",
    "50",
    "--seed",
    "1",
]

TWO_JOINTS = """HIERARCHY
ROOT root
{
OFFSET 0 0 0
CHANNELS 6 Xposition Yposition Zposition Xrotation Yrotation Zrotation
JOINT arm
{
OFFSET 0 0.3 0
CHANNELS 3 Xrotation Yrotation Zrotation
End Site
{
OFFSET 0 0.2 0
}
}
}
MOTION
Frames: 2
Frame Time: 0.04
0 0 1 0 0 0 0 0 0
0 0 1 0 0 0 0 0 90
"""

TINY = """<characters xmlns:embr="urn:embr-python:character:1">
  <character name="Tiny">
    {skeleton}
    <embr:morph name="smile"/>
  </character>
</characters>
"""

SMILE = """BEGIN K_POSE_SEQUENCE
  CHARACTER:Tiny
  START:asap
  BEGIN K_POSE
    TIME_POINT:+200
    HOLD:0
    BEGIN MORPH_TARGET
      MORPH_KEY:smile
      MORPH_VALUE:1.0
    END
  END
END
"""


@pytest.fixture
def repo(shared, monkeypatch):
    """The repository as the working directory, so that the README's relative paths hold."""
    monkeypatch.chdir(ROOT)
    return ROOT


def embr(capsys, *args) -> tuple[int, str, str]:
    """``embr ARGS`` in this process: (exit code, stdout, stderr)."""
    with pytest.raises(SystemExit) as exit_:
        main(list(args))
    out, err = capsys.readouterr()
    return exit_.value.code, out, err


def bvh_world_positions(path: Path, frame: int) -> dict[str, np.ndarray]:
    """Forward kinematics of one BVH frame, computed here from the Euler channels: each joint at
    its parent's position plus the parent's rotation applied to its OFFSET (or its position
    channels), rotations composed in channel order."""
    bvh = read_bvh(path)
    axes = {"X": 0, "Y": 1, "Z": 2}

    def rotation(axis: str, degrees: float) -> np.ndarray:
        c, s = np.cos(np.radians(degrees)), np.sin(np.radians(degrees))
        i, j = (axes[axis] + 1) % 3, (axes[axis] + 2) % 3
        m = np.eye(3)
        m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
        return m

    values = iter(bvh.motion[frame])
    world: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    for joint, channels in enumerate(bvh.channels):
        local, offset = np.eye(3), bvh.offsets[joint].copy()
        for channel in channels:
            value = next(values)
            if channel.endswith("rotation"):
                local = local @ rotation(channel[0], value)
            else:
                offset[axes[channel[0]]] = value
        parent = bvh.parents[joint]
        if parent < 0:
            world[joint] = (offset, local)
        else:
            position, orientation = world[parent]
            world[joint] = (position + orientation @ offset, orientation @ local)
    return {name: world[j][0] for j, name in enumerate(bvh.joint_names)}


def test_the_readme_command_bakes_amber_and_alfonse_on_the_original_rest_pose(repo, tmp_path, capsys):
    code, out, err = embr(capsys, *THE_COMMAND[:-5], str(tmp_path / "index.npz"), *THE_COMMAND[-4:])
    assert code == 0, err
    assert "a scene: Amber.npz, Alfonse.npz" in out
    scene = Scene.load(tmp_path / "index.npz")
    tracks = {t.character: t for t in scene.tracks}
    assert set(tracks) == {"Amber", "Alfonse"} and tracks["Amber"].fps == pytest.approx(50)
    assert scene.placement("Amber").position[0] > 0 > scene.placement("Alfonse").position[0]
    expected = bvh_world_positions(repo / NEUTRAL, 0)
    eyes = expected["leyeEnd"] - expected["reyeEnd"]  # the reference's figures: 6.6 cm apart, at z 0.71
    assert eyes[0] == pytest.approx(0.066, abs=0.002) and expected["leyeEnd"][2] == pytest.approx(0.714, abs=0.005)
    for track in (tracks["Amber"], tracks["Alfonse"]):
        for joint in ("root", "headEnd", "leyeEnd", "lhand", "rhand", "foot.Left", "3Dist.Right"):
            assert np.allclose(track.world_position[0, track.joint_names.index(joint)], expected[joint], atol=1e-6)
    # Amber raised her right index finger (hands_index, a pose from --poses); Alfonse stood still
    amber, alfonse = tracks["Amber"], tracks["Alfonse"]
    hand = amber.joint_names.index("rhand")
    assert np.abs(amber.world_position[:, hand] - expected["rhand"]).max() > 0.1
    assert np.abs(alfonse.world_position - alfonse.world_position[0]).max() < 1e-9  # no plugin breathes or sways


def test_a_configuration_may_name_its_skeleton_and_declare_morphs_without_a_mesh(shared, tmp_path):
    bvh = tmp_path / "tiny.bvh"
    bvh.write_text(TWO_JOINTS)
    path = tmp_path / "tiny.xml"
    path.write_text(TINY.format(skeleton='<embr:skeleton file="tiny.bvh" frame="1"/>'))
    character = load_character(path)
    assert character.mesh is None and character.layout.morph_names == ("smile",)
    assert character.layout.shader_names == ("blushing",)  # none declared: the original Amber's
    assert np.allclose(character.skeleton.rest_rotation[1], [0, 0, np.sqrt(0.5), np.sqrt(0.5)])
    assert np.allclose(character.skeleton.rest_translation[0], [0, 0, 1])
    (spec,) = parse_config(path.read_bytes(), str(path), tmp_path)
    assert spec.skeleton == (bvh, 1, 3)
    # one folder as both poses and clips
    path.write_text(
        TINY.format(
            skeleton='<embr:skeleton file="tiny.bvh"/>\n    <embr:poses directory="."/><embr:clips directory="."/>'
        )
    )
    both = load_character(path)
    assert both.pose("tiny").joint_names == ("root", "arm") and both.clip("tiny").duration == pytest.approx(0.04)
    # relative to the configuration, as every path in it
    far = tmp_path / "configs"
    far.mkdir()
    (far / "neutral.xml").write_text(
        TINY.format(
            skeleton=f'<embr:skeleton file="{os.path.relpath(shared / "corpus/embr/bvh/poseNeutral.bvh", far)}"/>'
        )
    )
    assert len(load_character(far / "neutral.xml").skeleton) == 71


def test_skeleton_option_takes_a_frame(tmp_path, capsys):
    (tmp_path / "tiny.bvh").write_text(TWO_JOINTS)
    (tmp_path / "tiny.xml").write_text(TINY.format(skeleton=""))
    (tmp_path / "smile.embr").write_text(SMILE)
    code, out, err = embr(
        capsys,
        "bake",
        str(tmp_path / "smile.embr"),
        "--character",
        str(tmp_path / "tiny.xml"),
        "--skeleton",
        f"{tmp_path / 'tiny.bvh'}:1",
        "-o",
        str(tmp_path / "smile.npz"),
    )
    assert code == 0, err
    track = PoseTrack.load(tmp_path / "smile.npz")
    assert track.character == "Tiny" and track.morph_names == ("smile",)
    assert track.morph_weights[:, 0].max() == pytest.approx(1.0)
    assert np.allclose(track.world_position[0, 1], [0, 0.3, 1])  # the root where frame 1 puts it
    arm = read_bvh(tmp_path / "tiny.bvh")
    assert np.allclose(track.local_rotation[0], arm.local_rotation()[1])
    assert np.allclose(read_skeleton(tmp_path / "tiny.bvh").rest_rotation, arm.local_rotation()[0])


def test_poses_folders_give_each_file_as_a_pose_and_a_clip(repo):
    kernel = Kernel(Config.default())
    amber, alfonse = scene_from_config(kernel, CONFIG, NEUTRAL, ["../shared/corpus/embr/bvh"])
    character = amber.load(kernel)
    assert "hands_fist" in character.poses and "hands_fist" in character.clips
    fist = read_bvh(repo / "../shared/corpus/embr/bvh/hands_fist.bvh")
    pose, clip = character.pose("hands_fist"), character.clip("hands_fist")
    finger = list(fist.joint_names).index("2Dist.Right")
    assert np.allclose(
        np.abs(pose.rotation[list(pose.joint_names).index("2Dist.Right")] @ fist.local_rotation()[0, finger]), 1.0
    )
    assert clip.duration == pytest.approx(0.04) and len(clip.joint_names) == 71


def test_a_skeleton_only_original_configuration_has_the_original_amber_s_channels(repo):
    character = load_character(CONFIG, "Alfonse", skeleton=read_skeleton(NEUTRAL))
    assert character.layout.morph_names == ORIGINAL_MORPHS and len(ORIGINAL_MORPHS) == 39
    assert "inspire" in ORIGINAL_MORPHS and "PhonB,M,P" in ORIGINAL_MORPHS
    assert character.layout.shader_names == ("blushing",)
    assert np.allclose(character.rest_pose().rotation, read_bvh(NEUTRAL).local_rotation()[0])


def test_a_configured_character_runs_its_own_behaviours_and_the_plugins_embr_toml_enables(repo, tmp_path):
    toml = tmp_path / "embr.toml"
    toml.write_text(
        f'[scene.Amber]\ncharacter = "{os.path.relpath(ROOT / CONFIG, tmp_path)}"\n'
        f'skeleton = "{os.path.relpath(ROOT / NEUTRAL, tmp_path)}:0"\n\n'
        "[behaviours.breathing]\nenabled = true\n"
    )
    engine = Engine(Kernel(Config.load(toml)))
    assert list(engine.instances) == ["Amber"]  # the table's character of the configuration
    running = engine.behaviours("Amber")
    assert running["blinking"] and running["breathing"]  # its configuration's, and the enabled plugin
    assert not running["saccades"] and not running["idle"]


def test_every_corpus_script_plans_on_the_original_rig_but_for_names_its_data_lacks(repo):
    """What the corpus scripts name that the original's data never had (the postures fear, joy,
    shy, shame2 and default, the idle clips) is all that may fail."""
    kernel = Kernel(Config.default())
    engine = Engine(kernel, scene_from_config(kernel, CONFIG, NEUTRAL, ["../shared/corpus/embr/bvh"]), 1)
    scripts = sorted(Path("../shared/corpus/embr/scripts").rglob("*.embr"))
    assert len(scripts) > 30
    lacking = {"default", "fear", "joy", "shy", "shame2", "idle2", "idle3", "idle4", "idle6"}
    for path in scripts:
        language = engine._frontend("", str(path), None)
        try:
            script = language.parse(path.read_text(encoding="utf-8", errors="replace"), str(path))
        except ScriptError as error:  # pragma: no cover - the message is the point
            pytest.fail(f"{path.name} does not parse:\n{error}")
        for error in engine.plan(script).errors:
            name = error.message.split("'")[1] if "'" in error.message else ""
            assert error.message.startswith(("unknown pose", "unknown clip")) and name in lacking, (
                f"{path.name}: {error.message}"
            )


@pytest.mark.parametrize(
    "change, where, message",
    [
        (["--character", "../shared/corpus/embr/config/none.xml"], "none.xml", "cannot read"),
        (["--skeleton", "../shared/corpus/embr/bvh/none.bvh"], "none.bvh", "cannot read"),
        (["--skeleton", f"{NEUTRAL}:5"], "poseNeutral.bvh", "frame 5 is out of range: the file has 2 frames"),
        (
            ["--skeleton", "../shared/corpus/embr/bvh/endian.bvh"],
            "macBuild-characterConfiguration.xml:10",
            "unknown joint 'leye' in joint group 'leye': the skeleton of ../shared/corpus/embr/bvh/endian.bvh has no "
            "such joint",
        ),
        (["--poses", "../shared/corpus/embr/none"], "none", "not a folder"),
    ],
)
def test_bad_rigs_are_refused_located_with_exit_code_2(repo, tmp_path, capsys, change, where, message):
    args = THE_COMMAND[:-5] + [str(tmp_path / "index.npz"), *THE_COMMAND[-4:]]
    option = args.index(change[0])
    args[option + 1] = change[1]
    code, _, err = embr(capsys, *args)
    assert code == 2 and where in err and message in err and "Traceback" not in err, err
    assert not (tmp_path / "index.npz").exists()


@pytest.mark.parametrize(
    "skeleton, text, line, message",
    [
        ('<embr:skeleton file="tiny.bvh" frame="2"/>', TINY, 3, '<embr:skeleton frame="2">: tiny.bvh has 2 frames'),
        ('<embr:skeleton file="gone.bvh"/>', TINY, 3, "skeleton file"),
        (
            "",
            TINY.replace("</characters>", '  <character name="Tiny"/>\n</characters>'),
            6,
            "character 'Tiny' is defined twice (first on line 2)",
        ),
    ],
)
def test_bad_configurations_are_refused_located(tmp_path, capsys, skeleton, text, line, message):
    (tmp_path / "tiny.bvh").write_text(TWO_JOINTS)
    (tmp_path / "tiny.xml").write_text(text.format(skeleton=skeleton))
    with pytest.raises(AssetError, match=f"tiny.xml:{line}: ") as error:
        load_character(tmp_path / "tiny.xml", skeleton=read_skeleton(tmp_path / "tiny.bvh"))
    assert message in str(error.value)
    code, _, err = embr(
        capsys, "character", "check", str(tmp_path / "tiny.xml"), "--skeleton", f"{tmp_path / 'tiny.bvh'}:1"
    )
    assert code == 2 and f"tiny.xml:{line}: " in err and "Traceback" not in err


def test_character_check_takes_a_skeleton_frame(repo, capsys):
    code, out, err = embr(capsys, "character", "check", CONFIG, "--skeleton", f"{NEUTRAL}:1")
    assert code == 0, err
    assert "Amber: every EMBR name the original scripts need resolves" in out


def test_the_readme_and_the_characters_page_show_that_command():
    for page in ("README.md", "docs/characters.md"):
        text = (ROOT / page).read_text().replace("\\\n", " ")
        line = next((ln for ln in text.splitlines() if ln.startswith("embr bake ../shared/corpus/embr/")), "")
        assert line.split() == ["embr", *THE_COMMAND], page
