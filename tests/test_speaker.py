"""Live sound: the engine's sounds on an output stream as its time passes (a fake backend here:
the device's callback pulled by the test), the clock following the stream, and one line where no
sound can be played."""

import numpy as np
import pytest

from embr_kernel import Config, Kernel
from embr_kernel.core.audio import Sound
from embr_kernel.core.character import Character
from embr_kernel.engine import Engine
from embr_kernel.engine.scene import InstanceSpec
from embr_kernel.output.speaker import BLOCK, RATE, open_speaker

from .avatars import chain_skeleton

FRAME = 1 / 60
QUIET = [(f"behaviours.{n}.enabled", False, "test") for n in ("breathing", "idle", "saccades", "gaze", "blinking")]


class FakeStream:
    """What an output device does: it asks for the next block, now and then."""

    latency = 0.0

    def __init__(self, rate, block, callback):
        self.rate, self.block, self.callback, self.heard, self.closed = rate, block, callback, [], False

    def pull(self) -> None:
        out = np.zeros((self.block, 1), np.int16)
        self.callback(out, self.block, None, None)
        self.heard.append(out[:, 0].copy())

    def samples(self) -> np.ndarray:
        return np.concatenate(self.heard)

    def close(self) -> None:
        self.closed = True


def _engine() -> Engine:
    """An engine with the default character where it is installed, else a one-joint one (the kernel alone)."""
    kernel = Kernel(Config.load(use_working_directory=False, environ={}, overrides=QUIET))
    if "default" in kernel.characters.names():
        return Engine(kernel)
    tiny = Character("tiny", chain_skeleton(["root"], [-1], [[0.0, 0.0, 0.0]]))
    return Engine(kernel, scene=[InstanceSpec("Amber", "tiny")], characters={"tiny": tiny})


def _live(engine, speaker, seconds: float) -> None:
    """A live run: frames made at the speaker's clock while the device pulls blocks."""
    while sum(len(block) for block in speaker.stream.heard) < seconds * RATE:
        speaker.stream.pull()
        engine.advance(max(speaker.clock(), engine.time))


def _onset(samples: np.ndarray) -> float:
    return int(np.argmax(np.abs(samples) > 32767 * 10 ** (-40 / 20))) / RATE


def test_a_sound_is_heard_from_its_start_and_the_clock_follows_the_stream():
    engine = _engine()
    tone = (np.sin(2 * np.pi * 440 * np.arange(11_025) / 22_050) * 0.5 * 32767).astype(np.int16)
    speaker = open_speaker(engine, FakeStream)
    engine.play(Sound(tone, 22_050, 0.5, name="tone"))
    _live(engine, speaker, 1.2)
    heard = speaker.stream.samples()
    assert abs(_onset(heard) - 0.5) <= 1 / RATE * 2  # to the sample, resampled to the stream's rate
    assert abs(len(heard[np.abs(heard) > 0]) / RATE - 0.5) <= 0.01  # all of it, once
    assert abs(engine.time - len(heard) / RATE) <= BLOCK / RATE  # the frames keep to what is heard
    speaker.close()
    assert speaker.stream.closed


def test_a_later_sound_of_a_name_cuts_the_earlier_where_the_stream_is():
    engine = _engine()
    tone = (np.sin(2 * np.pi * 440 * np.arange(44_100) / 44_100) * 0.5 * 32767).astype(np.int16)
    speaker = open_speaker(engine, FakeStream)
    sound = engine.play(Sound(tone, 44_100, 0.2, name="s"))
    _live(engine, speaker, 0.5)
    engine.play(Sound(sound.samples, sound.rate, sound.start, name="s", cut=0.6))
    _live(engine, speaker, 1.5)
    heard = np.abs(speaker.stream.samples())
    assert heard[int(0.55 * RATE) : int(0.6 * RATE)].max() > 10_000 and heard[int(0.64 * RATE) :].max() == 0


def test_a_speech_is_heard_from_its_start(tmp_path):
    pytest.importorskip("embr_speech_espeak", reason="embr-speech-espeak is not installed")
    engine = _engine()
    speaker = open_speaker(engine, FakeStream)
    engine.submit("BEGIN SPEECH\n  SPEECH_ID:s CHARACTER:Amber START:+500 VOICE:en-us\n  TEXT:Hello there.\nEND\n")
    (sound,) = engine.sounds()
    _live(engine, speaker, 0.5 + sound.duration + 0.2)
    voiced = _onset(sound.samples.astype(np.float64)) * RATE / sound.rate  # its own first sound
    assert abs(_onset(speaker.stream.samples()) - (0.5 + voiced)) <= FRAME


def test_without_an_output_one_line_says_why_and_nothing_is_left_listening():
    engine, lines = _engine(), []

    def no_portaudio(rate, block, callback):
        raise OSError("PortAudio library not found")

    assert open_speaker(engine, no_portaudio, lines.append) is None
    assert lines == ["audio playback off: PortAudio library not found"]
    assert engine._subscribers == []
    try:
        import sounddevice  # noqa: F401 - present and working: a device may be there
    except ImportError:
        assert open_speaker(engine, notice=lines.append) is None
        assert lines[-1] == "audio playback off: sounddevice is not installed (pip install 'embr-kernel[playback]')"
    except OSError:
        assert open_speaker(engine, notice=lines.append) is None and lines[-1].startswith("audio playback off: ")
