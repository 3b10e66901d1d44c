"""embr snapshot / render / view / track from the command line; renderers switched by configuration."""

import os
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from .conftest import embr_env, run_embr

pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")
pytest.importorskip("embr_renderer_moderngl", reason="embr-renderer-moderngl is not installed")


def test_snapshot_writes_a_picture(tmp_path):
    result = run_embr(
        "snapshot",
        "--size",
        "160x120",
        "--pose",
        "hands_fist",
        "--morph",
        "ExpSmileOpen=0.5",
        "--shader",
        "blushing=1",
        "-o",
        str(tmp_path / "rest.png"),
    )
    assert result.returncode == 0, result.stderr
    image = np.asarray(Image.open(tmp_path / "rest.png"))
    assert image.shape == (120, 160, 3) and image.std() > 10


def test_an_open_vowel_and_a_bilabial_differ_in_the_mouth_and_only_there(tmp_path):
    faces = {}
    for viseme in ("Phonaah", "PhonB,M,P"):
        out = tmp_path / f"{viseme[:5]}.png"
        result = run_embr("snapshot", "--morph", f"{viseme}=1", "--camera", "face", "--size", "256x256", "-o", str(out))
        assert result.returncode == 0, result.stderr
        faces[viseme] = np.asarray(Image.open(out).convert("RGB")).astype(float)
    changed = np.abs(faces["Phonaah"] - faces["PhonB,M,P"]).sum(axis=-1) > 30
    rows, columns = np.nonzero(changed)
    assert changed[150:215, 90:170].sum() >= 500  # the mouth, open against closed
    assert changed[:100].sum() == 0  # eyes, brows and hair stay as they are
    assert 150 <= rows.mean() <= 200 and 100 <= columns.mean() <= 150


@pytest.mark.parametrize(
    "args, message",
    [
        (["--morph", "ExpSmileOpn=1"], "unknown morph 'ExpSmileOpn' (did you mean 'ExpSmileOpen'?)"),
        (["--pose", "hands_fst"], "unknown pose 'hands_fst' (did you mean 'hands_fist'?)"),
        (["--size", "big"], "size 'big': expected WIDTHxHEIGHT"),
        (["--camera", "sideways"], "camera 'sideways': expected one of upper, full, face or x,y,z@tx,ty,tz"),
        (["--renderer", "ogre"], "unknown renderer 'ogre'"),
    ],
)
def test_snapshot_errors_are_one_line(tmp_path, args, message, embr):
    result = embr("snapshot", *args, "-o", str(tmp_path / "x.png"))
    assert result.returncode != 0 and message in result.stderr and "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


@pytest.fixture(scope="module")
def tracks(tmp_path_factory, shared):
    """shrug.npz (from a BVH) and moods.npz (two poses, 0.5 s each at 12 fps: 13 frames), made once
    by ``embr track`` in its own process; the tests render them."""
    folder = tmp_path_factory.mktemp("tracks")
    result = run_embr(
        "track", "from-bvh", str(shared / "corpus/embr/bvh/shrug.bvh"), "--fps", "10", "-o", str(folder / "shrug.npz")
    )
    assert result.returncode == 0, result.stderr
    result = run_embr(
        "track", "from-pose", "joy", "fear", "--seconds", "0.5", "--fps", "12", "-o", str(folder / "moods.npz")
    )
    assert result.returncode == 0, result.stderr
    return folder


@pytest.fixture
def moods(tracks):
    return tracks / "moods.npz"


def test_render_writes_a_playable_mp4_with_the_right_frames(tmp_path, tracks, moods, embr):
    result = run_embr("render", str(moods), "-o", str(tmp_path / "moods.mp4"), "--size", "160x120")
    assert result.returncode == 0, result.stderr
    assert "13 frames" in result.stdout and "at 12 fps" in result.stdout
    import imageio_ffmpeg

    frames = imageio_ffmpeg.read_frames(str(tmp_path / "moods.mp4"))
    meta = next(frames)
    assert meta["fps"] == 12 and meta["size"] == (160, 120) and sum(1 for _ in frames) == 13
    result = embr("render", str(tracks / "shrug.npz"), "-o", str(tmp_path / "frames/"), "--size", "64x48")
    assert result.returncode == 0, result.stderr
    assert len(list((tmp_path / "frames").glob("frame_*.png"))) >= 1


def test_render_a_gif_with_pyvista_chosen_in_embr_toml(tmp_path, moods, embr):
    pytest.importorskip("embr_renderer_pyvista", reason="embr-renderer-pyvista is not installed")
    (tmp_path / "embr.toml").write_text('renderer = "pyvista"\nsize = "96x72"\n')
    result = embr("render", str(moods), "-o", str(tmp_path / "moods.gif"), cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    gif = Image.open(tmp_path / "moods.gif")
    assert gif.n_frames == 13 and gif.size == (96, 72)


def test_without_pyvista_moderngl_still_works_and_pyvista_is_a_clear_error(tmp_path, embr):
    env = embr_env(EMBR_DISABLE_PLUGINS="embr-renderer-pyvista")
    assert embr("snapshot", "--size", "64x48", "-o", str(tmp_path / "a.png"), env=env).returncode == 0
    result = embr("snapshot", "--renderer", "pyvista", "-o", str(tmp_path / "b.png"), env=env)
    assert result.returncode == 2
    assert result.stderr.strip() == (
        "embr: error: unknown renderer 'pyvista'; available: moderngl; install it with: "
        "pip install embr-renderer-pyvista"
    )


def test_a_track_of_another_character_is_refused(tmp_path, moods, embr):
    data = dict(np.load(moods))
    data["joint_names"] = data["joint_names"][::-1]
    np.savez(tmp_path / "bad.npz", **data)
    result = embr("render", str(tmp_path / "bad.npz"), "-o", str(tmp_path / "bad.mp4"))
    assert result.returncode == 1 and "joints differ from character 'default': same names, other order" in result.stderr


@pytest.mark.filterwarnings("ignore:.*DISPLAY environment variable is missing")  # glfw's, in-process
def test_view_without_a_display_says_so(moods, embr):
    env = {k: v for k, v in embr_env().items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    result = embr("view", str(moods), env=env)
    assert result.returncode == 1 and "no display" in result.stderr and "Traceback" not in result.stderr


@pytest.fixture
def display():
    """A virtual display (Xvfb) for the test, as ``:N``."""
    if shutil.which("Xvfb") is None:
        pytest.skip("Xvfb is not installed (apt-get install xvfb)")
    number = 100 + os.getpid() % 800  # per process: two suites at once must not share one
    server = subprocess.Popen(
        ["Xvfb", f":{number}", "-screen", "0", "800x600x24", "-nolisten", "tcp"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        ready = time.monotonic() + 10
        while not Path(f"/tmp/.X11-unix/X{number}").exists() and time.monotonic() < ready:
            time.sleep(0.05)  # the server listens once its socket is there
        yield f":{number}"
    finally:
        server.terminate()
        server.wait(timeout=10)


def test_view_opens_a_window_under_xvfb(moods, display):
    result = run_embr("view", str(moods), "--seconds", "1.5", "--size", "320x240", env=embr_env(DISPLAY=display))
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("shown ") and int(result.stdout.split()[1]) >= 3


def test_a_live_run_without_an_audio_device_says_so_in_one_line_and_plays(display, tmp_path):
    # CI has no PortAudio (or no sounddevice): the run goes on silent, the reason told once
    (tmp_path / "s.embr").write_text(
        "BEGIN K_POSE_SEQUENCE\n  CHARACTER:Amber\n  BEGIN K_POSE\n    TIME_POINT:+500\n"
        "    BEGIN MORPH_TARGET\n      MORPH_KEY:ExpSmileOpen\n      MORPH_VALUE:1\n    END\n  END\nEND\n"
    )
    result = run_embr(
        "run", str(tmp_path / "s.embr"), "--seconds", "1", "--size", "160x120", env=embr_env(DISPLAY=display)
    )
    assert result.returncode == 0, result.stderr
    assert [line for line in result.stderr.splitlines() if line.startswith("audio playback off: ")]
    assert result.stdout.startswith("shown ") and "Traceback" not in result.stderr
