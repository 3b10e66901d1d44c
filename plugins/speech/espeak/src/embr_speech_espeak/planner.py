"""The espeak-ng speech planner: a request → phonemes (IPA), words, marks and audio.

Voices are espeak's: a voice's id is its file's name (``en-us``, ``de``, ``en`` for British
English), a language tag picks the voice listing it first (``en-gb``), ``+variant`` or the
request's ``variant`` picks a timbre (``f3``, ``klatt``). Rate is in words a minute (espeak's
default 175); pitch and volume are factors on espeak's 50 and 100. Phoneme times are espeak's
audio positions (ms); a phoneme ends where the next begins, the last at the end of the audio.
"""

from __future__ import annotations

import difflib
import re
import threading
from collections import OrderedDict

from embr_kernel.contracts.speech import PAUSE, Phoneme, SpeechError, SpeechPlan, SpeechRequest, Voice, Word

from .library import END, GENDERS, MARK, PHONEME, WORD, Event, VoiceEntry, VoiceProcess, shared
from .ssml import Markup, markup

DEFAULT_RATE = 175  # words a minute, espeak's own
STRESS = "ˈˌ"  # IPA stress marks: dropped from the symbols (they are not articulations)
KEPT = 256  # plans remembered


class EspeakPlanner:
    name = "espeak"

    def __init__(self, espeak: VoiceProcess | None = None):
        self._espeak = espeak
        self._plans: OrderedDict[SpeechRequest, SpeechPlan] = OrderedDict()
        self._lock = threading.Lock()
        self._entries: dict[str, VoiceEntry] | None = None

    @property
    def espeak(self) -> VoiceProcess:
        if self._espeak is None:
            self._espeak = shared()
        return self._espeak

    def voices(self) -> tuple[Voice, ...]:
        variants = self.espeak.variants()
        return tuple(
            Voice(key, e.name, tuple(tag for _, tag in sorted(e.languages)), GENDERS.get(e.gender), variants)
            for key, e in self._voice_entries().items()
        )

    def plan(self, request: SpeechRequest) -> SpeechPlan:
        with self._lock:
            if request in self._plans:
                self._plans.move_to_end(request)
                return self._plans[request]
        made = self._make(request)
        with self._lock:
            self._plans[request] = made
            while len(self._plans) > KEPT:
                self._plans.popitem(last=False)
        return made

    def _make(self, request: SpeechRequest) -> SpeechPlan:
        voice = self.resolve(request)
        ssml = markup(request)
        rate = round(request.rate or DEFAULT_RATE)
        audio, events = self.espeak.synthesize(
            ssml.text, voice, rate, min(100, round(50 * request.pitch)), min(200, round(100 * request.volume))
        )
        return _plan(request, ssml, audio, events, self.espeak.sample_rate)

    def resolve(self, request: SpeechRequest) -> str:
        """The name espeak is given for the request's voice (``identifier[+variant]``), or a
        SpeechError naming the closest voices, languages or variants."""
        entries = self._voice_entries()
        name, _, variant = (request.voice or "").partition("+")
        if request.variant is not None:
            if variant and variant != request.variant:
                raise SpeechError(f"voice '{request.voice}' and variant '{request.variant}' disagree: give one")
            variant = request.variant
        if name:
            entry = entries.get(name.lower()) or next(
                (e for e in entries.values() if e.identifier.lower() == name.lower()), None
            )
            if entry is None:
                raise SpeechError(_unknown("voice", name, entries))
        else:
            entry = _by_language(request.language, entries.values())
        if variant:
            variants = self.espeak.variants()
            if variant not in variants:
                raise SpeechError(_unknown("voice variant", variant, variants))
            return f"{entry.identifier}+{variant}"
        return entry.identifier

    def _voice_entries(self) -> dict[str, VoiceEntry]:
        if self._entries is None:
            entries: dict[str, VoiceEntry] = {}
            for e in self.espeak.voices():
                key = e.identifier.rsplit("/", 1)[-1].lower()
                entries[key if key not in entries else e.identifier.lower()] = e
            self._entries = entries
        return self._entries


def _by_language(language: str, entries) -> VoiceEntry:
    """The voice listing ``language`` with the best priority (else one listing a dialect of it)."""
    tag = language.lower().replace("_", "-")
    for matches in (lambda t: t == tag, lambda t: t.startswith(tag + "-")):
        found = [(priority, n, e) for n, e in enumerate(entries) for priority, t in e.languages if matches(t)]
        if found:
            return min(found, key=lambda x: x[:2])[2]
    tags = {t for e in entries for _, t in e.languages}
    raise SpeechError(_unknown("language", language, tags))


def _unknown(kind: str, name: str, candidates) -> str:
    candidates = sorted(candidates)
    close = difflib.get_close_matches(name.lower(), candidates, n=3, cutoff=0.5) or difflib.get_close_matches(
        name.lower(), candidates, n=3, cutoff=0.0
    )
    return f"espeak-ng has no {kind} '{name}' (closest: {', '.join(close)}; `embr voices` lists them)"


def _span(text: str, start: int, length: int) -> tuple[int, int]:
    """The word espeak reports at ``start``, without the punctuation it may count in."""
    start = min(start, len(text))
    end = min(start + max(length, 0), len(text))
    if any(c.isalnum() for c in text[start:end]):
        while not text[start].isalnum():
            start += 1
        while not text[end - 1].isalnum():
            end -= 1
    return start, end


def _joined(text: str, words: list[Word]) -> list[Word]:
    """Words espeak speaks as one (``I am``: one word event, both words' phonemes) keep the text
    they took: a word's span runs on over the words after it that it reported no event for, up to
    a punctuation mark or the next word it did."""
    joined = []
    for n, w in enumerate(words):
        limit = words[n + 1].span[0] if n + 1 < len(words) else len(text)
        end = w.span[1]
        for found in re.finditer(r"\s+([\w'’-]+)", text[end:limit]):
            if found.start() != end - w.span[1]:
                break
            end = w.span[1] + found.end()
        joined.append(Word((w.span[0], end), w.start, w.end))
    return joined


def _plan(request: SpeechRequest, ssml: Markup, audio, events: list[Event], rate: int) -> SpeechPlan:
    duration = len(audio) / rate
    words: list[Word] = []
    timed: list[tuple[float, str, int | None]] = []  # (start, symbol, word)
    marks: dict[int, float] = {}
    current: int | None = None
    for e in events:
        t = min(e.ms / 1000.0, duration)
        if e.kind == WORD:
            words.append(Word(_span(request.text, ssml.plain(e.position), e.length), t, t))
            current = len(words) - 1
        elif e.kind == PHONEME:
            symbol = str(e.value).strip(STRESS).replace("ˈ", "").replace("ˌ", "")
            timed.append((t, symbol or PAUSE, current if symbol else None))
            if not symbol:
                current = None
        elif e.kind == MARK and str(e.value)[1:].isdigit():
            marks.setdefault(int(str(e.value)[1:]), t)
        elif e.kind == END:
            continue
    phonemes: list[Phoneme] = []
    for n, (start, symbol, word) in enumerate(timed):
        end = timed[n + 1][0] if n + 1 < len(timed) else duration
        if end <= start:
            continue  # nothing of it is heard
        if symbol == PAUSE and phonemes and phonemes[-1].symbol == PAUSE:
            phonemes[-1] = Phoneme(PAUSE, phonemes[-1].start, end)
        else:
            phonemes.append(Phoneme(symbol, start, end, word))
    words = _joined(request.text, words)
    for p in phonemes:  # a word lasts to the end of its last phoneme
        if p.word is not None:
            words[p.word] = Word(words[p.word].span, words[p.word].start, max(words[p.word].end, p.end))
    timed_marks = []
    for k, (mark, offset) in enumerate(request.marks):
        if k not in marks:  # espeak said nothing of it: the next word's start, or the end
            marks[k] = next((w.start for w in words if w.span[0] >= offset), duration)
        timed_marks.append((mark, marks[k]))
    return SpeechPlan(
        duration,
        tuple(timed_marks),
        tuple(words),
        tuple(phonemes),
        audio=audio,
        sample_rate=rate,
        planner="espeak",
        phone_set="ipa",
    )
