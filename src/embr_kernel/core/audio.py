"""Sound as the engine keeps it: mono int16 samples and a sample rate (a :class:`Sound` when it
plays at a time); WAV bytes for files.

Float samples are taken as [-1, 1] and clipped, integer ones clipped to int16, never wrapped.
"""

from __future__ import annotations

import io
import wave

import attrs
import numpy as np


def mono_samples(audio) -> np.ndarray | None:
    """``audio`` (None, or any one-axis array of numbers) as read-only int16 samples."""
    if audio is None:
        return None
    samples = np.asarray(audio)
    if samples.ndim != 1:
        raise ValueError(f"audio must be mono (one axis), not of shape {samples.shape}")
    if samples.dtype.kind == "f":
        samples = np.round(np.clip(np.nan_to_num(samples), -1.0, 1.0) * 32767.0)
    elif samples.dtype.kind in "iu":
        samples = np.clip(samples, -32768, 32767)
    else:
        raise ValueError(f"audio must be numbers, not {samples.dtype}")
    samples = samples.astype(np.int16)
    samples.flags.writeable = False
    return samples


def wav_bytes(samples: np.ndarray, rate: int) -> bytes:
    """A 16-bit mono PCM WAV file of ``samples`` at ``rate`` Hz."""
    out = io.BytesIO()
    with wave.open(out, "wb") as file:
        file.setnchannels(1)
        file.setsampwidth(2)
        file.setframerate(rate)
        file.writeframes(np.asarray(samples, dtype="<i2").tobytes())
    return out.getvalue()


CUT_FADE = 0.03  # seconds a sound cut short takes to fall silent
MAX_RATE = 384_000  # samples a second: the most a sound is taken at


def _rate(instance, attribute, value: int) -> None:
    if not isinstance(value, int) or isinstance(value, bool) or not 1 <= value <= MAX_RATE:
        raise ValueError(f"a sound's rate must be a whole number of Hz from 1 to {MAX_RATE:,}, got {value!r}")


def _finite(instance, attribute, value) -> None:
    if value is not None and not (isinstance(value, (int, float)) and np.isfinite(value)):
        raise ValueError(f"a sound's {attribute.name} must be a finite number of seconds, got {value!r}")


@attrs.frozen(eq=False)
class Sound:
    """Audio the engine plays: mono samples from engine time ``start`` on one instance (a speech's
    voice), named so that a later word on it (``cut``: where an interruption stops it) replaces it."""

    samples: np.ndarray = attrs.field(converter=mono_samples)
    rate: int = attrs.field(validator=_rate)
    start: float = attrs.field(validator=_finite)
    instance: str = ""
    name: str = ""
    cut: float | None = attrs.field(default=None, validator=_finite)

    def __attrs_post_init__(self) -> None:
        if self.samples is None:
            raise ValueError("a sound needs its samples")

    @property
    def duration(self) -> float:
        return len(self.samples) / self.rate

    @property
    def end(self) -> float:
        """When it falls silent: its last sample, or its cut's fade."""
        whole = self.start + self.duration
        return whole if self.cut is None else min(whole, max(self.cut, self.start) + CUT_FADE)
