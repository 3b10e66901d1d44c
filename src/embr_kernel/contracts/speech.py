"""Speech planning: text in, timing out, before anything is scheduled.

A speech plugin registers a :class:`SpeechPlanner` (hook ``register_speech_planners``; a real
text-to-speech voice comes with a later plugin): ``plan(SpeechRequest) -> SpeechPlan``, deterministic
and cacheable, asked for every speech of a BML block before its timing is solved. Times are seconds
from the speech's start. Phonemes use the project's ASCII symbols (:data:`PHONEMES`), visemes the
EMBR morph names (``Phonaah`` …).

Without a planner, :func:`estimate` gives a plan from the text alone: words timed by their letter
count, pauses at punctuation, coarse visemes from the letters, no audio.
"""

from __future__ import annotations

import re
from typing import Protocol, runtime_checkable

import attrs

#: The phoneme symbols plans use (ARPAbet-like, stress-free).
PHONEMES = (
    "AA",
    "AE",
    "AH",
    "AO",
    "AW",
    "AY",
    "B",
    "CH",
    "D",
    "DH",
    "EH",
    "ER",
    "EY",
    "F",
    "G",
    "HH",
    "IH",
    "IY",
    "JH",
    "K",
    "L",
    "M",
    "N",
    "NG",
    "OW",
    "OY",
    "P",
    "R",
    "S",
    "SH",
    "T",
    "TH",
    "UH",
    "UW",
    "V",
    "W",
    "Y",
    "Z",
    "ZH",
    "sil",
)
LETTER_TIME, WORD_TIME = 0.06, 0.08  # seconds per letter and per word (about 2.5 words a second)
PAUSES = {",": 0.2, ";": 0.25, ":": 0.25, ".": 0.35, "!": 0.35, "?": 0.35}
VISEME_OF_LETTER = {
    "a": "Phonaah",
    "e": "Phoneh",
    "i": "Phoni",
    "y": "Phoni",
    "o": "Phonoh",
    "u": "Phonoh",
    "w": "PhonW",
    "r": "PhonR",
    "n": "PhonN",
    "d": "PhonN",
    "t": "PhonN",
    "l": "PhonN",
    "s": "PhonN",
    "k": "PhonK",
    "g": "PhonK",
    "c": "PhonK",
    "q": "PhonK",
}


@attrs.frozen
class SpeechRequest:
    text: str  # plain text
    marks: tuple[tuple[str, int], ...] = ()  # (id, character offset into text)
    voice: str | None = None
    language: str = "en"
    character: str | None = None


@attrs.frozen
class Word:
    span: tuple[int, int]  # character offsets into the text
    start: float
    end: float


@attrs.frozen
class Viseme:
    morph: str  # an EMBR viseme morph, e.g. "Phonaah"
    time: float  # when it peaks
    weight: float = 0.6


@attrs.frozen
class SpeechPlan:
    duration: float
    marks: tuple[tuple[str, float], ...]  # (id, time); a mark between words is the next word's start
    words: tuple[Word, ...] = ()
    phonemes: tuple[tuple[str, float, float], ...] = ()  # (symbol, start, end)
    visemes: tuple[Viseme, ...] = ()
    audio: bytes | None = None  # the speech as a WAV file, if the planner makes sound
    planner: str = "estimate"


@runtime_checkable
class SpeechPlanner(Protocol):
    name: str

    def plan(self, request: SpeechRequest) -> SpeechPlan: ...


def estimate(request: SpeechRequest) -> SpeechPlan:
    """A plan from the text alone (deterministic): each word takes 0.08 s plus 0.06 s a letter,
    punctuation adds a pause, a mark is the start of the word after it (or the end)."""
    words, visemes, t = [], [], 0.0
    for found in re.finditer(r"[^\s]+", request.text):
        token = found.group()
        letters = [c for c in token.lower() if c.isalnum()]
        if letters:
            start, length = t, WORD_TIME + LETTER_TIME * len(letters)
            words.append(Word((found.start(), found.end()), start, start + length))
            vowels = [i for i, c in enumerate(letters) if c in "aeiouy"] or [len(letters) // 2]
            for i in vowels:
                visemes.append(
                    Viseme(VISEME_OF_LETTER.get(letters[i], "Phonaah"), start + length * (i + 0.5) / len(letters))
                )
            t = start + length
        t += max((PAUSES.get(c, 0.0) for c in token if not c.isalnum()), default=0.0)
    marks = []
    for mark, offset in request.marks:
        following = next((w for w in words if w.span[0] >= offset), None)
        marks.append((mark, following.start if following else t))
    return SpeechPlan(t, tuple(marks), tuple(words), (), tuple(visemes))
