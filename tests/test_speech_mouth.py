"""The speaking mouth measured on the default character's mesh: the lip gap between the landmarks
its package names (``upperLip``, ``lowerLip``), skinned and morphed at every baked frame — open at
open vowels, closed at bilabials, at rest after the speech — and an MP4's sound that follows it."""

import subprocess

import numpy as np
import pytest

from embr_kernel import Config, Kernel
from embr_kernel.contracts.speech import PAUSE, SpeechRequest
from embr_kernel.engine import Engine
from embr_kernel.output.skinning import landmarks

from .conftest import run_embr

pytest.importorskip("embr_frontend_embrscript", reason="embr-frontend-embrscript is not installed")
pytest.importorskip("embr_speech_espeak", reason="embr-speech-espeak is not installed")
lipsync = pytest.importorskip("embr_lipsync", reason="embr-lipsync is not installed")
pytest.importorskip("embr_character_default", reason="the default character is not installed")

QUIET = [(f"behaviours.{n}.enabled", False, "test") for n in ("breathing", "idle", "saccades", "gaze", "blinking")]
SENTENCES = [  # the lip-sync timing tests' three, and two with many bilabials between open vowels
    ("en-us", "Hello, I am your virtual guide."),
    ("de", "Guten Morgen, schöne Grüße aus München, ich heiße Jürgen."),
    ("fr", "Bonjour, je suis votre guide virtuel, enchanté."),
    ("fr", "Bonjour, je m'appelle Amber, papa va bien."),
    ("en-us", "Maybe Bob bought a map of Paris, mama."),
]
OPEN, CLOSED = {"Phonaah", "Phonbigaah"}, {"PhonB,M,P"}


def _script(text: str, start: int, language: str | None = None) -> str:
    said = f" LANGUAGE:{language}" if language else ""  # else the character's voice
    return f"BEGIN SPEECH\n  SPEECH_ID:s CHARACTER:Amber START:+{start}{said}\n  TEXT:{text}\nEND\n"


def _speech(text: str, language: str | None, start: int, fps: int = 60, until: float | None = None):
    kernel = Kernel(Config.load(use_working_directory=False, environ={}, overrides=QUIET))
    engine = Engine(kernel)
    engine.submit(_script(text, start, language), "s.embr")
    track = engine.bake(until, fps)["Amber"]
    character = kernel.character("default")
    lips = landmarks(
        character, [track.pose(f, character.layout) for f in range(track.frames)], ["upperLip", "lowerLip"]
    )
    gap = np.linalg.norm(lips[:, 0] - lips[:, 1], axis=1) * 1000.0  # mm
    plan = kernel.speech_planner()(SpeechRequest(text, language=language) if language else SpeechRequest(text))
    return track, gap, plan


@pytest.mark.parametrize("language, text", SENTENCES)
def test_the_lips_part_at_open_vowels_meet_at_bilabials_and_rest_after(language, text):
    track, gap, plan = _speech(text, language, 500)
    table, rest = lipsync.phone_set("ipa"), gap[0]
    assert rest <= 2.0  # the lips meet at rest
    opened = closed = 0
    for p in (p for p in plan.phonemes if p.symbol != PAUSE):
        viseme = table.targets(p.symbol, language)[0].viseme
        at = gap[track.frame_at(0.5 + (p.start + p.end) / 2)]
        if viseme in OPEN and p.end - p.start > 0.06:
            assert at >= 5.0 and at >= rest + 3.0, (p.symbol, at)
            opened += 1
        elif viseme in CLOSED:
            assert at <= 2.0, (p.symbol, at)
            closed += 1
    assert opened >= 1 and closed >= 1, (opened, closed)
    last = max(p.end for p in plan.phonemes if p.symbol != PAUSE)
    phon = [i for i, m in enumerate(track.morph_names) if m.startswith("Phon")]
    assert track.morph_weights[track.time >= 0.5 + last + 0.15][:, phon].max() <= 0.05


def test_a_bilabial_alone_closes_the_lips_without_pushing_one_through_the_other():
    # ARKit's mouthClose closes what jawOpen opened: never beyond it (embr_kernel.core.face)
    kernel = Kernel()
    character = kernel.character("default")
    pose = character.rest_pose()
    pose.morph[character.layout.morph_names.index("PhonB,M,P")] = 1.0
    (upper, lower), *_ = landmarks(character, [character.rest_pose(), pose], ["upperLip", "lowerLip"])[1:]
    assert upper[2] - lower[2] >= -0.5e-3  # the lower lip stays below the upper one (at rest: 0.7 mm)


def test_the_mp4s_sound_has_the_tracks_samples_and_follows_the_lips(tmp_path):
    import imageio_ffmpeg

    text = "Hello, I am your virtual guide, papa."
    (tmp_path / "s.embr").write_text(_script(text, 1000))
    result = run_embr("run", str(tmp_path / "s.embr"), "-o", str(tmp_path / "s.mp4"), "--size", "64x48")
    assert result.returncode == 0, result.stderr
    ffmpeg = imageio_ffmpeg.get_ffmpeg_exe()
    probe = subprocess.run([ffmpeg, "-i", str(tmp_path / "s.mp4"), "-f", "null", "-"], capture_output=True, text=True)
    shown = int(probe.stderr.rsplit("frame=", 1)[1].split()[0])
    track, gap, _ = _speech(text, None, 1000, 30, (shown - 1) / 30)  # what embr run baked (bakes are identical)
    assert track.frames == shown
    decode = [ffmpeg, "-v", "error", "-i", str(tmp_path / "s.mp4"), "-f", "s16le", "-ac", "1"]
    decoded = np.frombuffer(
        subprocess.run([*decode, "-ar", str(track.audio_rate), "-"], capture_output=True, check=True).stdout, np.int16
    )
    assert len(decoded) == len(track.audio)
    per_frame = track.audio_rate // 30
    frames = min(len(gap), len(decoded) // per_frame)
    chunks = decoded[: frames * per_frame].astype(float).reshape(frames, per_frame)
    envelope = np.sqrt((chunks**2).mean(axis=1))

    def correlation(lag: int) -> float:  # the sound at frame t against the lips at frame t + lag
        sound, lips = envelope[max(-lag, 0) : frames - max(lag, 0)], gap[max(lag, 0) : frames - max(-lag, 0)]
        return float(np.corrcoef(sound, lips)[0, 1])

    scores = {lag: round(correlation(lag), 3) for lag in range(-5, 6)}
    best = max(scores, key=lambda lag: scores[lag])
    assert abs(best) <= 1 and scores[best] >= 0.5, scores
