"""The speech vocabulary: what a front-end asks a voice (:class:`SpeechRequest`) and what it
answers (:class:`SpeechPlan`), before anything is scheduled.

Times are seconds from the speech's start; phonemes are in the plan's named phone set (``ipa``,
``x-sampa``, ``arpabet``; :data:`PAUSE` is a pause in every set); visemes are EMBR's morph names
(``Phonaah`` …): peaks (:class:`Viseme`) or, from a lip-sync model, :class:`VisemeCurves`; audio is
mono int16 samples (:mod:`embr_kernel.core.audio`). The planners are in
:mod:`embr_kernel.contracts.speech`.
"""

from __future__ import annotations

import attrs
import numpy as np

from embr_kernel.core.audio import mono_samples, wav_bytes

PAUSE = "_"  # the pause (silence) symbol of every phone set
RATE_RANGE = (80.0, 450.0)  # words a minute a request may ask for
FACTOR_RANGE = (0.0, 2.0)  # pitch and volume, relative to the voice's own (1)


def _in(low: float, high: float):
    def check(_, attribute, value) -> None:
        if value is not None and not (isinstance(value, int | float) and low <= value <= high):
            raise ValueError(f"{attribute.name}={value!r}: from {low:g} to {high:g} is expected")

    return check


@attrs.frozen
class SpeechRequest:
    text: str  # plain text
    marks: tuple[tuple[str, int], ...] = ()  # (id, character offset into text)
    voice: str | None = None  # a planner's voice id (``voices()``); None: the language's voice
    language: str = "en"
    character: str | None = None
    rate: float | None = attrs.field(default=None, validator=_in(*RATE_RANGE))  # words a minute; None: the voice's
    pitch: float = attrs.field(default=1.0, validator=_in(*FACTOR_RANGE))
    volume: float = attrs.field(default=1.0, validator=_in(*FACTOR_RANGE))
    variant: str | None = None  # a voice variant (``Voice.variants``), e.g. a timbre
    breaks: tuple[tuple[int, float], ...] = ()  # (character offset, seconds): a pause before that character


@attrs.frozen
class Voice:
    id: str  # what SpeechRequest.voice names
    name: str
    languages: tuple[str, ...]  # BCP-47-like tags, the preferred first
    gender: str | None = None  # "female", "male" or None
    variants: tuple[str, ...] = ()


@attrs.frozen
class Word:
    span: tuple[int, int]  # character offsets into the text
    start: float
    end: float


@attrs.frozen
class Phoneme:
    symbol: str  # in the plan's phone set; PAUSE for silence
    start: float
    end: float
    word: int | None = None  # index into the plan's words (None: between words)


@attrs.frozen
class Viseme:
    morph: str  # an EMBR viseme morph, e.g. "Phonaah"
    time: float  # when it peaks
    weight: float = 0.6


@attrs.frozen(eq=False)
class VisemeCurves:
    """Viseme weights in [0, 1] sampled at ``times`` (seconds from the speech's start, increasing):
    ``weights[k, v]`` is viseme ``morphs[v]`` at ``times[k]``; linear between samples."""

    times: np.ndarray
    morphs: tuple[str, ...]
    weights: np.ndarray

    def __attrs_post_init__(self) -> None:
        if self.times.ndim != 1 or self.weights.shape != (len(self.times), len(self.morphs)):
            raise ValueError(
                f"weights of shape {self.weights.shape} for {len(self.times)} times, {len(self.morphs)} morphs"
            )

    def at(self, t) -> np.ndarray:
        """The weights at time(s) ``t``: shape (V,) or (len(t), V); held at the ends."""
        points = np.atleast_1d(np.asarray(t, dtype=float))
        if len(self.times) < 2:
            found = np.repeat(self.weights[:1], len(points), axis=0)
        else:
            i = np.clip(np.searchsorted(self.times, points, side="right") - 1, 0, len(self.times) - 2)
            span = self.times[i + 1] - self.times[i]
            f = np.clip((points - self.times[i]) / np.where(span > 0, span, 1.0), 0.0, 1.0)[:, None]
            found = self.weights[i] + (self.weights[i + 1] - self.weights[i]) * f
        return found[0] if np.ndim(t) == 0 else found

    def between(self, start: float, stop: float) -> VisemeCurves:
        """The curves from ``start`` to ``stop`` (seconds), times from ``start`` on: the samples in
        between, and the weights at both ends."""
        inside = (self.times > start) & (self.times < stop)
        times = np.concatenate([[start], self.times[inside], [stop]])
        return VisemeCurves(times - start, self.morphs, self.at(times).reshape(len(times), len(self.morphs)))

    def bends(self, tolerance: float = 0.03) -> dict[str, tuple[tuple[float, float], ...]]:
        """Per morph, the (time, weight) points where its curve bends: a linear ramp through them
        stays within ``tolerance`` of the curve's samples (Ramer–Douglas–Peucker, vertical error);
        morphs that never exceed ``tolerance`` are left out."""
        found = {}
        for v, morph in enumerate(self.morphs):
            w = self.weights[:, v]
            if w.max(initial=0.0) <= tolerance:
                continue
            kept, stack = {0, len(w) - 1}, [(0, len(w) - 1)]
            while stack:
                a, b = stack.pop()
                if b - a < 2:
                    continue
                line = np.interp(self.times[a + 1 : b], self.times[[a, b]], w[[a, b]])
                k = int(np.argmax(np.abs(w[a + 1 : b] - line)))
                if abs(w[a + 1 + k] - line[k]) > tolerance:
                    kept.add(a + 1 + k)
                    stack += [(a, a + 1 + k), (a + 1 + k, b)]
            found[morph] = tuple((float(self.times[i]), float(w[i])) for i in sorted(kept))
        return found


@attrs.frozen
class SpeechPlan:
    duration: float
    marks: tuple[tuple[str, float], ...]  # (id, time); a mark between words is the next word's start
    words: tuple[Word, ...] = ()
    phonemes: tuple[Phoneme, ...] = ()
    visemes: tuple[Viseme, ...] = ()
    audio: np.ndarray | None = attrs.field(default=None, converter=mono_samples, eq=False)  # mono int16
    sample_rate: int = 0  # of audio
    planner: str = "estimate"
    phone_set: str = "ipa"
    curves: VisemeCurves | None = attrs.field(default=None, eq=False)  # from a lip-sync model

    def __attrs_post_init__(self) -> None:
        if self.audio is not None and self.sample_rate <= 0:
            raise ValueError("a plan with audio needs its sample rate")

    def wav(self) -> bytes:
        """The audio as a 16-bit mono PCM WAV file (empty without audio)."""
        return b"" if self.audio is None else wav_bytes(self.audio, self.sample_rate)


@attrs.frozen
class Recording:
    """A speech said by files instead of a voice (``AUDIO``, ``PHONEMES``): the paths as the
    script gives them, the phone set asked for, and the plan read from them."""

    audio: str | None
    phonemes: str | None
    phone_set: str | None
    plan: SpeechPlan = attrs.field(eq=False, repr=False)
