"""``SPEECH``, an extension of EMBRScript: text a character says, planned at ``END``.

::

    BEGIN SPEECH
      SPEECH_ID:greet CHARACTER:Amber START:asap VOICE:en-us+f3 FEEDBACK_ID:greet
      TEXT:Hello, <mark name="wave"/>I am Amber,
      TEXT:your guide today.
    END

``TEXT:`` takes the rest of its line verbatim (``\\#`` for a literal ``#``); lines join with a
space; ``<mark name="…"/>`` and ``<break time="…ms|s"/>`` are its only markup. A recording says
it instead of a voice: ``AUDIO:`` a WAV, ``PHONEMES:`` its timings (``PHONE_SET:`` theirs), files
beside the script or below it, read here (:mod:`embr_kernel.assets.recorded_speech`). A time elsewhere may
be a speech's mark: ``START:greet:wave-300``, ``TIME_POINT:greet:end+200`` (``start``, ``end``, a
mark's name, ``wordN``), checked here against the text of a SPEECH read before it.
"""

from __future__ import annotations

import difflib
import re
from pathlib import Path

from embr_kernel.assets.recorded_speech import recorded_plan
from embr_kernel.core import description as d
from embr_kernel.core.errors import AssetError, FileError
from embr_kernel.core.numbers import plain_number
from embr_kernel.core.speech import Recording

KEYS = frozenset(
    {
        "SPEECH_ID",
        "CHARACTER",
        "START",
        "TEXT",
        "VOICE",
        "LANGUAGE",
        "RATE",
        "PITCH",
        "VOLUME",
        "LIPSYNC",
        "ARTICULATION",
        "INTERRUPT",
        "FEEDBACK_ID",
        "FEEDBACK_MESSAGE",
        "AUDIO",
        "PHONEMES",
        "PHONE_SET",
        "PLANNER",
    }
)
#: Keys SPEECH names that this version does not read yet: an error, never ignored.
NOT_YET: dict[str, str] = {}
LIPSYNC = ("visemes", "jaw", "off")
RATE, FACTOR, ARTICULATION = (80.0, 450.0), (0.0, 2.0), (0.0, 2.0)
#: The most characters one SPEECH says (about 10 minutes), and all of a script's together: planning
#: costs about 0.1 ms a character (espeak-ng and lip-sync), so a script's speech plans within seconds.
MAX_TEXT_CHARS = 10_000
MAX_SCRIPT_CHARS = 20_000
MAX_BREAK = 10.0  # seconds one <break> may last
_TAG = re.compile(r"<(mark|break)\s+(name|time)\s*=\s*\"([^\"<>]*)\"\s*/>")
_TIME = re.compile(r"(?P<speech>[A-Za-z_][\w.-]*):(?P<mark>[A-Za-z_]\w*)(?P<offset>[+-][^+-]+)?")
_NAME = re.compile(r"[A-Za-z_][\w.-]*")


def text_line(raw: str) -> str | None:
    """The value of a ``TEXT:`` line (None for another line): the rest of it after ``TEXT:``,
    verbatim up to a ``#`` comment, ``\\#`` a literal ``#``, the ends' spaces stripped."""
    stripped = raw.lstrip()
    if not stripped.startswith("TEXT:"):
        return None
    rest = stripped[5:]
    cut = re.search(r"(?<!\\)#", rest)
    return (rest[: cut.start()] if cut else rest).replace("\\#", "#").strip()


def markup(text: str) -> tuple[str, tuple, tuple, list[str]]:
    """``text`` without its markup: (plain text, marks (name, offset), breaks (offset, seconds),
    problems)."""
    plain: list[str] = []
    marks: list[tuple[str, int]] = []
    breaks: list[tuple[int, float]] = []
    problems: list[str] = []
    at = 0
    for found in _TAG.finditer(text):
        plain.append(text[at : found.start()])
        offset = sum(len(p) for p in plain)
        kind, attribute, value = found.groups()
        if (kind, attribute) == ("mark", "name"):
            if not _NAME.fullmatch(value) or value in ("start", "end") or re.fullmatch(r"word\d+", value):
                problems.append(f'<mark name="{value}"/>: a mark is a name (not start, end or wordN)')
            elif value in {m for m, _ in marks}:
                problems.append(f'<mark name="{value}"/> is given twice')
            marks.append((value, offset))
        elif (kind, attribute) == ("break", "time"):
            seconds = _seconds(value)
            if seconds is None:
                problems.append(f'<break time="{value}"/>: expected milliseconds (300ms) or seconds (0.3s), 0 to 10 s')
            else:
                breaks.append((offset, seconds))
        else:
            problems.append(f"<{kind} {attribute}=…/>: expected <mark name=…/> or <break time=…/>")
        at = found.end()
    plain.append(text[at:])
    result = "".join(plain)
    stray = re.search(r"<[^>]*>?", result)
    if stray:
        problems.append(f'\'{stray.group()[:40]}\': the only markup is <mark name="…"/> and <break time="…"/>')
    return result, tuple(marks), tuple(breaks), problems


def _seconds(value: str) -> float | None:
    unit = 0.001 if value.endswith("ms") else 1.0 if value.endswith("s") else None
    number = plain_number(value[: -2 if unit == 0.001 else -1]) if unit else None
    if unit is None or number is None or not 0 <= number * unit <= MAX_BREAK:
        return None
    return number * unit


def mark_names(plain: str, marks) -> list[str]:
    """What ``ID:MARK`` may name of a speech with this text: start, end, its marks, word1 … wordN."""
    words = len(re.findall(r"\w+(?:['’-]\w+)*", plain))
    return ["start", "end", *(m for m, _ in marks), *(f"word{n}" for n in range(1, words + 1))]


def speech_time(text: str, speeches: dict[str, list[str]]) -> tuple[str, str, float] | str | None:
    """``ID:MARK±N`` → (speech, mark, ms); None if ``text`` is no speech time; a message if it is
    a malformed one or names a mark the SPEECH read before it lacks."""
    if ":" not in text:
        return None
    found = _TIME.fullmatch(text)
    if not found:
        return f"expected SPEECH_ID:MARK, optionally ±N ms (e.g. greet:wave-300), got '{text[:60]}'"
    offset = 0.0
    if found["offset"]:
        number = plain_number(found["offset"][1:])
        if number is None or number > 86_400_000:
            return f"expected ±N milliseconds after {found['speech']}:{found['mark']}, got '{found['offset'][:40]}'"
        offset = -number if found["offset"][0] == "-" else number
    names = speeches.get(found["speech"])
    if names is not None and found["mark"] not in names:
        close = difflib.get_close_matches(found["mark"], names, 3, 0.4) or names[:3]
        return f"SPEECH '{found['speech']}' has no mark '{found['mark']}' (closest: {', '.join(close)})"
    return found["speech"], found["mark"], offset


def build(p, e, speeches: dict[str, list[str]]):
    """The ``d.Speech`` of element ``e`` (None where it has errors); its marks are remembered in
    ``speeches`` for the times that follow."""
    for key, what in NOT_YET.items():
        if key in e.params:
            _, location, raw = p._value(e, key)
            p._fail(e, location, raw, f"{key} ({what}) is not supported yet in SPEECH")
    speech_id = p.name(e, "SPEECH_ID")
    character = p.name(e, "CHARACTER")
    lines = [value for value, _ in e.texts]
    recording = _recording(p, e)
    if not lines and recording is None and not e.failed:
        p._fail(e, e.location, e.text, "SPEECH needs TEXT (TEXT:words to say, one or more lines), or AUDIO")
    text = " ".join(lines)
    plain, marks, breaks, problems = markup(text)
    where = e.texts[0][1] if e.texts else e.location
    if recording is not None and (marks or breaks):
        problems.append("a recording's times are its own: no <mark> or <break> (name its words: ID:wordN)")
    for problem in problems:
        p._fail(e, where, e.text, f"TEXT: {problem}")
    if len(plain) > MAX_TEXT_CHARS:
        p._fail(e, where, e.text, f"TEXT: {len(plain):,} characters, more than the {MAX_TEXT_CHARS:,} one SPEECH says")
    elif p.speech_chars + len(plain) > MAX_SCRIPT_CHARS:
        message = f"TEXT: the script's SPEECHes say more than the {MAX_SCRIPT_CHARS:,} characters of one script"
        p._fail(e, where, e.text, message)
    p.speech_chars += len(plain)
    if lines and not plain.strip() and recording is None:
        p._fail(e, where, e.text, "TEXT: nothing to say")
    if speech_id is not None and speech_id in speeches:
        _, location, raw = p._value(e, "SPEECH_ID")
        p._fail(e, location, raw, f"SPEECH_ID:{speech_id} is given to an earlier SPEECH; each needs its own")
    start = start_of(p, e, speeches, "asap, +N, N or SPEECH_ID:MARK±N")
    rate = _ranged(p, e, "RATE", RATE, "words a minute")
    pitch = _ranged(p, e, "PITCH", FACTOR, "times the voice's") or 1.0
    volume = _ranged(p, e, "VOLUME", FACTOR, "times the voice's")
    articulation = _ranged(p, e, "ARTICULATION", ARTICULATION, "times the viseme weights")
    lipsync = _choice(p, e, "LIPSYNC", LIPSYNC) or "visemes"
    interrupt = _choice(p, e, "INTERRUPT", ("true", "false")) == "true"
    p.ignore(e, KEYS | NOT_YET.keys())
    if e.failed or speech_id is None or character is None:
        return None
    if recording is None:
        speeches[speech_id] = mark_names(plain, marks)
    else:
        speeches[speech_id] = ["start", "end", *(f"word{n}" for n in range(1, len(recording.plan.words) + 1))]
    return d.Speech(
        speech_id,
        character,
        plain,
        start,
        marks,
        breaks,
        voice=_text(p, e, "VOICE"),
        language=_text(p, e, "LANGUAGE"),
        planner=_text(p, e, "PLANNER"),
        rate=rate,
        pitch=pitch,
        volume=1.0 if volume is None else volume,
        lipsync=lipsync,
        articulation=1.0 if articulation is None else articulation,
        interrupt=interrupt,
        feedback_id=_text(p, e, "FEEDBACK_ID"),
        recording=recording,
        location=e.location,
    )


def _recording(p, e) -> Recording | None:
    """The files saying the speech (``AUDIO``, ``PHONEMES``, ``PHONE_SET``), read; None without them."""
    given = {key: p._value(e, key) for key in ("AUDIO", "PHONEMES", "PHONE_SET") if key in e.params}
    if "AUDIO" not in given and "PHONEMES" not in given:
        if "PHONE_SET" in given:
            _, location, raw = given["PHONE_SET"]
            p._fail(e, location, raw, "PHONE_SET is the phone set of PHONEMES: give those")
        return None
    paths = {}
    for key in ("AUDIO", "PHONEMES"):
        if key in given:
            found = _beside(p.source, given[key][0], p.files)
            if isinstance(found, str):
                p._fail(e, given[key][1], given[key][2], f"{key}: {found}")
                return None
            paths[key] = found
    phone_set = given["PHONE_SET"][0] if "PHONE_SET" in given else None
    try:
        plan = recorded_plan(paths.get("AUDIO"), paths.get("PHONEMES"), phone_set)
    except (AssetError, FileError) as error:
        key = "PHONEMES" if "PHONEMES" in paths and str(paths["PHONEMES"]) in str(error) else "AUDIO"
        key = key if key in given else next(iter(paths))
        p._fail(e, given[key][1], given[key][2], f"{key}: {error}")
        return None
    return Recording(
        given["AUDIO"][0] if "AUDIO" in given else None,
        given["PHONEMES"][0] if "PHONEMES" in given else None,
        phone_set,
        plan,
    )


def _beside(source: str, name: str, files: Path | bool = True) -> Path | str:
    """The file ``name`` relative to the script ``source``'s folder (or the folder ``files``), or
    why it may not be read: a script names only files beside it or below it (a path from a client
    stays in its folder); with ``files`` False, none."""
    if files is False:
        return "this script may name no files (a network client's: the server names a --media-dir for them)"
    if isinstance(files, Path):
        folder = files
    else:
        folder = Path(source).parent if source and not source.startswith("<") else Path.cwd()
    if not name:
        return "a file name is expected"
    path = folder / name
    try:
        inside = Path(name).is_absolute() is False and path.resolve().is_relative_to(folder.resolve())
    except (OSError, ValueError):
        inside = False
    if not inside:
        return f"'{name[:80]}' is not beside the script or below it (a script names only its own folder's files)"
    return path


def start_of(p, e, speeches: dict[str, list[str]], forms: str) -> d.Start:
    """An element's START: asap, +N, N or a speech's mark ± N ms (default: asap for a SPEECH, 0 else)."""
    if "START" not in e.params:
        return d.Start("asap" if e.name == "SPEECH" else "absolute", 0.0)
    text, location, raw = p._value(e, "START")
    if text == "asap":
        return d.Start("asap", 0.0)
    found = speech_time(text, speeches)
    if isinstance(found, str):
        p._fail(e, location, raw, f"START: {found}")
        return d.Start("asap", 0.0)
    if found is not None:
        return d.Start("mark", found[2], (found[0], found[1]))
    relative, value = p.milliseconds(e, "START", forms)
    return d.Start("relative" if relative else "absolute", value or 0.0)


def _text(p, e, key: str) -> str | None:
    return p._value(e, key)[0] or None if key in e.params else None


def _ranged(p, e, key: str, bounds: tuple[float, float], unit: str) -> float | None:
    number = p.number(e, key)
    if number is not None and not bounds[0] <= number <= bounds[1]:
        text, location, raw = p._value(e, key)
        p._fail(e, location, raw, f"{key}: expected {bounds[0]:g} to {bounds[1]:g} ({unit}), got {text}")
        return None
    return number


def _choice(p, e, key: str, allowed: tuple[str, ...]) -> str | None:
    if key not in e.params:
        return None
    text, location, raw = p._value(e, key)
    if text.lower() not in allowed:
        p._fail(e, location, raw, f"{key}: expected {' or '.join(allowed)}, got '{text[:40]}'")
        return None
    return text.lower()
