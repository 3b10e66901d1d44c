"""Speech planning: text in, timing (and sound) out, before anything is scheduled.

A speech plugin registers a :class:`SpeechPlanner` (hook ``register_speech_planners``):
``plan(SpeechRequest) -> SpeechPlan``, deterministic and cacheable by request, asked for every
speech before its timing is solved, and ``voices()``. The request and plan are the vocabulary's
(:mod:`embr_kernel.core.speech`, re-exported here).

Without a planner, :func:`estimate` gives a plan from the text alone: words timed by their letter
count, pauses at punctuation, coarse visemes from the letters, no phonemes, no audio.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Protocol, runtime_checkable

import attrs

from embr_kernel.core.errors import EmbrError
from embr_kernel.core.speech import (
    FACTOR_RANGE,
    PAUSE,
    RATE_RANGE,
    Phoneme,
    SpeechPlan,
    SpeechRequest,
    Viseme,
    VisemeCurves,
    Voice,
    Word,
)

__all__ = ["FACTOR_RANGE", "PAUSE", "RATE_RANGE", "Phoneme", "SpeechError", "SpeechPlan", "SpeechPlanner"]
__all__ += ["SpeechRequest", "Viseme", "VisemeCurves", "Voice", "Word", "estimate", "LipsyncModel", "Voiced"]

LETTER_TIME, WORD_TIME = 0.06, 0.08  # the estimate's seconds per letter and per word (about 2.5 words a second)
PAUSES = {",": 0.2, ";": 0.25, ":": 0.25, ".": 0.35, "!": 0.35, "?": 0.35}
VISEME_OF_LETTER = dict(a="Phonaah", e="Phoneh", i="Phoni", y="Phoni", o="Phonoh", u="Phonoh", w="PhonW", r="PhonR")
VISEME_OF_LETTER |= dict.fromkeys("ndtls", "PhonN") | dict.fromkeys("kgcq", "PhonK")


class SpeechError(EmbrError):
    """A planner cannot say this request (an unknown voice, language or variant; the message names
    the closest ones). Front-ends report it at the speech's location; nothing is scheduled."""


@runtime_checkable
class SpeechPlanner(Protocol):
    name: str

    def plan(self, request: SpeechRequest) -> SpeechPlan: ...

    def voices(self) -> tuple[Voice, ...]: ...


@runtime_checkable
class LipsyncModel(Protocol):
    name: str

    def curves(self, plan: SpeechPlan, language: str | None = None, articulation: float = 1.0) -> VisemeCurves: ...


@attrs.frozen
class Voiced:
    """A planner whose plans with phonemes (and no curves yet) get viseme curves from ``model``;
    hashable, so plans stay cached by (planner, request)."""

    planner: Callable[[SpeechRequest], SpeechPlan]
    model: LipsyncModel | None = None

    def __call__(self, request: SpeechRequest) -> SpeechPlan:
        plan = self.planner(request)
        if self.model is None or plan.curves is not None or not plan.phonemes:
            return plan
        return attrs.evolve(plan, curves=self.model.curves(plan, request.language))


def estimate(request: SpeechRequest) -> SpeechPlan:
    """A plan from the text alone (deterministic): each word takes 0.08 s plus 0.06 s a letter (at
    the default rate; ``rate`` scales it), punctuation and breaks add a pause, a mark is the start of
    the word after it (or the end)."""
    scale = 150.0 / request.rate if request.rate else 1.0
    breaks = sorted(request.breaks)
    words, visemes, t = [], [], 0.0
    for found in re.finditer(r"[^\s]+", request.text):
        while breaks and breaks[0][0] <= found.start():
            t += breaks.pop(0)[1]
        token = found.group()
        letters = [c for c in token.lower() if c.isalnum()]
        if letters:
            start, length = t, (WORD_TIME + LETTER_TIME * len(letters)) * scale
            words.append(Word((found.start(), found.end()), start, start + length))
            vowels = [i for i, c in enumerate(letters) if c in "aeiouy"] or [len(letters) // 2]
            for i in vowels:
                visemes.append(
                    Viseme(VISEME_OF_LETTER.get(letters[i], "Phonaah"), start + length * (i + 0.5) / len(letters))
                )
            t = start + length
        t += max((PAUSES.get(c, 0.0) for c in token if not c.isalnum()), default=0.0) * scale
    t += sum(seconds for _, seconds in breaks)
    marks = []
    for mark, offset in request.marks:
        following = next((w for w in words if w.span[0] >= offset), None)
        marks.append((mark, following.start if following else t))
    return SpeechPlan(t, tuple(marks), tuple(words), (), tuple(visemes))
