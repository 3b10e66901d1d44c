"""``embr say`` and ``embr speech``: text said by the character into a video with its sound or a
WAV; a speech's sound, phonemes and mouth as files, the mouth as original-dialect EMBRScript whose
bake follows the lip-sync curves; one-line errors; without a voice, what each still does."""

import json
import subprocess
import wave

import numpy as np
import pytest

from embr_kernel import Kernel
from embr_kernel.contracts.speech import SpeechRequest
from embr_kernel.output.track import PoseTrack

from .conftest import embr_env, run_embr

pytest.importorskip("embr_frontend_embrscript", reason="embr-frontend-embrscript is not installed")
TEXT = "Hello, I am your virtual guide."


@pytest.fixture(scope="module")
def voice():
    pytest.importorskip("embr_speech_espeak", reason="embr-speech-espeak is not installed")
    return Kernel().speech_planner()


def _samples(path):
    with wave.open(str(path)) as w:
        return w.getframerate(), np.frombuffer(w.readframes(w.getnframes()), np.int16)


def test_embr_speech_writes_the_sound_the_phonemes_and_a_mouth_that_bakes_along_the_curves(voice, tmp_path):
    result = run_embr("speech", TEXT, "-o", str(tmp_path / "hello"))
    assert result.returncode == 0, result.stderr
    plan = voice(SpeechRequest(TEXT, character="Amber"))
    rate, samples = _samples(tmp_path / "hello.wav")
    assert rate == plan.sample_rate and np.array_equal(samples, plan.audio)
    listing = json.loads((tmp_path / "hello.phonemes.json").read_text())
    assert listing["planner"] == "espeak" and listing["phone_set"] == "ipa"
    assert [(p["symbol"], p["start"]) for p in listing["phonemes"]] == [
        (p.symbol, round(p.start, 6)) for p in plan.phonemes
    ]
    assert [w["text"] for w in listing["words"]] == ["Hello", "I am", "your", "virtual", "guide"]
    script = (tmp_path / "hello.embr").read_text()
    assert script.startswith(f"# says: {TEXT}\n# voice: espeak, ") and "its sound: hello.wav" in script
    checked = run_embr("check", str(tmp_path / "hello.embr"))
    assert checked.returncode == 0 and "0 errors, 0 warnings" in checked.stdout, checked.stdout
    baked = run_embr("bake", str(tmp_path / "hello.embr"), "-o", str(tmp_path / "t.npz"), "--fps", "60")
    assert baked.returncode == 0, baked.stderr
    track = PoseTrack.load(tmp_path / "t.npz")
    expected = plan.curves.at(track.time)
    during = track.time <= plan.curves.times[-1]
    for v, morph in enumerate(plan.curves.morphs):  # the generated keys' ramps: within 0.05 of the curves
        got = track.morph_weights[:, track.morph_names.index(morph)]
        assert np.abs(got[during] - expected[during, v]).max() <= 0.05, morph


def test_embr_say_makes_a_video_with_the_voice_or_a_wav(voice, tmp_path):
    import imageio_ffmpeg

    result = run_embr("say", TEXT, "-o", str(tmp_path / "hi.mp4"), "--size", "64x48", "--voice", "en-us+f3")
    assert result.returncode == 0, result.stderr
    assert "with sound" in result.stdout
    probe = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-i", str(tmp_path / "hi.mp4")], capture_output=True)
    assert b"Audio: aac" in probe.stderr and b"Video: h264" in probe.stderr
    result = run_embr("say", "Guten Tag.", "--language", "de", "-o", str(tmp_path / "hi.wav"))
    assert result.returncode == 0 and "of espeak's voice" in result.stdout, result.stderr
    rate, samples = _samples(tmp_path / "hi.wav")
    plan = voice(SpeechRequest("Guten Tag.", language="de"))
    assert rate == plan.sample_rate and np.array_equal(samples, plan.audio)


@pytest.mark.parametrize(
    "args, message",
    [
        (
            ("say", "Hi.", "--voice", "xx-nope", "-o", "a.wav"),
            "embr: error: espeak-ng has no voice 'xx-nope' (closest:",
        ),
        (("say", "Hi.", "--voice", "en-us+nope", "-o", "a.wav"), "variant 'nope'"),
        (("say", "   ", "-o", "a.wav"), "embr: error: the text to say is empty"),
        (("say", "Hi.", "--rate", "5000", "-o", "a.wav"), "--rate"),
        (("speech", "Hi.", "--language", "tlh", "-o", "x"), "'tlh'"),
    ],
)
def test_bad_requests_are_one_line_errors_and_write_nothing(voice, tmp_path, args, message):
    result = run_embr(*args, cwd=tmp_path)
    assert result.returncode != 0 and message in result.stderr and "Traceback" not in result.stderr
    assert list(tmp_path.iterdir()) == []


def test_without_a_voice_say_draws_the_estimate_and_refuses_a_wav(tmp_path):
    quiet = embr_env(EMBR_DISABLE_PLUGINS="embr-speech-espeak")
    result = run_embr("say", TEXT, "-o", str(tmp_path / "a.wav"), env=quiet)
    assert result.returncode == 1 and "no voice is installed" in result.stderr
    result = run_embr("say", TEXT, "-o", str(tmp_path / "a.png"), "--size", "64x48", env=quiet)
    assert result.returncode == 0 and "no voice is installed" in result.stderr and (tmp_path / "a.png").is_file()
    result = run_embr("speech", TEXT, "-o", str(tmp_path / "s"), env=quiet)
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png", "s.embr", "s.phonemes.json"]
    assert json.loads((tmp_path / "s.phonemes.json").read_text())["planner"] == "estimate"
