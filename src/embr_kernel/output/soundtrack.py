"""A soundtrack: the sounds the engine played (speech audio), mixed into one mono int16 signal.

Each sound is resampled to the mix's rate (polyphase, ``scipy.signal.resample_poly``) and laid at
its start, to the sample; a sound cut short (an interrupted speech) fades out over
:data:`CUT_FADE` from its cut. Where sounds overlap past full scale a limiter lowers the gain
(instant attack, :data:`RELEASE` back), so the sum is never clipped hard or wrapped.
"""

from __future__ import annotations

from collections.abc import Iterable
from math import gcd

import numpy as np

from embr_kernel.core.audio import CUT_FADE, Sound, wav_bytes
from embr_kernel.output.track import PoseTrack, Scene

RELEASE = 0.05  # seconds the limiter takes to come back to full gain
FULL_SCALE = 32767.0


def mix_rate(sounds: Iterable[Sound]) -> int:
    """The rate a mix of ``sounds`` keeps every one of them at: the highest (0: none)."""
    return max((s.rate for s in sounds), default=0)


def mix(sounds: Iterable[Sound], start: float, end: float, rate: int | None = None) -> np.ndarray:
    """``sounds`` over engine seconds [start, end) at ``rate`` Hz (default :func:`mix_rate`), as
    read-only int16 samples; what lies outside the window is left out."""
    sounds = list(sounds)
    rate = rate or mix_rate(sounds)
    length = max(0, int(round((end - start) * rate)))
    total = np.zeros(length, dtype=np.float64)
    for sound in sounds:
        samples = at_rate(sound, rate)
        first = int(round((sound.start - start) * rate))
        lo, hi = max(first, 0), min(first + len(samples), length)
        if hi > lo:
            total[lo:hi] += samples[lo - first : hi - first]
    out = np.round(_limited(total, rate)).astype(np.int16)
    out.flags.writeable = False
    return out


def at_rate(sound: Sound, rate: int) -> np.ndarray:
    """The sound's samples as floats at ``rate`` Hz, faded out from its cut (if any)."""
    samples = sound.samples.astype(np.float64)
    if sound.rate != rate:
        from scipy.signal import resample_poly

        common = gcd(sound.rate, rate)
        samples = resample_poly(samples, rate // common, sound.rate // common)
    if sound.cut is not None:
        at = max(0, int(round((sound.cut - sound.start) * rate)))
        fade = max(1, int(round(CUT_FADE * rate)))
        samples = samples[: at + fade].copy()
        tail = samples[at:]
        tail *= np.linspace(1.0, 0.0, fade, endpoint=False)[: len(tail)]
    return samples


def _limited(signal: np.ndarray, rate: int) -> np.ndarray:
    """``signal`` with its gain lowered where it would pass full scale: the gain follows the
    needed reduction at once and recovers linearly over :data:`RELEASE`."""
    peak = np.abs(signal)
    if not len(signal) or peak.max() <= FULL_SCALE:
        return signal
    needed = np.minimum(1.0, FULL_SCALE / np.maximum(peak, 1e-9))
    step = 1.0 / max(1.0, RELEASE * rate)
    # recovery: gain[n] = min(needed[n], gain[n-1] + step), as a running minimum of needed[k] + (n-k)·step
    n = np.arange(len(signal))
    gain = np.minimum.accumulate(needed - n * step) + n * step
    gain = np.minimum(gain, 1.0)
    return np.clip(signal * gain, -FULL_SCALE - 1, FULL_SCALE)


def latest(sounds: Iterable[Sound], instance: str) -> list[Sound]:
    """The sounds of ``instance``, a later one of a name replacing an earlier (its cut)."""
    named: dict[str, Sound] = {}
    unnamed: list[Sound] = []
    for sound in sounds:
        if sound.instance == instance:
            if sound.name:
                named[sound.name] = sound
            else:
                unnamed.append(sound)
    return [*named.values(), *unnamed]


def with_soundtrack(track: PoseTrack, sounds: Iterable[Sound], fps: float) -> PoseTrack:
    """``track`` with the mix of its instance's ``sounds`` as its audio, from its first frame to
    the end of its last (``fps``: its frame rate); unchanged where it said nothing."""
    own = latest(sounds, track.character)
    if not own or not track.frames:
        return track
    start = float(track.time[0])
    return track.with_audio(mix(own, start, float(track.time[-1]) + 1.0 / fps), mix_rate(own))


def scene_audio(scene: Scene) -> bytes | None:
    """Every track's audio mixed from the scene's first frame, as a WAV file (None: silent)."""
    voiced = [t for t in scene.tracks if len(t.audio)]
    if not voiced:
        return None
    start = min(float(t.time[0]) for t in scene.tracks if t.frames)
    sounds = [Sound(t.audio, t.audio_rate, float(t.time[0])) for t in voiced]
    rate = mix_rate(sounds)
    return wav_bytes(mix(sounds, start, max(s.end for s in sounds), rate), rate)
