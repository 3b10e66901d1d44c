"""EMBRScript → motion description.

The whole original language (see docs/embrscript.md): lines of whitespace-separated tokens, ``#``
comments, ``BEGIN <ELEMENT>`` … ``END``, ``KEY:VALUE`` parameters, ``TIME_RESET``. Every error of a
script is collected with its line and column; a script with any error yields no description. What
the original accepted in real scripts but is dubious is accepted with a warning.

:class:`IncrementalParser` reads a script in chunks (as it arrives over a network): each top-level
element takes effect at its ``END`` (``TIME_RESET`` at once), and an error inside one rejects that
element whole.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import attrs

from embr_kernel import description as d
from embr_kernel.errors import ScriptError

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
    "K_POSE_SEQUENCE": frozenset({"CHARACTER", "START", "FADE_IN", "FADE_OUT", "TIME_WARP", "INTERPOLATION",
                                  "FEEDBACK_MESSAGE"}),
    "K_POSE": frozenset({"TIME_POINT", "HOLD", "NUCLEUS", "FEEDBACK_MESSAGE"}),
    "ANIMATION": frozenset({"TIME_POINT", "HOLD", "ANIMATION_CLIP", "BODY_GROUP", "FEEDBACK_MESSAGE"}),
    "NUCLEUS": frozenset({"NUCLEUS_ID", "SPATIAL_EXT", "TEMPORAL_EXT", "POWER", "FLUIDITY", "FEEDBACK_MESSAGE"}),
    **{name: CONSTRAINT_KEYS for name in CONSTRAINTS},
}
#: Where each element may stand.
PARENTS = {"K_POSE_SEQUENCE": None, "NUCLEUS": None, "K_POSE": "K_POSE_SEQUENCE", "ANIMATION": "K_POSE_SEQUENCE",
           **{name: "K_POSE" for name in CONSTRAINTS}}
HOME = {key: element for element, keys in KEYS.items() if element not in CONSTRAINTS for key in keys} | \
    {key: "a constraint" for key in CONSTRAINT_KEYS}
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


@attrs.frozen
class Accepted:
    """A top-level item that takes effect now."""

    item: d.Item
    warnings: tuple[d.Diagnostic, ...] = ()


@attrs.frozen
class Rejected:
    """A top-level element (or a stray line) with errors: it changes nothing."""

    diagnostics: tuple[d.Diagnostic, ...]
    location: d.Location


class IncrementalParser:
    """Feed text in any chunks; get what took effect or was rejected, element by element."""

    def __init__(self, source: str = "<script>"):
        self.source = source
        self.line = 0
        self._pending = ""
        self._stack: list[_Open] = []
        self._diagnostics: list[d.Diagnostic] = []  # for the element now open at top level
        self._events: list = []

    # -- input ----------------------------------------------------------------------------------
    def feed(self, text: str) -> list:
        if self.line == 0 and not self._pending and text.startswith("\ufeff"):
            text = text[1:]
        lines = (self._pending + text).split("\n")
        self._pending = lines.pop()
        for raw in lines:
            self._line(raw)
        events, self._events = self._events, []
        return events

    def finish(self) -> list:
        """The end of input: the last line, and an error for elements left open."""
        if self._pending:
            self._line(self._pending)
            self._pending = ""
        while self._stack:
            element = self._stack[-1]
            self._error(element.location, element.text, f"BEGIN {element.name} is never closed (expected END)")
            self._stack.pop()
            if not self._stack:
                self._flush_rejected(element.location)
        events, self._events = self._events, []
        return events

    # -- lines ------------------------------------------------------------------------------------
    def _line(self, raw: str) -> None:
        self.line += 1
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
            if token == "BEGIN":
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
            else:
                key, colon, value = token.partition(":")
                if colon:
                    self._parameter(key, value, self._at(column), raw, column + len(key) + 1)
                else:
                    self._error(self._at(column), raw, f"unknown keyword '{token}' (expected BEGIN, END, "
                                                       "TIME_RESET or KEY:VALUE)")
                    self._fail_top()
            i += 1

    def _at(self, column: int) -> d.Location:
        return d.Location(self.source, self.line, column)

    # -- structure --------------------------------------------------------------------------------
    def _begin(self, name: str, location: d.Location, raw: str, name_column: int) -> None:
        parent = self._stack[-1].name if self._stack else None
        if name not in PARENTS:
            self._error(d.Location(self.source, self.line, name_column), raw,
                        f"unknown element '{name}' (expected {_expected_children(parent)})")
            self._fail_top()
            self._stack.append(_Open("?" + name, location, raw, failed=True))  # its END closes it, not the parent
            return
        if PARENTS[name] != parent:
            where = f"inside {parent}" if parent else "at top level"
            self._error(d.Location(self.source, self.line, name_column), raw,
                        f"{name} cannot stand {where} (expected {_expected_children(parent)})")
            self._fail_top()
            self._stack.append(_Open(name, location, raw, failed=True))
            return
        if not self._stack:
            self._diagnostics = []
        self._stack.append(_Open(name, location, raw))

    def _end(self, location: d.Location, raw: str) -> None:
        if not self._stack:
            self._error(location, raw, "END without a matching BEGIN")
            self._flush_rejected(location)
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
        if node is None or any(x.severity == "error" for x in self._diagnostics):
            self._flush_rejected(element.location)
        else:
            warnings = tuple(self._diagnostics)
            self._events.append(Accepted(node, warnings))
            self._events.extend(Accepted(m) for m in element.messages)
        self._diagnostics = []

    def _time_reset(self, location: d.Location, raw: str) -> None:
        if self._stack:
            self._error(location, raw, f"TIME_RESET inside {self._stack[-1].name}; put it between elements")
            self._fail_top()
            return
        self._events.append(Accepted(d.TimeReset(location=location)))

    def _parameter(self, key: str, value: str, location: d.Location, raw: str, value_column: int) -> None:
        if not self._stack:
            if key == "FEEDBACK_MESSAGE":
                self._events.append(Accepted(d.FeedbackMessage(value, location=location)))
            elif key in ALL_KEYS:
                self._error(location, raw, f"{key} outside an element (it belongs in {HOME[key]})")
                self._flush_rejected(location)
            else:
                self._error(location, raw, f"unknown keyword '{key}'")
                self._flush_rejected(location)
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
    def _error(self, location: d.Location, raw: str, message: str) -> None:
        self._diagnostics.append(d.Diagnostic("error", location, message, raw))

    def _fail(self, element: _Open, location: d.Location, raw: str, message: str) -> None:
        """An error that makes ``element`` yield nothing."""
        self._error(location, raw, message)
        element.failed = True

    def _warning(self, location: d.Location, raw: str, message: str) -> None:
        self._diagnostics.append(d.Diagnostic("warning", location, message, raw))

    def _fail_top(self) -> None:
        if self._stack:
            self._stack[-1].failed = True
        else:
            self._flush_rejected(self._at(1))

    def _flush_rejected(self, location: d.Location) -> None:
        if self._diagnostics:
            self._events.append(Rejected(tuple(self._diagnostics), location))
        self._diagnostics = []

    # -- values -----------------------------------------------------------------------------------
    def _value(self, element: _Open, key: str):
        value, location, raw, column = element.params[key]
        return value, d.Location(self.source, location.line, column), raw

    def number(self, element: _Open, key: str, default=None, minimum: float | None = None):
        if key not in element.params:
            return default
        text, location, raw = self._value(element, key)
        try:
            number = float(text)
        except ValueError:
            number = math.nan
        if not math.isfinite(number):
            self._fail(element, location, raw, f"{key}: expected a number, got '{text}'")
            return default
        if minimum is not None and number < minimum:
            self._fail(element, location, raw, f"{key} must be >= {minimum:g}, got {text}")
            return default
        return number

    def integer(self, element: _Open, key: str, default=None):
        if key not in element.params:
            return default
        text, location, raw = self._value(element, key)
        try:
            return int(text)
        except ValueError:
            self._fail(element, location, raw, f"{key}: expected a whole number, got '{text}'")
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
        parts = text.split(";")
        try:
            values = [float(p) for p in parts]
        except ValueError:
            values = []
        if not values or len(values) > 3 or not all(math.isfinite(v) for v in values):
            self._fail(element, location, raw, f"{key}: expected x;y;z, got '{text}'")
            return None
        if len(values) < 3:
            read = tuple(values + [values[-1]] * (3 - len(values)))
            self._warning(location, raw, f"{key}: {len(values)} component{'s' if len(values) > 1 else ''} "
                                         f"read as {_vector_text(read)}, as the original did")
            return read
        return tuple(values)

    def time(self, element: _Open, key: str, required: bool = False):
        if key not in element.params:
            if required:
                self._warning(element.location, element.text, f"{element.name} without {key}: 0 assumed")
            return d.TimePoint(0.0, False)
        text, location, raw = self._value(element, key)
        relative = text.startswith("+")
        try:
            number = float(text[1:] if relative else text)
        except ValueError:
            number = math.nan
        if not math.isfinite(number) or number < 0:
            self._fail(element, location, raw, f"{key}: expected +N or N (milliseconds, >= 0), got '{text}'")
        return d.TimePoint(number if math.isfinite(number) else 0.0, relative)

    def ignore(self, element: _Open, used: Iterable[str]) -> None:
        """Warn about parameters this element's kind does not use (the original ignored them)."""
        for key in element.params.keys() - set(used) - {"TIME_WARP"}:  # a constraint's warp is read by it
            _, location, raw, _ = element.params[key]
            self._warning(location, raw, f"{key} has no effect in {element.name}; ignored")


def _vector_text(v) -> str:
    return ";".join(f"{x:g}" for x in v)


def _expected_children(parent: str | None) -> str:
    names = [name for name, p in PARENTS.items() if p == parent]
    return ", ".join(f"BEGIN {n}" for n in names) if names else "END"


# -- building nodes at END --------------------------------------------------------------------------

def _sequence(p: IncrementalParser, e: _Open):
    character = p.name(e, "CHARACTER")
    start = d.Start("absolute", 0.0)
    if "START" in e.params:
        text, location, raw = p._value(e, "START")
        if text == "asap":
            start = d.Start("asap", 0.0)
        else:
            relative = text.startswith("+")
            try:
                value = float(text[1:] if relative else text)
            except ValueError:
                value = math.nan
            if not math.isfinite(value) or value < 0:
                p._fail(e, location, raw, f"START: expected asap, +N or N (milliseconds, >= 0), got '{text}'")
            else:
                start = d.Start("relative" if relative else "absolute", value)
    warp = _time_warp(p, e)
    interpolation = None
    if "INTERPOLATION" in e.params:
        text, location, raw = p._value(e, "INTERPOLATION")
        if text not in INTERPOLATIONS:
            p._fail(e, location, raw, f"INTERPOLATION: expected {', '.join(INTERPOLATIONS)}, got '{text}'")
        interpolation = text
    fade_in = p.number(e, "FADE_IN", 0.0, minimum=0)
    fade_out = p.number(e, "FADE_OUT", 0.0, minimum=0)
    if not e.children and not e.failed:
        p._warning(e.location, e.text, "K_POSE_SEQUENCE without K_POSE or ANIMATION does nothing")
    if e.failed:
        return None
    return d.Sequence(character, start, tuple(e.children), fade_in, fade_out, warp, interpolation,
                      location=e.location)


def _time_warp(p: IncrementalParser, e: _Open) -> d.TimeWarp | None:
    """An element's TIME_WARP (a sequence's, or a constraint's for the motion into its key pose)."""
    if "TIME_WARP" not in e.params:
        return None
    text, location, raw = p._value(e, "TIME_WARP")
    profile, _, number = text.partition(";")
    try:
        value = float(number) if number else 1.0
    except ValueError:
        value = math.nan
    if not math.isfinite(value) or (profile in WARP_PROFILES and value <= 0):
        p._fail(e, location, raw, f"TIME_WARP: expected EXP;σ or TAN;σ with σ > 0, got '{text}'")
        return None
    if profile not in WARP_PROFILES:
        p._warning(location, raw, f"TIME_WARP profile '{profile}' is neither EXP nor TAN: no warp, as the original")
    return d.TimeWarp(profile, value)


def _key_pose(p: IncrementalParser, e: _Open):
    time_point = p.time(e, "TIME_POINT", required=True)
    hold = p.number(e, "HOLD", 0.0, minimum=0)
    nucleus = p.integer(e, "NUCLEUS")
    if e.failed:
        return None
    return d.KeyPose(time_point, tuple(e.children), hold, nucleus, location=e.location)


def _animation(p: IncrementalParser, e: _Open):
    time_point = p.time(e, "TIME_POINT", required=True)
    hold = p.number(e, "HOLD", 0.0, minimum=0)
    clip = p.name(e, "ANIMATION_CLIP")
    group = p.name(e, "BODY_GROUP")
    if e.failed:
        return None
    return d.Animation(time_point, clip, group, hold, location=e.location)


def _nucleus(p: IncrementalParser, e: _Open):
    identifier = p.integer(e, "NUCLEUS_ID")
    if identifier is None and "NUCLEUS_ID" not in e.params:
        p._fail(e, e.location, e.text, "NUCLEUS needs NUCLEUS_ID")
    values = {}
    for key, field in (("SPATIAL_EXT", "spatial"), ("TEMPORAL_EXT", "temporal"), ("POWER", "power"),
                       ("FLUIDITY", "fluidity")):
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
    return None if e.failed else d.PositionConstraint(group, joint, target, offset, _feedback(p, e), time_warp=warp,
                                                      location=e.location)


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
                notes.append((location, raw, "NORMAL given as a vector without DIRECTION: read as the direction "
                                             "the joint's default axis (local -Z) points along"))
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
    return None if e.failed else d.OrientationConstraint(group, joint, direction, normal, _feedback(p, e),
                                                         time_warp=warp, location=e.location)


def _aimless(p: IncrementalParser, e: _Open, direction, normal,
             aimed_by: str) -> tuple[d.Location, str, str] | None:
    """Why an orientation constraint aims nothing, located, or None. The original's authoring tools
    wrote ``DIRECTION:0;0;0`` for "no orientation" (0;0;0 is also its default) and its solver then
    moved nothing, so such a constraint is left out with a warning rather than refused."""
    dropped = "so the constraint is dropped" + (" (its FEEDBACK_ID is not reported)" if "FEEDBACK_ID" in e.params
                                                 else "")
    if direction is None:
        return e.location, e.text, "ORIENTATION_CONSTRAINT without DIRECTION: no orientation (the original's " \
                                   f"default, 0;0;0, which its solver did nothing with), {dropped}"
    if not any(direction):
        _, location, raw = p._value(e, aimed_by)
        return location, raw, f"{aimed_by} is the zero vector: no orientation (the original's solver did nothing " \
                              f"with it), {dropped}"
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
    return None if e.failed else d.SwivelConstraint(group, angle, _feedback(p, e), time_warp=warp,
                                                    location=e.location)


def _look_at(p, e):
    group, target = p.name(e, "BODY_GROUP"), p.vector(e, "TARGET")
    p.ignore(e, [*CONSTRAINTS[e.name], "JOINT"])
    warp = _time_warp(p, e)
    return None if e.failed else d.LookAtConstraint(group, target, _feedback(p, e), time_warp=warp,
                                                    location=e.location)


def _pose_target(p, e):
    group, pose = p.name(e, "BODY_GROUP"), p.name(e, "POSE_KEY")
    influence = p.number(e, "INFLUENCE", 1.0)
    p.ignore(e, CONSTRAINTS[e.name])
    warp = _time_warp(p, e)
    return None if e.failed else d.PoseTarget(group, pose, influence, _feedback(p, e), time_warp=warp,
                                              location=e.location)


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
    return None if e.failed else d.RootConstraint(target, heading, lean, gait, _feedback(p, e), time_warp=warp,
                                                  location=e.location)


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
    "K_POSE_SEQUENCE": _sequence, "K_POSE": _key_pose, "ANIMATION": _animation, "NUCLEUS": _nucleus,
    "POSITION_CONSTRAINT": _position, "ORIENTATION_CONSTRAINT": _orientation, "SWIVEL_CONSTRAINT": _swivel,
    "LOOK_AT_CONSTRAINT": _look_at, "POSE_TARGET": _pose_target, "ROOT_CONSTRAINT": _root,
    "MORPH_TARGET": _scalar(d.MorphTarget, "MORPH_KEY", "MORPH_VALUE"),
    "SHADER": _scalar(d.ShaderTarget, "SHADER_KEY", "SHADER_VALUE"),
    "AUTONOMOUS_BEHAVIOR": _scalar(d.AutonomousTarget, "BEHAVIOR_KEY", "BEHAVIOR_VALUE"),
}


def parse(text: str, source: str = "<script>") -> d.Script:
    """The description of a whole script; raises :class:`~embr_kernel.errors.ScriptError`
    with every diagnostic if any error is found."""
    parser = IncrementalParser(source)
    events = parser.feed(text) + parser.finish()
    items, diagnostics = [], []
    for event in events:
        if isinstance(event, Accepted):
            items.append(event.item)
            diagnostics.extend(event.warnings)
        else:
            diagnostics.extend(event.diagnostics)
    diagnostics.sort(key=lambda x: (x.location.line, x.location.column))
    if any(x.severity == "error" for x in diagnostics):
        raise ScriptError(diagnostics)
    return d.Script(tuple(items), source, tuple(diagnostics))
