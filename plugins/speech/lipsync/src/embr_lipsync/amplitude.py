"""Amplitude lip-sync: a recording without phoneme timings opens the jaw as loud as it sounds.

The RMS envelope (30 ms windows every 10 ms) of the vowel band (:data:`BAND`, where the first
formants are: vowels open the jaw, nasals and fricatives hardly) is gated against noise (below
:data:`GATE` of the recording's loud level, the mouth rests), followed with a 20 ms attack and an
80 ms release, and scaled so that the loud level (the 95th percentile of the voiced windows)
opens the mouth to :data:`OPEN` on ``Phonaah``, the open-jaw viseme. No shape beyond the jaw: a
warning says so where it is used.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from embr_kernel.contracts.speech import SpeechPlan, VisemeCurves

RATE = 100.0  # envelope samples a second (the hop: 10 ms)
WINDOW = 0.03  # seconds
BAND = (400.0, 2000.0)  # Hz
GATE = 0.15  # of the loud level (about −16 dB): quieter is a pause
ATTACK, RELEASE = 0.02, 0.08  # seconds
OPEN = 0.8  # the open-jaw weight at the loud level
MAX_STEP = 0.12  # the most the weight moves in 10 ms (0.2 between frames at 60 fps)
VISEME = "Phonaah"


def envelope(audio: np.ndarray, rate: int) -> tuple[np.ndarray, np.ndarray]:
    """(times, RMS) of ``audio`` (int16 mono) in :data:`BAND` every 10 ms, each over the 30 ms around it."""
    x = audio.astype(float) / 32768.0
    if rate > 2 * BAND[1]:
        x = signal.sosfilt(signal.butter(2, BAND, btype="band", fs=rate, output="sos"), x)
    hop, half = rate / RATE, int(round(WINDOW * rate / 2))
    times = np.arange(0.0, len(x) / rate + 0.5 / RATE, 1.0 / RATE)
    squares = np.concatenate([[0.0], np.cumsum(x * x)])
    centres = np.round(np.arange(len(times)) * hop).astype(int)
    low, high = np.clip(centres - half, 0, len(x)), np.clip(centres + half, 0, len(x))
    rms = np.sqrt((squares[high] - squares[low]) / np.maximum(high - low, 1))
    return times, rms


def amplitude(plan: SpeechPlan, language: str | None = None, articulation: float = 1.0) -> VisemeCurves:
    """The jaw of ``plan``'s audio (its phonemes, if any, are not used)."""
    if plan.audio is None or not len(plan.audio):
        return VisemeCurves(np.zeros(1), (), np.zeros((1, 0)))
    times, rms = envelope(plan.audio, plan.sample_rate)
    loud = float(np.percentile(rms[rms > rms.max() * 0.05], 95)) if rms.max() > 0 else 0.0
    level = np.where(rms >= GATE * loud, rms / loud, 0.0) if loud > 0 else np.zeros_like(rms)
    up, down = 1.0 - np.exp(-1.0 / (RATE * ATTACK)), 1.0 - np.exp(-1.0 / (RATE * RELEASE))
    weights, value = np.empty_like(level), 0.0
    for k, target in enumerate(np.clip(level * OPEN * articulation, 0.0, 1.0)):  # 100 a second
        step = (target - value) * (up if target > value else down)  # one pole each way,
        value += float(np.clip(step, -MAX_STEP, MAX_STEP))  # and no faster than a jaw moves
        weights[k] = value
    weights[0] = weights[-1] = 0.0
    return VisemeCurves(times, (VISEME,), weights[:, None])
