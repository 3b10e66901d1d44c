"""The text estimate: a speech plan from the text alone, for when no voice is installed — words
timed by their letter count, pauses at punctuation and breaks, coarse visemes from the letters, no
phonemes, no audio."""

from __future__ import annotations

import re

from embr_kernel.core.speech import SpeechPlan, SpeechRequest, Viseme, Word

LETTER_TIME, WORD_TIME = 0.06, 0.08  # the estimate's seconds per letter and per word (about 2.5 words a second)
PAUSES = {",": 0.2, ";": 0.25, ":": 0.25, ".": 0.35, "!": 0.35, "?": 0.35}
VISEME_OF_LETTER = dict(a="Phonaah", e="Phoneh", i="Phoni", y="Phoni", o="Phonoh", u="Phonoh", w="PhonW", r="PhonR")
VISEME_OF_LETTER |= dict.fromkeys("ndtls", "PhonN") | dict.fromkeys("kgcq", "PhonK")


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
