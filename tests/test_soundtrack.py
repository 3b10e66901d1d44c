"""Sounds mixed into a soundtrack: placed to the sample, resampled, faded where cut, limited where
they overlap past full scale (never wrapped); and the Sound's own checks."""

import numpy as np
import pytest

from embr_kernel.core.audio import CUT_FADE, Sound
from embr_kernel.output.soundtrack import mix, mix_rate


def _tone(hz: float, seconds: float, rate: int, level: float = 0.5) -> np.ndarray:
    t = np.arange(int(seconds * rate)) / rate
    return np.round(level * 32767 * np.sin(2 * np.pi * hz * t)).astype(np.int16)


def test_a_sound_lies_at_its_start_to_the_sample():
    tone = _tone(440, 0.5, 22050)
    track = mix([Sound(tone, 22050, 1.0)], 0.0, 3.0)
    assert track.dtype == np.int16 and len(track) == 3 * 22050 and not track.flags.writeable
    assert not track[:22050].any() and np.array_equal(track[22050 : 22050 + len(tone)], tone)
    assert not track[22050 + len(tone) :].any()
    # a window that begins inside it: the rest of it, at once
    assert np.array_equal(mix([Sound(tone, 22050, 1.0)], 1.25, 2.0)[: len(tone) - 5512], tone[5512:])


def test_a_sound_at_another_rate_keeps_its_pitch_and_length():
    sounds = [Sound(_tone(440, 1.0, 16000), 16000, 0.0), Sound(_tone(1000, 0.1, 48000), 48000, 2.0)]
    assert mix_rate(sounds) == 48000 and mix_rate([]) == 0
    track = mix(sounds, 0.0, 1.0)
    spectrum = np.abs(np.fft.rfft(track.astype(float)))
    assert np.fft.rfftfreq(len(track), 1 / 48000)[spectrum.argmax()] == pytest.approx(440, abs=1)
    assert np.abs(track).max() == pytest.approx(0.5 * 32767, rel=0.02)


def test_a_cut_sound_fades_out_and_is_silent_after():
    tone = _tone(200, 1.0, 10000)
    cut = Sound(tone, 10000, 0.0, name="s", cut=0.4)
    assert cut.end == pytest.approx(0.4 + CUT_FADE) and Sound(tone, 10000, 0.0).end == 1.0
    track = mix([cut], 0.0, 1.0)
    assert np.array_equal(track[:4000], tone[:4000])
    fading = np.abs(track[4000:4300].astype(float)) / np.maximum(np.abs(tone[4000:4300].astype(float)), 1)
    assert np.all(np.diff(fading[np.abs(tone[4000:4300]) > 1000]) <= 1e-3)  # only ever falls
    assert not track[4300:].any()


def test_overlapping_sounds_are_limited_never_wrapped():
    loud = _tone(300, 1.0, 8000, level=0.9)
    track = mix([Sound(loud, 8000, 0.0), Sound(loud, 8000, 0.5)], 0.0, 2.0)
    total = np.zeros(16000)
    total[:8000] += loud
    total[4000:12000] += loud
    assert np.abs(track.astype(int)).max() <= 32767
    big = np.abs(total) > 1000
    assert np.all(np.sign(track[big]) == np.sign(total[big]))  # no wrap-around
    assert np.array_equal(track[:4000], loud[:4000])  # full gain before the overlap
    recovered = slice(8000 + 800, 12000)  # the release is 50 ms (400 samples) after the overlap
    assert np.abs(track[recovered].astype(int) - total[recovered]).max() <= 1


@pytest.mark.parametrize(
    "arguments, message",
    [
        ((np.zeros((2, 10)), 8000, 0.0), "mono"),
        ((np.zeros(10), 0, 0.0), "rate"),
        ((np.zeros(10), 8000.5, 0.0), "rate"),
        ((np.zeros(10), 8000, float("nan")), "start"),
        ((None, 8000, 0.0), "samples"),
    ],
)
def test_a_sound_checks_what_it_is_given(arguments, message):
    with pytest.raises(ValueError, match=message):
        Sound(*arguments)
