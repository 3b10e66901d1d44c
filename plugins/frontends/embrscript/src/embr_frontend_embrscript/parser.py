"""EMBRScript → motion description.

The whole original language (see docs/embrscript.md): lines of whitespace-separated tokens, ``#``
comments, ``BEGIN <ELEMENT>`` … ``END``, ``KEY:VALUE`` parameters, ``TIME_RESET``. Every error of a
script is collected with its line and column; a script with any error yields no description. What
the original accepted in real scripts but is dubious is accepted with a warning.

:class:`IncrementalParser` reads a script in chunks (as it arrives over a network): each top-level
element takes effect at its ``END`` (``TIME_RESET`` at once), and an error inside one rejects that
element whole.

Reading is bounded by the input: numbers follow the language's grammar (not Python's), every time
lies within :data:`MAX_TIME_MS`, and the limits below (nesting, line length, size, diagnostics kept)
are each a located error, so work and memory stay linear in the text whatever it holds.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Iterable
from pathlib import Path

import attrs

from embr_kernel.core import description as d
from embr_kernel.core.errors import ScriptError
from embr_kernel.core.numbers import INTEGER, plain_number

from . import speech

#: The latest time a script may name, in ms (24 h): every TIME_POINT, HOLD, START (absolute or
#: ``+`` relative), FADE_IN and FADE_OUT lies in 0 .. MAX_TIME_MS.
MAX_TIME_MS = 86_400_000
#: The range of a TIME_WARP's σ: beyond it the profile is as steep as the warp allows (and 1/σ
#: stays finite).
WARP_SIGMA = (0.001, 1000.0)
#: The range of a NUCLEUS id (the original's C ``int``).
NUCLEUS_IDS = (-(2**31), 2**31 - 1)
#: The most characters a number may have (sign, digits, point, exponent).
MAX_NUMBER_CHARS = 64
#: The deepest nesting of BEGIN … END read (the language needs 3); deeper content is skipped.
MAX_DEPTH = 16
#: The longest line read, in characters; a longer one is skipped.
MAX_LINE_CHARS = 1_000_000
#: The most characters of one submission: a whole script given to :func:`parse`, or one top-level
#: element read by :class:`IncrementalParser` (64 Mi).
MAX_SCRIPT_CHARS = 64 * 2**20

#: CRLF, CR and LF all end a line.
_LINE_END = re.compile(r"\r\n|\r|\n")
#: How much of a whole script :func:`parse` feeds at a time (bounds what one feed holds).
_CHUNK = 1 << 20

CONSTRAINTS = {
    "POSITION_CONSTRAINT": ("BODY_GROUP", "JOINT", "TARGET", "OFFSET", "FEEDBACK_ID"),
    "ORIENTATION_CONSTRAINT": ("BODY_GROUP", "JOINT", "DIRECTION", "NORMAL", "FEEDBACK_ID"),
    "SWIVEL_CONSTRAINT": ("BODY_GROUP", "SWIVEL_ANGLE", "FEEDBACK_ID"),
    "LOOK_AT_CONSTRAINT": ("BODY_GROUP", "TARGET", "FEEDBACK_ID"),
    "POSE_TARGET": ("BODY_GROUP", "POSE_KEY", "INFLUENCE", "FEEDBACK_ID"),
    "MORPH_TARGET": ("MORPH_KEY", "MORPH_VALUE", "FEEDBACK_ID"),
    "SHADER": ("SHADER_KEY", "SHADER_VALUE", "FEEDBACK_ID"),
    "AUTONOMOUS_BEHAVIOR": ("BEHAVIOR_KEY", "BEHAVIOR_VALUE", "FEEDBACK_ID"),
    "ROOT_CONSTRAINT": ("TARGET", "HEADING", "LEAN", "GAIT", "FEEDBACK_ID"),
}
#: Parameters the original read in any constraint (those a kind does not use have no effect).
CONSTRAINT_KEYS = frozenset(k for keys in CONSTRAINTS.values() for k in keys) | {"TIME_WARP", "FEEDBACK_MESSAGE"}
KEYS = {
    "K_POSE_SEQUENCE": frozenset(
        {"CHARACTER", "START", "FADE_IN", "FADE_OUT", "TIME_WARP", "INTERPOLATION", "FEEDBACK_MESSAGE"}
    ),
    "K_POSE": frozenset({"TIME_POINT", "HOLD", "NUCLEUS", "FEEDBACK_MESSAGE"}),
    "ANIMATION": frozenset({"TIME_POINT", "HOLD", "ANIMATION_CLIP", "BODY_GROUP", "FEEDBACK_MESSAGE"}),
    "NUCLEUS": frozenset({"NUCLEUS_ID", "SPATIAL_EXT", "TEMPORAL_EXT", "POWER", "FLUIDITY", "FEEDBACK_MESSAGE"}),
    **{name: CONSTRAINT_KEYS for name in CONSTRAINTS},
}
KEYS = {"SPEECH": speech.KEYS | speech.NOT_YET.keys(), **KEYS}  # first: K_POSE_SEQUENCE's CHARACTER stays its home
#: Where each element may stand.
PARENTS = {
    "K_POSE_SEQUENCE": None,
    "NUCLEUS": None,
    "SPEECH": None,
    "K_POSE": "K_POSE_SEQUENCE",
    "ANIMATION": "K_POSE_SEQUENCE",
    **{name: "K_POSE" for name in CONSTRAINTS},
}
HOME = {key: element for element, keys in KEYS.items() if element not in CONSTRAINTS for key in keys} | {
    key: "a constraint" for key in CONSTRAINT_KEYS
}
ALL_KEYS = frozenset(HOME) | {"FEEDBACK_MESSAGE"}
INTERPOLATIONS = ("linear", "slerp", "squad")
WARP_PROFILES = ("EXP", "TAN")
#: What a builder returns for a constraint accepted with a warning that does nothing: it is left out.
_DROPPED = object()


@attrs.define(slots=True)
class _Open:
    """An element being read: its parameters (raw, with locations) and children."""

    name: str
    location: d.Location
    text: str
    params: dict = attrs.Factory(dict)
    children: list = attrs.Factory(list)
    failed: bool = False
    messages: list = attrs.Factory(list)  # FEEDBACK_MESSAGEs inside, emitted after the top-level element
    texts: list = attrs.Factory(list)  # a SPEECH's TEXT lines: (value, location)


@attrs.frozen
class Accepted:
    """A top-level item that takes effect now."""

    item: d.Item
    warnings: tuple[d.Diagnostic, ...] = ()
    #: warnings found but not kept (over the parser's ``max_errors``)
    omitted: int = 0


@attrs.frozen
class Rejected:
    """A top-level element (or a stray line) with errors: it changes nothing."""

    diagnostics: tuple[d.Diagnostic, ...]
    location: d.Location
    #: diagnostics found but not kept (over the parser's ``max_errors``)
    omitted: int = 0


class IncrementalParser:
    """Feed text in any chunks; get what took effect or was rejected, element by element.

    At most ``max_errors`` diagnostics are kept for each top-level element (or, with
    ``per_element=False``, over the whole input, as :func:`parse` reads a file); the rest are
    counted: in their event's ``omitted``, in ``omitted`` over the whole input, and
    ``first_omitted`` is where the first one left out lies. ``max_line_chars``: the longest line
    read (a longer one is reported, rejecting the element it is in, and skipped to its end).
    ``files``: where a script's ``AUDIO:``/``PHONEMES:`` may come from — True: beside the script
    (``source``'s folder) or below it; a folder: that folder or below (a network client's scripts);
    False: nowhere."""

    def __init__(
        self,
        source: str = "<script>",
        max_errors: int = d.MAX_ERRORS,
        per_element: bool = True,
        max_line_chars: int = MAX_LINE_CHARS,
        files: Path | bool = True,
    ):
        if max_errors < 1:
            raise ValueError(f"max_errors must be at least 1, got {max_errors}")
        if not 1 <= max_line_chars <= MAX_LINE_CHARS:
            raise ValueError(f"max_line_chars must be 1 … {MAX_LINE_CHARS:,}, got {max_line_chars}")
        self.max_line_chars = max_line_chars
        self.files = files
        self.source = source
        self.max_errors = max_errors
        self.per_element = per_element
        self.line = 0
        self.omitted = 0
        self.first_omitted: d.Location | None = None
        self._partial: list[str] = []  # the pieces of a line not ended yet
        self._partial_chars = 0
        self._carriage = False  # the last chunk ended with a CR
        self._overlong = False  # the rest of an over-long line is being dropped
        self._skipping = 0  # BEGINs still open in content that is skipped (too deep, too large)
        self._stray: d.Location | None = None  # the first error outside any element on this line
        self._chars = 0  # characters of the top-level element now open
        self._stack: list[_Open] = []
        self._diagnostics: list[d.Diagnostic] = []  # for the element now open at top level
        self._errors = 0  # errors found in it, kept or not
        self._omitted = 0  # diagnostics found in it but not kept
        self._kept = 0  # diagnostics kept towards max_errors
        self._nuclei: dict[int, d.Location] = {}  # NUCLEUS ids defined since the last TIME_RESET
        self._speeches: dict[str, list[str]] = {}  # SPEECH ids read so far → the marks each has
        self.speech_chars = 0  # the characters they say, all together (speech.MAX_SCRIPT_CHARS)
        self._events: list = []

    @property
    def open(self) -> bool:
        """Whether a top-level element is being read (begun, not ended)."""
        return bool(self._stack)

    @property
    def partial(self) -> bool:
        """Whether the input so far ends inside a line (no line end yet)."""
        return bool(self._partial_chars)

    # -- input ----------------------------------------------------------------------------------
    def feed(self, text: str) -> list:
        if not text:
            return []
        if self.line == 0 and not self._partial and not self._overlong and text.startswith("\ufeff"):
            text = text[1:]
        if self._carriage:  # a CR that ended the last chunk: a line end, with or without its LF
            text = "\r" + text
        self._carriage = text.endswith("\r")
        lines = _LINE_END.split(text[:-1] if self._carriage else text)
        tail = lines.pop()
        if lines:  # the first piece ends the line begun in earlier chunks
            lines[0] = "".join(self._partial) + lines[0]
            self._partial, self._partial_chars = [], 0
        for raw in lines:
            if self._overlong:  # the end of a line already reported as too long
                self._overlong = False
                self.line += 1
            else:
                self._line(raw)
        if not self._overlong:  # pieces of a line are joined once, at its end: linear in any chunking
            self._partial.append(tail)
            self._partial_chars += len(tail)
            if self._partial_chars > self.max_line_chars:
                self._too_long(self.line + 1)
                self._overlong, self._partial, self._partial_chars = True, [], 0
        events, self._events = self._events, []
        return events

    def finish(self) -> list:
        """The end of input: the last line, and an error for elements left open."""
        if self._overlong:
            self._overlong = False
            self.line += 1
        elif self._partial_chars or self._carriage:
            self._line("".join(self._partial))
        self._partial, self._partial_chars, self._carriage = [], 0, False
        while self._stack:
            element = self._stack[-1]
            self._error(
                element.location, element.text, f"BEGIN {element.name.lstrip('?')} is never closed (expected END)"
            )
            self._stack.pop()
            if not self._stack:
                self._flush_rejected(element.location)
        self._skipping = 0
        events, self._events = self._events, []
        return events

    # -- lines ------------------------------------------------------------------------------------
    def _line(self, raw: str) -> None:
        """Read one line; what it holds outside any element with errors is rejected as one."""
        self._read(raw)
        if self._stray is not None:
            self._flush_strays()

    def _read(self, raw: str) -> None:
        self.line += 1
        if len(raw) > self.max_line_chars:
            self._too_long(self.line)
            return
        if self._stack:
            self._chars += len(raw) + 1
            if self._chars > MAX_SCRIPT_CHARS:
                self._too_large()
                return
        hash_at = raw.find("#")
        code = raw if hash_at < 0 else raw[:hash_at]
        tokens = code.split()
        if not tokens:
            return
        position = 0
        i = 0
        count = len(tokens)
        while i < count:
            token = tokens[i]
            position = code.find(token, position)
            column = position + 1
            position += len(token)
            if self._skipping:
                if token == "BEGIN":
                    self._skipping += 1
                    i += 1  # its name
                    if i < count:
                        position = code.find(tokens[i], position) + len(tokens[i])
                elif token == "END":
                    self._skipping -= 1
            elif token == "BEGIN":
                if i + 1 >= count:
                    self._error(self._at(column), raw, "BEGIN needs the element's name on the same line")
                    self._fail_top()
                else:
                    i += 1
                    name = tokens[i]
                    position = code.find(name, position)
                    self._begin(name, self._at(column), raw, position + 1)
                    position += len(name)
            elif token == "END":
                self._end(self._at(column), raw)
            elif token == "TIME_RESET":
                self._time_reset(self._at(column), raw)
            elif token.startswith("TEXT:") and self._stack and self._stack[-1].name == "SPEECH":
                self._stack[-1].texts.append((speech.text_line(raw[column - 1 :]), self._at(column + 5)))
                return  # the rest of the line is its text
            else:
                key, colon, value = token.partition(":")
                if colon:
                    self._parameter(key, value, self._at(column), raw, column + len(key) + 1)
                else:
                    self._error(
                        self._at(column),
                        raw,
                        f"unknown keyword '{token}' (expected BEGIN, END, TIME_RESET or KEY:VALUE)",
                    )
                    self._fail_top()
            i += 1

    def _at(self, column: int) -> d.Location:
        return d.Location(self.source, self.line, column)

    def _too_long(self, line: int) -> None:
        """Line ``line`` is longer than ``max_line_chars``: reported, not read."""
        limit = self.max_line_chars
        named = " (MAX_LINE_CHARS)" if limit == MAX_LINE_CHARS else ""
        self._error(
            d.Location(self.source, line, limit + 1),
            "",
            f"line longer than {limit:,} characters{named}; it is not read",
        )
        self._fail_top()
        self._flush_strays()

    def _too_large(self) -> None:
        """The open top-level element holds more than MAX_SCRIPT_CHARS: rejected now, the rest
        of it skipped."""
        element = self._stack[0]
        self._error(
            self._at(1),
            "",
            f"BEGIN {element.name} at line {element.location.line} holds more than "
            f"{MAX_SCRIPT_CHARS:,} characters (MAX_SCRIPT_CHARS); it is rejected",
        )
        self._skipping += len(self._stack)
        self._stack.clear()
        self._flush_rejected(element.location)

    # -- structure --------------------------------------------------------------------------------
    def _begin(self, name: str, location: d.Location, raw: str, name_column: int) -> None:
        if not self._stack:
            self._flush_strays()  # errors before it on its line are not its own
        parent = self._stack[-1].name if self._stack else None
        name_location = d.Location(self.source, self.line, name_column)
        if len(self._stack) >= MAX_DEPTH:
            self._error(
                name_location,
                raw,
                f"BEGIN {name} nests deeper than {MAX_DEPTH} levels (MAX_DEPTH; "
                "an END missing before it?); what it holds is skipped",
            )
            self._fail_top()
            self._skipping = 1
            return
        if name not in PARENTS:
            self._error(name_location, raw, f"unknown element '{name}' (expected {_expected_children(parent)})")
            self._fail_top()
            self._stack.append(_Open("?" + name, location, raw, failed=True))  # its END closes it, not the parent
            return
        if PARENTS[name] != parent:
            where = f"inside {parent}" if parent else "at top level"
            self._error(name_location, raw, f"{name} cannot stand {where} (expected {_expected_children(parent)})")
            self._fail_top()
            self._stack.append(_Open(name, location, raw, failed=True))
            return
        if not self._stack:
            self._chars = len(raw) + 1
        self._stack.append(_Open(name, location, raw))

    def _end(self, location: d.Location, raw: str) -> None:
        if not self._stack:
            self._error(location, raw, "END without a matching BEGIN")
            self._fail_top(location)
            return
        element = self._stack.pop()
        node = None
        if not element.name.startswith("?"):  # build even a failed element: its own errors are reported too
            node = _BUILDERS[element.name](self, element)
        if self._stack:
            parent = self._stack[-1]
            if node is None:
                parent.failed = True
            elif node is not _DROPPED:
                parent.children.append(node)
            parent.messages.extend(element.messages)
            return
        if node is None or self._errors:
            self._flush_rejected(element.location)
            return
        if isinstance(node, d.Nucleus):
            self._nuclei.setdefault(node.id, element.location)  # where the node was built from
        self._events.append(Accepted(node, tuple(self._diagnostics), self._omitted))
        self._events.extend(Accepted(m) for m in element.messages)
        self._reset_reports()

    def _time_reset(self, location: d.Location, raw: str) -> None:
        if self._stack:
            self._error(location, raw, f"TIME_RESET inside {self._stack[-1].name}; put it between elements")
            self._fail_top()
            return
        self._nuclei.clear()
        self._flush_strays()
        self._events.append(Accepted(d.TimeReset(location=location)))

    def _parameter(self, key: str, value: str, location: d.Location, raw: str, value_column: int) -> None:
        if not self._stack:
            if key == "FEEDBACK_MESSAGE":
                self._flush_strays()
                self._events.append(Accepted(d.FeedbackMessage(value, location=location)))
            elif key in ALL_KEYS:
                self._error(location, raw, f"{key} outside an element (it belongs in {HOME[key]})")
                self._fail_top(location)
            else:
                self._error(location, raw, f"unknown keyword '{key}'")
                self._fail_top(location)
            return
        element = self._stack[-1]
        if element.name.startswith("?"):
            return  # inside an unknown element: already reported
        if key == "FEEDBACK_MESSAGE":
            element.messages.append(d.FeedbackMessage(value, location=location))
            return
        allowed = KEYS[element.name]
        if key not in allowed:
            if key in ALL_KEYS:
                self._error(location, raw, f"{key} belongs in {HOME[key]}, not in {element.name}")
            else:
                self._error(location, raw, f"unknown keyword '{key}' in {element.name}")
            element.failed = True
            return
        if key in element.params:
            self._warning(location, raw, f"{key} given twice in {element.name}; the last one counts")
        element.params[key] = (value, location, raw, value_column)

    # -- reporting --------------------------------------------------------------------------------
    def _report(self, severity: str, location: d.Location, raw: str, message: str) -> None:
        """Keep a diagnostic, or count it once the element holds ``max_errors``."""
        if severity == "error":
            self._errors += 1
        if self._kept < self.max_errors:
            self._diagnostics.append(d.Diagnostic(severity, location, message, raw))
            self._kept += 1
            return
        self._omitted += 1
        self.omitted += 1
        if self.first_omitted is None:
            self.first_omitted = location

    def _error(self, location: d.Location, raw: str, message: str) -> None:
        self._report("error", location, raw, message)

    def _fail(self, element: _Open, location: d.Location, raw: str, message: str) -> None:
        """An error that makes ``element`` yield nothing."""
        self._error(location, raw, message)
        element.failed = True

    def _warning(self, location: d.Location, raw: str, message: str) -> None:
        self._report("warning", location, raw, message)

    def _fail_top(self, location: d.Location | None = None) -> None:
        """The element open fails; outside any element, the line's strays are rejected."""
        if self._stack:
            self._stack[-1].failed = True
        elif self._stray is None:
            self._stray = location or self._at(1)

    def _flush_strays(self) -> None:
        if self._stray is not None:
            self._flush_rejected(self._stray)
            self._stray = None

    def _flush_rejected(self, location: d.Location) -> None:
        if self._diagnostics or self._omitted:
            self._events.append(Rejected(tuple(self._diagnostics), location, self._omitted))
        self._reset_reports()

    def _reset_reports(self) -> None:
        self._diagnostics, self._errors, self._omitted = [], 0, 0
        if self.per_element:
            self._kept = 0

    # -- values -----------------------------------------------------------------------------------
    def _value(self, element: _Open, key: str):
        value, location, raw, column = element.params[key]
        return value, d.Location(self.source, location.line, column), raw

    def number(self, element: _Open, key: str, default=None, minimum: float | None = None):
        """``key``'s value as a number of the language (finite, >= ``minimum`` where given), or
        ``default`` if absent or wrong (an error then)."""
        if key not in element.params:
            return default
        text, location, raw = self._value(element, key)
        number = _number(text)
        if number is None:
            self._fail(element, location, raw, _not_a_number(key, text))
            return default
        if minimum is not None and number < minimum:
            self._fail(element, location, raw, f"{key} must be >= {minimum:g}, got {text}")
            return default
        return number

    def duration(self, element: _Open, key: str) -> float:
        """A HOLD or fade: milliseconds in 0 .. MAX_TIME_MS (0 if absent or wrong)."""
        number = self.number(element, key, 0.0, minimum=0)
        if number > MAX_TIME_MS:
            text, location, raw = self._value(element, key)
            self._fail(element, location, raw, _too_late(key, text))
            return 0.0
        return number

    def integer(self, element: _Open, key: str, default=None):
        """``key``'s value as a whole number within :data:`NUCLEUS_IDS` (the language's ids)."""
        if key not in element.params:
            return default
        text, location, raw = self._value(element, key)
        low, high = NUCLEUS_IDS
        if len(text) <= MAX_NUMBER_CHARS and INTEGER.fullmatch(text) and low <= int(text) <= high:
            return int(text)
        self._fail(element, location, raw, f"{key}: expected a whole number from {low} to {high}, got '{_shown(text)}'")
        return default

    def _missing(self, element: _Open, key: str, required: bool) -> bool:
        """Whether ``key`` is absent (an error if it is ``required``)."""
        if key in element.params:
            return False
        if required:
            self._fail(element, element.location, element.text, f"{element.name} needs {key}")
        return True

    def name(self, element: _Open, key: str, required: bool = True):
        if self._missing(element, key, required):
            return None
        text, location, raw = self._value(element, key)
        if not text:
            self._fail(element, location, raw, f"{key}: expected a name, got nothing")
            return None
        return text

    def vector(self, element: _Open, key: str, required: bool = True):
        if self._missing(element, key, required):
            return None
        text, location, raw = self._value(element, key)
        parts = text.split(";", 3)
        values = [_number(p) for p in parts] if len(parts) <= 3 else []
        if not values or None in values:
            self._fail(element, location, raw, f"{key}: expected x;y;z, got '{_shown(text)}'")
            return None
        if len(values) < 3:
            read = tuple(values + [values[-1]] * (3 - len(values)))
            self._warning(
                location,
                raw,
                f"{key}: {len(values)} component{'s' if len(values) > 1 else ''} "
                f"read as {_vector_text(read)}, as the original did",
            )
            return read
        return tuple(values)

    def time(self, element: _Open, key: str, required: bool = False):
        if key not in element.params:
            if required:
                self._warning(element.location, element.text, f"{element.name} without {key}: 0 assumed")
            return d.TimePoint(0.0, False)
        found = speech.speech_time(self._value(element, key)[0], self._speeches)
        if isinstance(found, str):
            _, location, raw = self._value(element, key)
            self._fail(element, location, raw, f"{key}: {found}")
            return d.TimePoint(0.0, False)
        if found is not None:
            return d.TimePoint(found[2], False, (found[0], found[1]))
        relative, number = self.milliseconds(element, key, "+N, N or SPEECH_ID:MARK±N")
        return d.TimePoint(0.0 if number is None else number, relative)

    def milliseconds(self, element: _Open, key: str, forms: str) -> tuple[bool, float | None]:
        """A time ``+N`` or ``N``: whether it is relative, and its milliseconds (None, with an
        error, unless a number of the language in 0 .. MAX_TIME_MS)."""
        text, location, raw = self._value(element, key)
        relative = text.startswith("+")
        body = text[1:] if relative else text
        number = None if relative and body[:1] in ("+", "-") else _number(body)
        if number is None or number < 0:
            self._fail(element, location, raw, f"{key}: expected {forms} (milliseconds, >= 0), got '{_shown(text)}'")
            return relative, None
        if number > MAX_TIME_MS:
            self._fail(element, location, raw, _too_late(key, text))
            return relative, None
        return relative, number

    def ignore(self, element: _Open, used: Iterable[str]) -> None:
        """Warn about parameters this element's kind does not use (the original ignored them)."""
        for key in element.params.keys() - set(used) - {"TIME_WARP"}:  # a constraint's warp is read by it
            _, location, raw, _ = element.params[key]
            self._warning(location, raw, f"{key} has no effect in {element.name}; ignored")


def _number(text: str) -> float | None:
    """A number as the language writes it (:mod:`embr_kernel.core.numbers`), if finite; None otherwise."""
    return plain_number(text, MAX_NUMBER_CHARS)


def _not_a_number(key: str, text: str) -> str:
    if len(text) > MAX_NUMBER_CHARS:
        return f"{key}: a number has at most {MAX_NUMBER_CHARS} characters (MAX_NUMBER_CHARS), got {len(text):,}"
    return f"{key}: expected a number, got '{text}'"


def _too_late(key: str, text: str) -> str:
    return f"{key}: at most {MAX_TIME_MS} ms (24 h: MAX_TIME_MS), got '{_shown(text)}'"


def _shown(text: str) -> str:
    """A value as an error quotes it: cut to 40 characters (it may be a whole megabyte)."""
    return text if len(text) <= 40 else text[:40] + "…"


def _vector_text(v) -> str:
    return ";".join(f"{x:g}" for x in v)


@functools.cache
def _expected_children(parent: str | None) -> str:
    names = [name for name, p in PARENTS.items() if p == parent]
    return ", ".join(f"BEGIN {n}" for n in names) if names else "END"


# -- building nodes at END --------------------------------------------------------------------------


def _sequence(p: IncrementalParser, e: _Open):
    character = p.name(e, "CHARACTER")
    start = speech.start_of(p, e, p._speeches, "asap, +N, N or SPEECH_ID:MARK±N")
    warp = _time_warp(p, e)
    interpolation = None
    if "INTERPOLATION" in e.params:
        text, location, raw = p._value(e, "INTERPOLATION")
        if text not in INTERPOLATIONS:
            p._fail(e, location, raw, f"INTERPOLATION: expected {', '.join(INTERPOLATIONS)}, got '{text}'")
        interpolation = text
    fade_in = p.duration(e, "FADE_IN")
    fade_out = p.duration(e, "FADE_OUT")
    if not e.children and not e.failed:
        p._warning(e.location, e.text, "K_POSE_SEQUENCE without K_POSE or ANIMATION does nothing")
    if e.failed:
        return None
    return d.Sequence(character, start, tuple(e.children), fade_in, fade_out, warp, interpolation, location=e.location)


def _time_warp(p: IncrementalParser, e: _Open) -> d.TimeWarp | None:
    """An element's TIME_WARP (a sequence's, or a constraint's for the motion into its key pose)."""
    if "TIME_WARP" not in e.params:
        return None
    text, location, raw = p._value(e, "TIME_WARP")
    profile, _, number = text.partition(";")
    value = _number(number) if number else 1.0
    low, high = WARP_SIGMA
    if value is None or not low <= value <= high:
        p._fail(
            e,
            location,
            raw,
            f"TIME_WARP: expected EXP;σ or TAN;σ with σ from {low:g} to {high:g}, got '{_shown(text)}'",
        )
        return None
    if profile not in WARP_PROFILES:
        p._warning(location, raw, f"TIME_WARP profile '{profile}' is neither EXP nor TAN: no warp, as the original")
    return d.TimeWarp(profile, value)


def _key_pose(p: IncrementalParser, e: _Open):
    time_point = p.time(e, "TIME_POINT", required=True)
    hold = p.duration(e, "HOLD")
    nucleus = p.integer(e, "NUCLEUS")
    if e.failed:
        return None
    return d.KeyPose(time_point, tuple(e.children), hold, nucleus, location=e.location)


def _animation(p: IncrementalParser, e: _Open):
    time_point = p.time(e, "TIME_POINT", required=True)
    hold = p.duration(e, "HOLD")
    clip = p.name(e, "ANIMATION_CLIP")
    group = p.name(e, "BODY_GROUP")
    if e.failed:
        return None
    return d.Animation(time_point, clip, group, hold, location=e.location)


def _nucleus(p: IncrementalParser, e: _Open):
    identifier = p.integer(e, "NUCLEUS_ID")
    if identifier is None and "NUCLEUS_ID" not in e.params:
        p._fail(e, e.location, e.text, "NUCLEUS needs NUCLEUS_ID")
    elif identifier in p._nuclei:  # the engine lets a redefinition replace it, for what follows
        _, location, raw = p._value(e, "NUCLEUS_ID")
        p._warning(
            location,
            raw,
            f"NUCLEUS_ID:{identifier} is already defined (at {p._nuclei[identifier]}); "
            "this definition replaces it for what follows",
        )
    values = {}
    for key, field in (
        ("SPATIAL_EXT", "spatial"),
        ("TEMPORAL_EXT", "temporal"),
        ("POWER", "power"),
        ("FLUIDITY", "fluidity"),
    ):
        values[field] = p.number(e, key, 0.0)
        if values[field] is not None and not -1.0 <= values[field] <= 1.0:
            _, location, raw = p._value(e, key)
            p._warning(location, raw, f"{key} {values[field]:g} is outside -1..1; it will be clamped")
    if e.failed:
        return None
    return d.Nucleus(identifier, location=e.location, **values)


def _feedback(p: IncrementalParser, e: _Open):
    return p.name(e, "FEEDBACK_ID", required=False)


def _position(p, e):
    group, joint, target = p.name(e, "BODY_GROUP"), p.name(e, "JOINT"), p.vector(e, "TARGET")
    offset = p.vector(e, "OFFSET", required=False) or (0.0, 0.0, 0.0)
    p.ignore(e, CONSTRAINTS[e.name])
    warp = _time_warp(p, e)
    return (
        None
        if e.failed
        else d.PositionConstraint(group, joint, target, offset, _feedback(p, e), time_warp=warp, location=e.location)
    )


def _orientation(p, e):
    group, joint = p.name(e, "BODY_GROUP"), p.name(e, "JOINT")
    direction = p.vector(e, "DIRECTION", required=False)
    normal, aimed_by, notes = d.DEFAULT_NORMAL, "DIRECTION", []
    if "NORMAL" in e.params:
        text, location, raw = p._value(e, "NORMAL")
        if text in d.AXES:
            normal = d.AXES[text]
        else:
            vector = p.vector(e, "NORMAL")
            if vector is not None and direction is None:
                notes.append(
                    (
                        location,
                        raw,
                        "NORMAL given as a vector without DIRECTION: read as the direction "
                        "the joint's default axis (local -Z) points along",
                    )
                )
                direction, aimed_by = vector, "NORMAL"
            elif vector is not None:
                notes.append((location, raw, "NORMAL given as a vector: read as the joint's local axis"))
                normal = vector
    p.ignore(e, CONSTRAINTS[e.name])
    warp = _time_warp(p, e)
    aimless = None if e.failed else _aimless(p, e, direction, normal, aimed_by)
    if aimless is not None:
        p._warning(*aimless)
        return _DROPPED
    for note in notes:
        p._warning(*note)
    return (
        None
        if e.failed
        else d.OrientationConstraint(
            group, joint, direction, normal, _feedback(p, e), time_warp=warp, location=e.location
        )
    )


def _aimless(p: IncrementalParser, e: _Open, direction, normal, aimed_by: str) -> tuple[d.Location, str, str] | None:
    """Why an orientation constraint aims nothing, located, or None. The original's authoring tools
    wrote ``DIRECTION:0;0;0`` for "no orientation" (0;0;0 is also its default) and its solver then
    moved nothing, so such a constraint is left out with a warning rather than refused."""
    dropped = "so the constraint is dropped" + (
        " (its FEEDBACK_ID is not reported)" if "FEEDBACK_ID" in e.params else ""
    )
    if direction is None:
        return (
            e.location,
            e.text,
            "ORIENTATION_CONSTRAINT without DIRECTION: no orientation (the original's "
            f"default, 0;0;0, which its solver did nothing with), {dropped}",
        )
    if not any(direction):
        _, location, raw = p._value(e, aimed_by)
        return (
            location,
            raw,
            f"{aimed_by} is the zero vector: no orientation (the original's solver did nothing with it), {dropped}",
        )
    if not any(normal):
        _, location, raw = p._value(e, "NORMAL")
        return location, raw, f"NORMAL is the zero vector: no axis to aim, {dropped}"
    return None


def _swivel(p, e):
    group = p.name(e, "BODY_GROUP")
    angle = p.number(e, "SWIVEL_ANGLE")
    used = list(CONSTRAINTS[e.name])
    if angle is None and "TARGET" in e.params:
        angle = p.number(e, "TARGET")
        _, location, raw = p._value(e, "TARGET")
        p._warning(location, raw, "TARGET on SWIVEL_CONSTRAINT read as SWIVEL_ANGLE (degrees), as the scripts meant")
        used.append("TARGET")
    if angle is None and not e.failed:
        p._fail(e, e.location, e.text, "SWIVEL_CONSTRAINT needs SWIVEL_ANGLE")
    p.ignore(e, [*used, "JOINT"])
    warp = _time_warp(p, e)
    return None if e.failed else d.SwivelConstraint(group, angle, _feedback(p, e), time_warp=warp, location=e.location)


def _look_at(p, e):
    group, target = p.name(e, "BODY_GROUP"), p.vector(e, "TARGET")
    p.ignore(e, [*CONSTRAINTS[e.name], "JOINT"])
    warp = _time_warp(p, e)
    return None if e.failed else d.LookAtConstraint(group, target, _feedback(p, e), time_warp=warp, location=e.location)


def _pose_target(p, e):
    group, pose = p.name(e, "BODY_GROUP"), p.name(e, "POSE_KEY")
    influence = p.number(e, "INFLUENCE", 1.0)
    p.ignore(e, CONSTRAINTS[e.name])
    warp = _time_warp(p, e)
    return (
        None if e.failed else d.PoseTarget(group, pose, influence, _feedback(p, e), time_warp=warp, location=e.location)
    )


def _root(p, e):
    target = p.vector(e, "TARGET")
    heading, lean = p.number(e, "HEADING", 0.0), p.number(e, "LEAN", 0.0)
    gait = None
    if "GAIT" in e.params:
        text, location, raw = p._value(e, "GAIT")
        gait = text.upper()
        if gait not in d.GAITS:
            p._fail(e, location, raw, f"GAIT '{text}': expected one of {', '.join(d.GAITS)} (or none: the feet stay)")
    p.ignore(e, CONSTRAINTS[e.name])
    warp = _time_warp(p, e)
    return (
        None
        if e.failed
        else d.RootConstraint(target, heading, lean, gait, _feedback(p, e), time_warp=warp, location=e.location)
    )


def _scalar(kind, key, value_key):
    def build(p, e):
        name = p.name(e, key)
        value = p.number(e, value_key)
        if value is None and not e.failed:
            p._fail(e, e.location, e.text, f"{e.name} needs {value_key}")
        p.ignore(e, [*CONSTRAINTS[e.name], "BODY_GROUP"])
        warp = _time_warp(p, e)
        return None if e.failed else kind(name, value, _feedback(p, e), time_warp=warp, location=e.location)

    return build


_BUILDERS = {
    "SPEECH": lambda p, e: speech.build(p, e, p._speeches),
    "K_POSE_SEQUENCE": _sequence,
    "K_POSE": _key_pose,
    "ANIMATION": _animation,
    "NUCLEUS": _nucleus,
    "POSITION_CONSTRAINT": _position,
    "ORIENTATION_CONSTRAINT": _orientation,
    "SWIVEL_CONSTRAINT": _swivel,
    "LOOK_AT_CONSTRAINT": _look_at,
    "POSE_TARGET": _pose_target,
    "ROOT_CONSTRAINT": _root,
    "MORPH_TARGET": _scalar(d.MorphTarget, "MORPH_KEY", "MORPH_VALUE"),
    "SHADER": _scalar(d.ShaderTarget, "SHADER_KEY", "SHADER_VALUE"),
    "AUTONOMOUS_BEHAVIOR": _scalar(d.AutonomousTarget, "BEHAVIOR_KEY", "BEHAVIOR_VALUE"),
}


def parse(text: str, source: str = "<script>", max_errors: int = d.MAX_ERRORS) -> d.Script:
    """The description of a whole script; raises :class:`~embr_kernel.core.errors.ScriptError`
    with its diagnostics if any error is found. At most ``max_errors`` diagnostics are kept, then
    one says how many more there were."""
    if len(text) > MAX_SCRIPT_CHARS:
        raise ScriptError(
            [
                d.Diagnostic(
                    "error",
                    _location_of(text, MAX_SCRIPT_CHARS, source),
                    f"the script holds {len(text):,} characters; one submission may hold "
                    f"at most {MAX_SCRIPT_CHARS:,} (MAX_SCRIPT_CHARS)",
                )
            ]
        )
    parser = IncrementalParser(source, max_errors, per_element=False)
    items: list[d.Item] = []
    diagnostics: list[d.Diagnostic] = []
    rejected = False
    for event in _events(parser, text):
        if isinstance(event, Accepted):
            items.append(event.item)
            diagnostics += event.warnings
        else:
            diagnostics += event.diagnostics
            rejected = True
    diagnostics.sort(key=lambda x: (x.location.line, x.location.column))
    if parser.first_omitted is not None:  # set with the first diagnostic left out
        diagnostics.append(
            d.omitted(parser.omitted, max_errors, parser.first_omitted, "error" if rejected else "warning")
        )
    if rejected:
        raise ScriptError(diagnostics)
    return d.Script(tuple(items), source, tuple(diagnostics))


def _events(parser: IncrementalParser, text: str):
    """Every event of ``text`` read whole, fed a chunk at a time so that no more than one
    chunk's events are held."""
    for at in range(0, len(text), _CHUNK):
        yield from parser.feed(text[at : at + _CHUNK])
    yield from parser.finish()


def _location_of(text: str, offset: int, source: str) -> d.Location:
    """Where character ``offset`` of ``text`` lies (CR, LF and CRLF end lines)."""
    line_ends = text.count("\n", 0, offset) + text.count("\r", 0, offset) - text.count("\r\n", 0, offset)
    start = max(text.rfind("\n", 0, offset), text.rfind("\r", 0, offset)) + 1
    return d.Location(source, line_ends + 1, offset - start + 1)
