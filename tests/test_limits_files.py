"""Issue 18, numbers, files and paths: every number in the configuration and on the command line
goes through one validator; outputs are checked before any work and written whole or not at all;
inputs that are not regular files, or too large, are refused before reading; no name or manifest
leads a read or a write out of its folder. Each refusal is one line and a known exit code, fast."""

from __future__ import annotations

import errno
import json
import os
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from embr_kernel.assets import files
from embr_kernel.core.errors import AssetError, ConfigError, FileError
from embr_kernel.output.track import PoseTrack, Scene
from embr_kernel.output.video import FrameWriter
from embr_kernel.plugin_system.config import Config
from embr_kernel.plugin_system.config_keys import MAX_CONFIG_DEPTH, Number, parse_number

SCRIPT = """BEGIN K_POSE_SEQUENCE
  CHARACTER:Amber
  START:0
  BEGIN K_POSE
    TIME_POINT:+400
    BEGIN POSITION_CONSTRAINT
      BODY_GROUP:rarm
      JOINT:rhand
      TARGET:-0.3;-0.12;0.62
    END
  END
END
"""
LIMIT_S = 10.0


@pytest.fixture
def command(embr, tmp_path, monkeypatch):
    """``embr ARGS`` in this process (conftest's ``embr``), in ``tmp_path``: (exit code, stdout,
    stderr, seconds)."""
    monkeypatch.chdir(tmp_path)

    def run(*args: str):
        started = time.perf_counter()
        result = embr(*args)
        return result.returncode, result.stdout, result.stderr, time.perf_counter() - started

    return run


def one_line(result, code: int, *fragments: str) -> str:
    """The single error line of a refused command, checked: exit code, no traceback, fast."""
    exit_code, out, err, seconds = result
    assert exit_code == code, (out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("embr: error: "), err
    assert "Traceback" not in err and "internal error" not in err
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    assert seconds < LIMIT_S
    return lines[0]


@pytest.fixture
def script(tmp_path) -> Path:
    path = tmp_path / "smile.embr"
    path.write_text(SCRIPT)
    return path


# -- numbers: one validator ---------------------------------------------------------------------


@pytest.mark.parametrize(
    "value, fragment",
    [
        ("nan", "finite"),
        ("inf", "finite"),
        ("0", "from 1 to 1000"),
        ("1e999", "finite"),
        ("1" * 5000, "at most 18 digits"),
        ("1" * 300, "at most 18 digits"),
        ("-3", "from 1 to 1000"),
    ],
)
def test_set_fps_is_a_finite_number_in_range(command, value, fragment):
    one_line(command("--set", f"fps={value}", "config"), 2, "fps", fragment)


@pytest.mark.parametrize(
    "value, fragment",
    [
        ("0", "from 1 to 1000, got 0"),
        ("nan", "expected a number"),
        ("inf", "expected a number"),
        ("1e999", "out of the range"),
        ("1_0", "expected a number"),
        ("١٠", "expected a number"),
        ("9" * 5000, "characters"),
    ],
)
def test_fps_on_the_command_line_never_falls_back(command, script, value, fragment):
    one_line(command("bake", str(script), "-o", "out.npz", "--fps", value), 2, "--fps", fragment)
    assert not Path("out.npz").exists()


@pytest.mark.parametrize(
    "option, value, fragment",
    [
        ("--duration", "nan", "--duration"),
        ("--duration", "-1", "from 0 to 86400 s"),
        ("--seed", "1" * 40, "--seed"),
        ("--seed", "1.5", "an integer"),
    ],
)
def test_other_numeric_options(command, script, option, value, fragment):
    one_line(command("bake", str(script), "-o", "out.npz", option, value), 2, fragment)


@pytest.mark.parametrize(
    "toml, fragment",
    [
        ("[scene.Amber]\nposition = [nan, 0.0, 0.0]\n", "embr.toml:2: scene.Amber.position"),
        ("[scene.Amber]\nheading = inf\n", "embr.toml:2: scene.Amber.heading"),
        ("[scene.Amber]\nheading = 720\n", "from -360 to 360"),
        ("[scene.Amber]\nposition = [1e9, 0, 0]\n", "each from -10000 to 10000"),
        ('[scene.""]\ncharacter = "default"\n', "'' is not an identifier"),
        ('[scene."../../PWNED"]\ncharacter = "default"\n', "'../../PWNED' is not an identifier"),
        ('size = "banana"\n', "embr.toml:1: size 'banana': expected WIDTHxHEIGHT"),
        ('size = "64x99999"\n', "from 16 to 8192"),
        ("fps = 1e999\n", "embr.toml:1: fps must be a finite number"),
        ("fps = " + "7" * 5000 + "\n", "at most 18"),
        ("[renderers.moderngl]\nmsaa = nan\n", "embr.toml:2: renderers.moderngl.msaa must be a finite number"),
    ],
)
def test_configuration_numbers_and_names(command, tmp_path, toml, fragment):
    (tmp_path / "embr.toml").write_text(toml)
    one_line(command("config"), 2, fragment)


def test_options_of_plugins_are_checked_by_every_command(command, tmp_path, script):
    pytest.importorskip(
        "embr_autonomous_blinking", reason="embr-autonomous-blinking (whose option this is) is not installed"
    )
    (tmp_path / "embr.toml").write_text('[behaviours.blinking]\nenabled = "no"\n')
    one_line(command("bake", str(script), "-o", "out.npz"), 2, "embr.toml:2", "'enabled'", "must be bool")
    assert not Path("out.npz").exists()


def test_options_of_plugins_are_checked_by_the_engine_too(tmp_path):
    pytest.importorskip(
        "embr_autonomous_blinking", reason="embr-autonomous-blinking (whose option this is) is not installed"
    )
    from embr_kernel import Config, Kernel
    from embr_kernel.core.errors import ConfigError
    from embr_kernel.engine import Engine

    (tmp_path / "embr.toml").write_text('[behaviours.blinking]\nenabled = "no"\n')
    kernel = Kernel(Config.load(tmp_path / "embr.toml", environ={}, use_working_directory=False))
    with pytest.raises(ConfigError, match="embr.toml:2.*'enabled'.*must be bool"):
        Engine(kernel)


@pytest.mark.parametrize(
    "toml",
    [
        "[" + ".".join(["t"] * 10_000) + "]\nx = 1\n",  # tables nested by name
        "a = " + "{b = " * 10_000 + "1" + "}" * 10_000 + "\n",  # inline tables
        "poses = " + "[" * 10_000 + "]" * 10_000 + "\n",  # arrays
    ],
)
def test_deeply_nested_toml_is_refused(command, tmp_path, toml):
    (tmp_path / "embr.toml").write_text(toml)
    one_line(command("config"), 2, "embr.toml", f"nested more than {MAX_CONFIG_DEPTH} deep")


def test_the_validator_reads_plain_numbers_only():
    assert parse_number("-1.5e3", "x") == -1500.0 and parse_number("+42", "x", integer=True) == 42
    for text in ("1_0", "nan", "Infinity", "0x10", "١", " ", "1e", "--1"):
        with pytest.raises(ConfigError, match="expected"):
            parse_number(text, "x")
    assert Number(1, 1000)(25, "fps") == 25
    with pytest.raises(ConfigError, match="fps must be a number from 1 to 1000, got True"):
        Number(1, 1000)(True, "fps")
    with pytest.raises(ConfigError, match="at most 18 digits"):
        Config.load(overrides=[("fps", 10**40, "--set")], use_working_directory=False, environ={})


# -- outputs: checked before any work, written whole --------------------------------------------


def test_unwritable_outputs_are_refused_before_the_bake(command, tmp_path, script):
    (tmp_path / "folder" / "x.gif").mkdir(parents=True)
    locked = tmp_path / "locked"
    locked.mkdir()
    readonly = tmp_path / "readonly.npz"
    readonly.write_bytes(b"old")
    readonly.chmod(0o444)
    locked.chmod(0o555)
    try:
        for output, reason in [
            ("missing/out.npz", "the folder missing does not exist"),
            (str(readonly), "the file is read-only"),
            ("locked/out.npz", "the folder locked is read-only"),
            ("", "an empty output name"),
        ]:
            one_line(command("bake", str(script), "-o", output, "--fps", "10"), 1, reason, output or "--output")
        one_line(command("run", str(script), "-o", "folder/x.gif"), 1, "folder/x.gif: is a folder; give a file name")
        one_line(command("render", str(script), "-o", "locked/out.mp4"), 1, "read-only")
        one_line(command("snapshot", "-o", "missing/still.png"), 1, "does not exist")
        one_line(command("track", "from-pose", "-o", str(tmp_path / "folder")), 1, "is a folder")
    finally:
        locked.chmod(0o755)
        readonly.chmod(0o644)
    assert readonly.read_bytes() == b"old" and not any(locked.iterdir())


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    target = tmp_path / "feedback.jsonl"
    target.write_text("old\n")

    def full(*args):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(files.os, "replace", full)
    with pytest.raises(FileError, match=r"feedback.jsonl: cannot write: No space left on device"):
        files.write_text(target, "new\n")
    assert target.read_text() == "old\n" and [p.name for p in tmp_path.iterdir()] == ["feedback.jsonl"]


def test_a_render_that_fails_half_way_leaves_nothing(tmp_path):
    target = tmp_path / "out.gif"
    with pytest.raises(ValueError, match="frame of shape"):
        with FrameWriter(target, (32, 32), 10) as writer:
            writer.add(np.zeros((32, 32, 3), np.uint8))
            writer.add(np.zeros((8, 8, 3), np.uint8))
    assert list(tmp_path.iterdir()) == []
    with FrameWriter(target, (32, 32), 10) as writer:
        writer.add(np.zeros((32, 32, 3), np.uint8))
    assert [p.name for p in tmp_path.iterdir()] == ["out.gif"]


# -- inputs: regular files of a bounded size, checked before reading ----------------------------


def test_inputs_that_are_not_regular_files_are_refused(command, tmp_path):
    fifo = tmp_path / "pipe.embr"
    os.mkfifo(fifo)
    for args in (
        ["check", str(fifo)],
        ["bake", str(fifo), "-o", "out.npz"],
        ["bake", "/dev/zero", "-o", "out.npz"],
        ["--config", str(fifo), "config"],
        ["render", str(fifo), "-o", "out.gif"],
    ):
        one_line(command(*args), 1, "not a regular file")
    with pytest.raises(FileError, match="is a folder, not a file"):
        files.read_bytes(tmp_path)


def test_an_input_over_the_size_limit_is_refused_before_reading(command, tmp_path):
    big = tmp_path / "big.embr"
    with open(big, "wb") as file:  # sparse: no disk is used
        file.truncate(files.MAX_INPUT_BYTES + 1)
    tracemalloc.start()
    try:
        one_line(command("check", str(big)), 1, "big.embr", "larger than the limit of 67108864 bytes")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 16 * 2**20


# -- no traversal ----------------------------------------------------------------------------------


def _track(name: str) -> PoseTrack:
    zeros = np.zeros((2, 1, 3))
    quaternions = np.tile([0.0, 0.0, 0.0, 1.0], (2, 1, 1))
    return PoseTrack(
        np.array([0.0, 0.1]),
        ("root",),
        np.array([-1]),
        quaternions,
        zeros,
        zeros,
        quaternions,
        (),
        np.zeros((2, 0)),
        (),
        np.zeros((2, 0)),
        (),
        np.zeros((2, 0)),
        name,
        "default",
    )


def test_a_scene_writes_only_inside_its_folder(tmp_path):
    scene = Scene((_track("Amber"), _track("../../PWNED")))
    with pytest.raises(ConfigError, match="'../../PWNED' is not an identifier"):
        scene.save(tmp_path / "scene")
    assert not (tmp_path / "scene").exists() and not list(tmp_path.parent.glob("PWNED*"))
    Scene((_track("Amber"),)).save(tmp_path / "scene")
    assert sorted(p.name for p in (tmp_path / "scene").iterdir()) == ["Amber.npz", "scene.json"]


@pytest.mark.parametrize("name", ["../outside.npz", "/etc/passwd", "link.npz", 7])
def test_a_scene_manifest_names_only_files_inside_its_folder(tmp_path, name):
    folder = tmp_path / "scene"
    Scene((_track("Amber"),)).save(folder)
    _track("Amber").save(tmp_path / "outside.npz")
    (folder / "link.npz").symlink_to(tmp_path / "outside.npz")
    manifest = json.loads((folder / "scene.json").read_text())
    manifest["characters"][0]["track"] = name
    (folder / "scene.json").write_text(json.dumps(manifest))
    with pytest.raises(AssetError, match="scene.json: .*(outside the scene's folder|a file name)"):
        Scene.load(folder)


def test_a_scene_manifest_placement_is_finite(tmp_path):
    folder = tmp_path / "scene"
    Scene((_track("Amber"),)).save(folder)
    manifest = json.loads((folder / "scene.json").read_text())
    manifest["characters"][0]["position"] = [float("nan"), 0, 0]
    (folder / "scene.json").write_text(json.dumps(manifest))
    with pytest.raises(AssetError, match="finite"):
        Scene.load(folder)


# -- a bake's warnings on the terminal ------------------------------------------------------------

DROPPING_BML = """<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="b1" characterId="Amber">
  <gaze id="g1" target="nowhere" start="0" end="0.4"/>
  <fancy id="f1" start="0"/>
</bml>
"""


def test_a_bake_prints_the_front_ends_warnings_once_each(command, tmp_path):
    pytest.importorskip("embr_frontend_bml", reason="embr-frontend-bml is not installed")
    (tmp_path / "drop.bml").write_text(DROPPING_BML)
    code, out, err, _ = command("bake", "drop.bml", "-o", "out.npz", "--fps", "5", "--duration", "0.4")
    assert code == 0, err
    lines = err.strip().splitlines()
    assert sum("drop.bml:2:3: warning: [NO_SUCH_TARGET] gaze 'g1'" in line for line in lines) == 1, err
    assert sum("drop.bml:3:1: warning: [PARSING_FAILURE] <fancy>" in line for line in lines) == 1, err
    assert "2 warnings" in out
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "drop.bml",
        "out.bmlfeedback.xml",
        "out.feedback.jsonl",
        "out.npz",
    ]  # no temporary left


def test_size_on_the_command_line_is_checked_before_the_bake(command, script):
    one_line(
        command("run", str(script), "-o", "out.gif", "--size", "banana"), 2, "--size 'banana': expected WIDTHxHEIGHT"
    )
    one_line(command("run", str(script), "-o", "out.gif", "--size", "8x8"), 2, "from 16 to 8192")
    assert not Path("out.gif").exists()


def test_a_deeply_nested_scene_manifest_is_refused(tmp_path):
    folder = tmp_path / "scene"
    folder.mkdir()
    (folder / "scene.json").write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(AssetError, match="nested too deeply"):
        Scene.load(folder)


def test_a_character_configuration_names_its_instances_by_identifiers(command, tmp_path, script):
    (tmp_path / "rig.xml").write_text(
        '<characters xmlns:embr="urn:embr-python:character:1">\n'
        '  <character name="../../PWNED"><embr:morph name="smile"/></character>\n'
        "</characters>\n"
    )
    one_line(
        command("bake", str(script), "--character", "rig.xml", "-o", "scene"),
        2,
        "rig.xml: <character name>",
        "'../../PWNED' is not an identifier",
    )
    assert not list(tmp_path.parent.glob("PWNED*")) and not (tmp_path / "scene").exists()
