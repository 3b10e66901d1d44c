"""Sound out: what the engine plays is in the baked tracks' audio (format version 2; version-1
tracks read as silent), beside a bake as TRACK.wav, and in a rendered MP4 — to the sample, at its
time; an interrupted speech's voice stops with it."""

import subprocess
import wave

import numpy as np
import pytest

from embr_kernel import Config, Kernel
from embr_kernel.core.audio import Sound
from embr_kernel.core.errors import UsageError
from embr_kernel.engine import Engine, EventLog
from embr_kernel.output.track import PoseTrack

from .conftest import run_embr

NS = 'xmlns="http://www.bml-initiative.org/bml/bml-1.0"'
QUIET = [(f"behaviours.{n}.enabled", False, "test") for n in ("breathing", "idle", "saccades", "gaze", "blinking")]


def _engine() -> Engine:
    return Engine(Kernel(Config.load(use_working_directory=False, environ={}, overrides=QUIET)))


def _tone(seconds: float, rate: int) -> np.ndarray:
    return np.round(16000 * np.sin(2 * np.pi * 330 * np.arange(int(seconds * rate)) / rate)).astype(np.int16)


def test_a_played_sound_is_in_the_baked_track_at_its_time_and_survives_saving(tmp_path):
    engine, log = _engine(), EventLog()
    tone = _tone(0.5, 16000)
    played = engine.play(Sound(tone, 16000, 0.25, name="beep"))
    assert played.instance == "Amber" and engine.sounds() == (played,) and engine.busy_until() == 0.75
    track = engine.bake(None, 30, log=log)["Amber"]
    assert [e for e in log.events if e.kind == "sound"] == []  # played before the bake: in it all the same
    assert track.audio_rate == 16000 and len(track.audio) == int(round(track.frames / 30 * 16000))
    assert not track.audio[:4000].any() and np.array_equal(track.audio[4000 : 4000 + len(tone)], tone)
    track.save(tmp_path / "t.npz")
    again = PoseTrack.load(tmp_path / "t.npz")
    assert np.array_equal(again.audio, track.audio) and again.audio_rate == 16000
    (tmp_path / "t.wav").write_bytes(track.wav())
    with wave.open(str(tmp_path / "t.wav")) as w:
        assert (w.getframerate(), w.getnframes(), w.getnchannels()) == (16000, len(track.audio), 1)


def test_a_version_1_track_reads_as_silent(tmp_path):
    track = _engine().bake(0.2, 30)["Amber"]
    assert track.wav() is None and track.audio_rate == 0
    arrays = dict(np.load(_saved(track, tmp_path / "t.npz")))
    for name in ("audio", "audio_rate"):
        del arrays[name]
    arrays["version"] = np.array(1)
    np.savez(tmp_path / "old.npz", **arrays)
    old = PoseTrack.load(tmp_path / "old.npz")
    assert len(old.audio) == 0 and old.audio_rate == 0 and np.array_equal(old.morph_weights, track.morph_weights)


def _saved(track, path):
    track.save(path)
    return path


def test_play_checks_its_sound():
    engine = _engine()
    with pytest.raises(UsageError, match="play takes a Sound"):
        engine.play(np.zeros(10))
    with pytest.raises(Exception, match="Nobody"):
        engine.play(Sound(np.zeros(10), 8000, 0.0, instance="Nobody"))
    assert engine.sounds() == ()


bml = pytest.importorskip("embr_frontend_bml", reason="embr-frontend-bml is not installed")


@pytest.fixture(scope="module")
def voice():
    pytest.importorskip("embr_speech_espeak", reason="embr-speech-espeak is not installed")
    return Kernel().speech_planner()


def test_a_realized_speech_is_the_tracks_audio_and_an_interruption_cuts_it(voice):
    engine = _engine()
    realizer = bml.BMLRealizer(engine)
    realizer.submit(
        f'<bml {NS} id="b1"><speech id="s1" start="0.5"><text>Hello, I am your guide.</text></speech></bml>'
    )
    track = engine.bake(None, 60)["Amber"]
    (said,) = realizer.audio
    with wave.open(__import__("io").BytesIO(said.audio)) as w:
        samples = np.frombuffer(w.readframes(w.getnframes()), np.int16)
        rate = w.getframerate()
    first = int(round(0.5 * rate))
    assert track.audio_rate == rate and np.array_equal(track.audio[first : first + len(samples)], samples)
    assert not track.audio[:first].any() and not track.audio[first + len(samples) :].any()

    engine = _engine()
    realizer = bml.BMLRealizer(engine)
    realizer.submit(
        f'<bml {NS} id="b1"><speech id="s1"><text>Hello, I am your virtual guide today.</text></speech></bml>'
    )
    engine.bake(0.8, 60)
    realizer.interrupt("b1")
    cut = engine.bake(1.0, 60)["Amber"]
    assert np.abs(cut.audio[: int(0.01 * rate)].astype(int)).max() > 1000  # still speaking at the cut
    assert not cut.audio[int(0.04 * rate) :].any()  # silent 30 ms after it (and a frame's slack)


def test_embr_bake_writes_the_sound_and_the_mp4_has_it_to_the_sample(voice, tmp_path):
    import imageio_ffmpeg

    script = tmp_path / "s.xml"
    script.write_text(
        f'<bml {NS} id="b1"><speech id="s1" start="1"><text>Hello, I am your guide.</text></speech></bml>'
    )
    result = run_embr("bake", str(script), "-o", str(tmp_path / "s.npz"))
    assert result.returncode == 0, result.stderr
    assert f"and its sound {tmp_path / 's.wav'}" in result.stdout
    with wave.open(str(tmp_path / "s.wav")) as w:
        rate, wav = w.getframerate(), np.frombuffer(w.readframes(w.getnframes()), np.int16)
    track = PoseTrack.load(tmp_path / "s.npz")
    assert np.array_equal(track.audio, wav)
    onset = np.argmax(np.abs(wav) > 32767 * 10 ** (-40 / 20)) / rate
    plan = voice(_request(script))
    first_sound = next(p.start for p in plan.phonemes if p.symbol != "_")
    assert abs(onset - (1.0 + first_sound)) <= 1 / 30  # within a frame of 1 s + the first phoneme

    for name, extra in (("with.mp4", ()), ("without.mp4", ("--no-audio",))):
        result = run_embr("render", str(tmp_path / "s.npz"), "-o", str(tmp_path / name), "--size", "64x48", *extra)
        assert result.returncode == 0, result.stderr
        assert ("with sound" in result.stdout) == (not extra)
    ffmpeg = imageio_ffmpeg.get_ffmpeg_exe()
    decode = [ffmpeg, "-v", "error", "-i", str(tmp_path / "with.mp4"), "-f", "s16le", "-ac", "1", "-ar", str(rate), "-"]
    decoded = np.frombuffer(subprocess.run(decode, capture_output=True, check=True).stdout, np.int16)
    assert len(decoded) == len(wav)
    assert abs(np.argmax(np.abs(decoded) > 32767 * 10 ** (-40 / 20)) / rate - onset) <= 1 / 30
    probe = subprocess.run([ffmpeg, "-i", str(tmp_path / "without.mp4")], capture_output=True, text=True).stderr
    assert "Audio:" not in probe and "Video:" in probe


def _request(script):
    from embr_kernel.contracts.speech import SpeechRequest

    block = bml.read(script.read_text(), "x")[0][0]
    speech = block.behaviour("s1")
    return SpeechRequest(speech.text, tuple((s.id, s.offset) for s in speech.speech_syncs), character=block.character)
