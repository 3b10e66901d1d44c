"""The main job from the command line: embr bake, embr run, embr demo; the corpus baked whole;
the README's embedding example."""

import importlib.util
import re
from pathlib import Path

import numpy as np
import pytest

from embr_kernel import Kernel
from embr_kernel.core.errors import ScriptError
from embr_kernel.core.placement import Placement
from embr_kernel.engine import Engine, read_events
from embr_kernel.output.track import PoseTrack

from .conftest import embr_env, run_embr

pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")
pytest.importorskip("embr_actuator_skeletal", reason="embr-actuator-skeletal is not installed")

ROOT = Path(__file__).resolve().parents[1]
WAVE = """TIME_RESET
BEGIN K_POSE_SEQUENCE
  CHARACTER:Alfonse
  START:100
  BEGIN K_POSE
    TIME_POINT:+500
    HOLD:300
    BEGIN POSITION_CONSTRAINT
      BODY_GROUP:rarm
      JOINT:rhand
      TARGET:-0.3;-0.12;0.62
      FEEDBACK_ID:up
    END
  END
END
"""


def test_embr_bake_writes_the_track_and_its_feedback(tmp_path):
    script = tmp_path / "wave.embr"
    script.write_text(WAVE)
    result = run_embr("bake", str(script), "-o", str(tmp_path / "wave.npz"), "--fps", "50")
    assert result.returncode == 0, result.stderr
    track = PoseTrack.load(tmp_path / "wave.npz")
    assert track.fps == pytest.approx(50) and track.character == "Amber"
    events = read_events(tmp_path / "wave.feedback.jsonl")
    key = next(e for e in events if e.kind == "key")
    assert key.feedback_ids == ("up",) and 0 <= key.actual - key.scheduled <= 1 / 50 + 1e-9
    hand = track.joint_names.index("wrist.R")
    assert np.linalg.norm(track.world_position[track.frame_at(0.7), hand] - [-0.3, -0.12, 0.62]) < 0.01


def test_a_bad_script_is_reported_located_without_a_traceback(tmp_path):
    script = tmp_path / "bad.embr"
    script.write_text(WAVE.replace("rarm", "rarn"))
    result = run_embr("bake", str(script), "-o", str(tmp_path / "bad.npz"))
    assert result.returncode != 0 and "Traceback" not in result.stderr
    assert f"{script}:8:" in result.stderr and "rarm" in result.stderr  # the constraint, closest name
    assert not (tmp_path / "bad.npz").exists()


def test_embr_run_renders_a_video(tmp_path, embr):
    script = tmp_path / "wave.embr"
    script.write_text(WAVE)
    result = run_embr("run", str(script), "-o", str(tmp_path / "wave.gif"), "--size", "160x120", "--fps", "10")
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "wave.gif").stat().st_size > 1000 and (tmp_path / "wave.feedback.jsonl").exists()
    headless = {k: v for k, v in embr_env().items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    live = embr("run", str(script), env=headless)
    assert live.returncode != 0 and "no display" in live.stderr


@pytest.mark.slow
def test_embr_demo_waves_points_nods_smiles_and_blushes(tmp_path):
    (tmp_path / "embr.toml").write_text('size = "320x240"\n')  # a quarter of the default's pixels to render
    result = run_embr("demo", "-o", str(tmp_path / "demo.mp4"), cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    events = read_events(tmp_path / "demo.feedback.jsonl")
    keys = [e for e in events if e.kind == "key"]
    assert len(keys) >= 10 and all(0 <= e.actual - e.scheduled <= 1 / 30 + 1e-9 for e in keys)
    if importlib.util.find_spec("embr_speech_espeak") is not None:  # she says her greeting as she waves
        said = {f: e.scheduled for e in events if e.kind == "mark" for f in e.feedback_ids}
        assert said["greeting:start"] == pytest.approx(0.5) and said["greeting:end"] < 4.0
        assert "with sound" in result.stdout + result.stderr
    # the same performance, baked: the hand is above the shoulder while it waves
    from embr_character_default import DEMO

    engine = Engine()
    engine.submit(DEMO.read_text(), str(DEMO))
    track = engine.bake(fps=30)["Amber"]
    character = engine.instance("Amber").character
    wave = [e.actual for e in events if e.feedback_ids and e.feedback_ids[0].startswith("wave")]
    for t in wave:
        f = track.frame_at(t)
        assert (
            track.world_position[f, character.joint("rhand")][2]
            > track.world_position[f, character.joint("rhumerus")][2] + 0.05
        )
    # and the cheeks are redder in the frames of the blush than before it
    blush = next(e.actual for e in events if "blush" in e.feedback_ids)
    frames = _frames(tmp_path / "demo.mp4", [int(round((blush - 2.0) * 30)), int(round((blush + 0.5) * 30))])
    from embr_kernel import Kernel
    from embr_kernel.output.camera import Camera

    kernel = Kernel()
    camera = Camera.parse(kernel.config["camera"], [(character, Placement())])
    redness = []
    for image, t in zip(frames, (blush - 2.0, blush + 0.5), strict=True):
        f = track.frame_at(t)
        cheeks = [
            track.world_position[f, character.joint(eye)] + [side * 0.012, -0.01, -0.035]
            for eye, side in (("leye", 1), ("reye", -1))
        ]
        values = []
        for column, row in camera.project(np.array(cheeks), (image.shape[1], image.shape[0])):
            patch = image[int(row) - 2 : int(row) + 3, int(column) - 2 : int(column) + 3].astype(float)  # 5×5
            values.append(np.mean(patch[..., 0] - patch[..., 1]))
        redness.append(np.mean(values))
    assert redness[1] > redness[0] + 5, redness


def _frames(video: Path, indices):
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(video))
    meta = next(reader)
    width, height = meta["size"]
    wanted, found = set(indices), {}
    for i, raw in enumerate(reader):
        if i in wanted:
            found[i] = np.frombuffer(raw, dtype=np.uint8).reshape(height, width, 3)
        if len(found) == len(wanted):
            break
    return [found[i] for i in indices]


def test_every_corpus_script_bakes_on_the_default_character(shared):
    scripts = sorted((shared / "corpus" / "embr" / "scripts").rglob("*.embr"))
    assert len(scripts) > 30
    kernel = Kernel()
    for path in scripts:
        engine = Engine(kernel)
        try:
            engine.submit(path.read_text(encoding="utf-8", errors="replace"), str(path))
        except ScriptError as error:  # pragma: no cover - the message is the point
            pytest.fail(f"{path.name} rejected:\n{error}")
        track = engine.bake(fps=8)["Amber"]  # every script through the whole engine: few frames do
        assert np.isfinite(track.local_rotation).all() and np.isfinite(track.world_position).all()


def test_the_readme_embedding_example_runs(tmp_path, monkeypatch):
    readme = (ROOT / "README.md").read_text()
    block = re.search(r"```python\n(from embr_kernel\.engine import Engine.*?)```", readme, re.S)
    assert block, "README lacks the embedding example"
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(block.group(1), "README.md", "exec"), namespace)
    assert namespace["tracks"]["Amber"].frames > 10 and namespace["events"]
