"""Pre-recorded speech: a WAV and phoneme timings from another TTS or an aligner, as a SpeechPlan.

Audio: PCM WAV (8-, 16-, 24- or 32-bit, any rate; channels mixed down), read with the standard
library. Timings, told apart by their content:

* the project's phoneme JSON (``"format": "embr-phonemes"``, what ``embr speech`` writes);
* MARY TTS's ``REALISED_DURATIONS``: a ``#`` line, then ``end_time colour phone`` lines;
* a Praat TextGrid (long or short text format, UTF-8 or UTF-16): its phone tier (``phones``,
  ``phone`` or ``segments``, as aligners name it) and its word tier where it has one.

Every problem is a ``file:line`` :class:`AssetError`: an interval ending before it starts, one
overlapping the one before, or one ending more than :data:`SLACK` past the audio.
"""

from __future__ import annotations

import io
import json
import math
import re
import wave
from pathlib import Path

import attrs
import numpy as np

from embr_kernel.assets import files
from embr_kernel.core.errors import AssetError
from embr_kernel.core.speech import PAUSE, Phoneme, SpeechPlan, Word

SLACK = 0.05  # seconds timings may run past the audio's end
MAX_SECONDS = 3600.0  # the longest recording read
SILENCES = {"", "sil", "sp", "spn", "<sil>", "#"}  # how aligners label a pause
ARPABET = re.compile(r"^(?:[A-Z]{1,3}[012]?|SIL|SP|SPN)$", re.IGNORECASE)


@attrs.frozen
class Timings:
    """Phonemes (with the line each came from) and words, in ``phone_set``."""

    phonemes: tuple[Phoneme, ...]
    lines: tuple[int | None, ...]
    words: tuple[tuple[str, float, float], ...] = ()
    phone_set: str = "ipa"
    source: str = ""

    @property
    def text(self) -> str:
        """The words, a space between two: what the plan's word spans point into."""
        return " ".join(w for w, _, _ in self.words)


def read_wav(path: str | Path) -> tuple[np.ndarray, int]:
    """(int16 mono samples, rate) of a PCM WAV file; an AssetError naming what it is instead."""
    data = files.read_bytes(path, files.MAX_INPUT_BYTES * 16)
    try:
        with wave.open(io.BytesIO(data)) as wav:
            width, channels, rate, count = wav.getsampwidth(), wav.getnchannels(), wav.getframerate(), wav.getnframes()
            if count / max(rate, 1) > MAX_SECONDS:
                raise AssetError(str(path), f"{count / rate:.0f} s of audio: more than the {MAX_SECONDS:.0f} s read")
            frames = wav.readframes(count)
    except (wave.Error, EOFError) as error:
        raise AssetError(str(path), f"not a PCM WAV file ({str(error) or 'it ends too soon'})") from None
    if width not in (1, 2, 3, 4) or channels < 1 or rate < 1:
        raise AssetError(str(path), f"a WAV of {width * 8}-bit samples is not read (8, 16, 24 or 32-bit PCM)")
    raw = np.frombuffer(frames[: len(frames) // (width * channels) * width * channels], np.uint8)
    if width == 1:
        samples = (raw.astype(np.int32) - 128) << 8
    elif width == 3:
        triples = raw.reshape(-1, 3).astype(np.int32)
        samples = ((triples[:, 0] | (triples[:, 1] << 8) | (triples[:, 2] << 16)) << 8) >> 16
    else:
        samples = raw.view("<i2" if width == 2 else "<i4").astype(np.int64) >> (16 if width == 4 else 0)
    mono = samples.reshape(-1, channels).mean(axis=1)
    return np.clip(np.round(mono), -32768, 32767).astype(np.int16), rate


def read_timings(path: str | Path, phone_set: str | None = None) -> Timings:
    """The phoneme timings of a JSON, MARY or TextGrid file; ``phone_set`` overrides the file's
    (JSON: its own; MARY: ``x-sampa``; TextGrid: ``arpabet`` where every phone looks like one, else ``ipa``)."""
    raw = files.read_bytes(path)
    source = str(path)
    text = _decode(raw, source)
    start = text.lstrip()
    if start.startswith("{"):
        found = _json(text, source)
    elif "ooTextFile" in text[:200]:
        found = _textgrid(text, source)
    elif start.startswith("#"):
        found = _mary(text, source)
    else:
        raise AssetError(source, "not a phoneme file: expected the project's JSON, a MARY label file or a TextGrid", 1)
    if phone_set:
        found = attrs.evolve(found, phone_set=phone_set)
    _check(found)
    return found


def recorded_plan(
    audio: str | Path | None, timings: str | Path | Timings | None, phone_set: str | None = None
) -> SpeechPlan:
    """The plan of a recording (``audio``, a WAV) and/or its timings (a file, or read already): its
    duration the audio's (else the last phoneme's end); gaps between phonemes are pauses, pauses
    before the first left out."""
    samples, rate = read_wav(audio) if audio is not None else (None, 0)
    read = timings if isinstance(timings, Timings) or timings is None else read_timings(timings, phone_set)
    length = len(samples) / rate if samples is not None else None
    phonemes: list[Phoneme] = []
    words: list[Word] = []
    if read is not None:
        for p, line in zip(read.phonemes, read.lines, strict=True):
            if length is not None and p.end > length + SLACK:
                raise AssetError(
                    read.source,
                    f"phoneme '{p.symbol}' ends at {p.end:.3f} s, more than {SLACK * 1000:.0f} ms past the "
                    f"end of the audio ({length:.3f} s, {audio})",
                    line,
                )
            if not phonemes and p.symbol == PAUSE:
                continue  # before the first phoneme the mouth rests anyway (as a voice's plans start)
            if phonemes and p.start > phonemes[-1].end + 1e-3:
                phonemes.append(Phoneme(PAUSE, phonemes[-1].end, p.start))
            phonemes.append(p)
        offset = 0
        for said, start, end in read.words:
            words.append(Word((offset, offset + len(said)), start, end))
            offset += len(said) + 1
    duration = length if length is not None else (phonemes[-1].end if phonemes else 0.0)
    return SpeechPlan(
        duration,
        (),
        tuple(words),
        tuple(attrs.evolve(p, end=min(p.end, duration)) if p.end > duration else p for p in phonemes),
        audio=samples,
        sample_rate=rate,
        planner="recorded",
        phone_set=read.phone_set if read is not None else "ipa",
    )


def _decode(raw: bytes, source: str) -> str:
    try:
        if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
            return raw.decode("utf-16")
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        raise AssetError(source, f"not UTF-8 or UTF-16 text (byte {error.start})") from None


def _check(found: Timings) -> None:
    previous: Phoneme | None = None
    for p, line in zip(found.phonemes, found.lines, strict=True):
        if not (math.isfinite(p.start) and math.isfinite(p.end)) or p.start < 0:
            raise AssetError(found.source, f"phoneme '{p.symbol}': times from 0 s on are expected", line)
        if p.end < p.start:
            raise AssetError(
                found.source, f"phoneme '{p.symbol}' ends ({p.end:.3f} s) before it starts ({p.start:.3f} s)", line
            )
        if previous is not None and p.start < previous.end - 1e-6:
            raise AssetError(
                found.source,
                f"phoneme '{p.symbol}' starts at {p.start:.3f} s, before the one before it ('{previous.symbol}') "
                f"ends at {previous.end:.3f} s",
                line,
            )
        previous = p


def _number(value: str, source: str, line: int, what: str) -> float:
    try:
        number = float(value)
    except ValueError:
        number = math.nan
    if not math.isfinite(number) or not re.fullmatch(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?", value.strip()):
        raise AssetError(source, f"{what} '{value.strip()[:40]}': a number of seconds is expected", line)
    return number


def _json(text: str, source: str) -> Timings:
    try:
        data = json.loads(text)
    except json.JSONDecodeError as error:
        raise AssetError(source, f"not JSON: {error.msg}", error.lineno) from None
    except RecursionError:
        raise AssetError(source, "JSON nested too deep", None) from None
    if not isinstance(data, dict) or not isinstance(data.get("phonemes"), list):
        raise AssetError(source, 'the phoneme JSON has no "phonemes" list', 1)
    starts = [text.count("\n", 0, m.start()) + 1 for m in re.finditer(r'"symbol"\s*:', text)]
    lines = starts if len(starts) == len(data["phonemes"]) else [None] * len(data["phonemes"])
    phonemes = []
    for n, (item, line) in enumerate(zip(data["phonemes"], lines, strict=True), 1):
        if not isinstance(item, dict) or not isinstance(item.get("symbol"), str):
            raise AssetError(source, f'phoneme {n}: {{"symbol", "start", "end"}} is expected', line)
        try:
            start, end = float(item["start"]), float(item["end"])
        except (KeyError, TypeError, ValueError):
            message = f"phoneme {n} ('{item['symbol']}'): a number start and end are expected"
            raise AssetError(source, message, line) from None
        word = item.get("word")
        phonemes.append(Phoneme(item["symbol"], start, end, word if isinstance(word, int) else None))
    words = tuple(
        (str(w.get("text", "")), float(w.get("start", 0.0)), float(w.get("end", 0.0)))
        for w in data.get("words", [])
        if isinstance(w, dict)
    )
    return Timings(tuple(phonemes), tuple(lines), words, str(data.get("phone_set", "ipa")), source)


def _mary(text: str, source: str) -> Timings:
    lines = text.splitlines()
    header = next(n for n, line in enumerate(lines) if line.strip().startswith("#"))
    phonemes, numbers, start = [], [], 0.0
    for n, line in enumerate(lines[header + 1 :], header + 2):
        fields = line.split()
        if not fields:
            continue
        if len(fields) < 3:
            raise AssetError(source, f"'{line.strip()[:60]}': 'end_time colour phone' is expected", n)
        end = _number(fields[0], source, n, "end time")
        phonemes.append(Phoneme(fields[2], start, end))
        numbers.append(n)
        start = end
    return Timings(tuple(phonemes), tuple(numbers), (), "x-sampa", source)


def _textgrid(text: str, source: str) -> Timings:
    values = _praat_values(text, source)
    position = [0]

    def take(what: str) -> tuple[str, int]:
        if position[0] >= len(values):
            raise AssetError(source, f"the TextGrid ends where {what} is expected", len(text.splitlines()))
        position[0] += 1
        return values[position[0] - 1]

    def number(what: str) -> float:
        value, line = take(what)
        return _number(value, source, line, what)

    for what in ("the file type", "the object class", "xmin", "xmax"):
        take(what)
    if position[0] < len(values) and values[position[0]][0] == "<exists>":
        take("<exists>")
    tiers: dict[str, list[tuple[float, float, str, int]]] = {}
    for _ in range(int(number("the number of tiers"))):
        kind, _line = take("a tier's class")
        name, _line = take("a tier's name")
        number("xmin")
        number("xmax")
        count = int(number("the number of intervals"))
        if count > 10**6:
            raise AssetError(source, f"a tier of {count:,} intervals: more than the 1,000,000 read", _line)
        intervals = []
        for _ in range(count):
            if kind == "IntervalTier":
                low, high = number("an interval's xmin"), number("an interval's xmax")
                label, line = take("an interval's text")
                intervals.append((low, high, label, line))
            else:  # a point tier: time, mark
                number("a point's time")
                take("a point's mark")
        tiers[name.lower()] = intervals
    phones = next((v for k, v in tiers.items() if k.endswith(("phones", "phone", "segments"))), None)
    if phones is None:
        raise AssetError(
            source, f"no phone tier (named phones, phone or segments; found: {', '.join(tiers) or 'none'})"
        )
    said = next((v for k, v in tiers.items() if k.endswith(("words", "word"))), [])
    labels = [label.strip() for _, _, label, _ in phones]
    phone_set = "arpabet" if all(ARPABET.match(x) for x in labels if x) else "ipa"
    phonemes = tuple(
        Phoneme(label or PAUSE, low, high) for (low, high, _, _), label in zip(phones, labels, strict=True)
    )
    words = tuple((w.strip(), low, high) for low, high, w, _ in said if w.strip())
    return Timings(phonemes, tuple(line for *_, line in phones), words, phone_set, source)


def _praat_values(text: str, source: str) -> list[tuple[str, int]]:
    """The values of a Praat text file in order, with their lines: ``name = value`` gives its value,
    a bare line (the short format) itself; ``item [1]:``-style headings are skipped."""
    found: list[tuple[str, int]] = []
    for n, line in enumerate(text.splitlines(), 1):
        value = line.strip()
        quote, equals = value.find('"'), value.find("=")
        if equals >= 0 and (quote < 0 or equals < quote):
            value = value[equals + 1 :].strip()
        elif "<exists>" in value:
            value = "<exists>"
        elif not value or value.endswith(":"):
            continue
        if value.startswith('"'):
            if len(value) < 2 or not value.endswith('"'):
                raise AssetError(source, "a text value that does not end on its line is not read", n)
            found.append((value[1:-1].replace('""', '"'), n))
        elif value:
            found.append((value.split()[0], n))
    return found
