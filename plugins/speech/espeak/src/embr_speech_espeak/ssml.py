"""A request as the SSML espeak reads, and the way back from espeak's text positions.

espeak's events count positions in the text it was given, markup included; the plain text's
characters are escaped (``&``, ``<``, ``>``), marks become ``<mark name="mK"/>`` (K: the mark's
index, so any id survives) and breaks ``<break time="…ms"/>``, each before the character at its
offset (breaks before marks there: a mark is where the speaking resumes). No ``<speak>`` around
it: espeak reads the tags without, and adds 0.3 s of silence at the end with it.
"""

from __future__ import annotations

import bisect

import attrs

from embr_kernel.contracts.speech import SpeechRequest

ESCAPES = {"&": "&amp;", "<": "&lt;", ">": "&gt;"}


@attrs.frozen
class Markup:
    text: str  # the SSML
    starts: tuple[int, ...]  # where each character of the plain text begins in it (0-based)

    def plain(self, position: int) -> int:
        """The plain text's offset of espeak's 1-based ``position`` (the character it falls in)."""
        return max(0, bisect.bisect_right(self.starts, position - 1) - 1)


def markup(request: SpeechRequest) -> Markup:
    inserts: dict[int, list[str]] = {}
    for offset, seconds in request.breaks:
        inserts.setdefault(offset, []).append(f'<break time="{round(seconds * 1000)}ms"/>')
    for k, (_, offset) in enumerate(request.marks):
        inserts.setdefault(offset, []).append(f'<mark name="m{k}"/>')
    parts, starts, length = [], [], 0
    for i, character in enumerate(request.text):
        for tag in inserts.pop(i, ()):
            parts.append(tag)
            length += len(tag)
        starts.append(length)
        written = ESCAPES.get(character, character)
        parts.append(written)
        length += len(written)
    parts.extend(tag for offset in sorted(inserts) for tag in inserts[offset])  # at or past the end
    return Markup("".join(parts), tuple(starts))
