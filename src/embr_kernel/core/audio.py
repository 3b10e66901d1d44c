"""Sound as the engine keeps it: mono int16 samples and a sample rate; WAV bytes for files.

Float samples are taken as [-1, 1] and clipped, integer ones clipped to int16, never wrapped.
"""

from __future__ import annotations

import io
import wave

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

