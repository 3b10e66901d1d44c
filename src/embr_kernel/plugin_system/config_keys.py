"""The keys of embr.toml the kernel knows, the values each takes (one number validator,
:class:`Number`, for the file, the command line and scene tables), and the configuration's limits."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import attrs

from embr_kernel.core.errors import ConfigError, shown
from embr_kernel.core.numbers import INTEGER, MAX_INTEGER_DIGITS, NUMBER
from embr_kernel.core.pose import Channel

#: The largest configuration file read: 1 MiB.
MAX_CONFIG_BYTES = 2**20
#: How deeply tables and arrays may nest in a configuration (TOML nested deeper is refused).
MAX_CONFIG_DEPTH = 16
#: The longest number written on the command line (digits, sign, point and exponent).
MAX_NUMBER_LENGTH = 64
#: Frames per second of renders and bakes.
FPS_RANGE = (1.0, 1000.0)
#: Width and height of a rendered frame, pixels.
FRAME_SIZE_RANGE = (16, 8192)
#: Seconds a command-line duration (``--duration``, ``--seconds``, ``FILE@SECONDS``) may span: 24 h.
MAX_SECONDS = 86_400.0
#: How far (metres, on each axis) from the origin a scene instance may stand.
SCENE_EXTENT_M = 10_000.0


Path_ = tuple[str, ...]


def parse_number(text: str, what: str, integer: bool = False) -> int | float:
    """``text`` as a number of the plain grammar (ASCII digits, sign, point, exponent), finite
    and of at most MAX_INTEGER_DIGITS digits if an integer; a ConfigError naming ``what`` otherwise."""
    text = text.strip()
    if len(text) > MAX_NUMBER_LENGTH:
        raise ConfigError(f"{what}: a number of {len(text)} characters (at most {MAX_NUMBER_LENGTH})")
    if not (INTEGER if integer else NUMBER).fullmatch(text):
        raise ConfigError(f"{what}: expected {'an integer' if integer else 'a number'}, got {shown(text)}")
    if INTEGER.fullmatch(text):
        digits = len(text.lstrip("+-"))
        if digits > MAX_INTEGER_DIGITS:
            raise ConfigError(f"{what}: an integer has at most {MAX_INTEGER_DIGITS} digits, got {digits}")
        return int(text)
    value = float(text)
    if not math.isfinite(value):
        raise ConfigError(f"{what}: {shown(text)} is out of the range of numbers")
    return value


@attrs.frozen
class Number:
    """What numbers a key or option takes: finite, within ``low``..``high`` (``unit`` for
    messages), an integer where ``integer``. Text (the command line) is parsed by :func:`parse_number`."""

    low: float
    high: float
    integer: bool = False
    unit: str = ""

    def __call__(self, value: Any, what: str) -> int | float:
        """``value`` (a number or its text) if it is one of these; a ConfigError naming ``what``."""
        if isinstance(value, str):
            value = parse_number(value, what, self.integer)
        if not self.holds(value):
            kind = "an integer" if self.integer else "a number"
            raise ConfigError(
                f"{what} must be {kind} from {self.low:g} to {self.high:g}{self.unit}, got {shown(value)}"
            )
        return value

    def holds(self, value: Any) -> bool:
        """Whether ``value`` (a number, not text) is one of these."""
        if isinstance(value, bool) or not isinstance(value, int if self.integer else (int, float)):
            return False
        if isinstance(value, int) and abs(value) >= 10**MAX_INTEGER_DIGITS:
            return False
        return math.isfinite(value) and self.low <= value <= self.high


def frame_size(text: Any, what: str = "size") -> tuple[int, int]:
    """``WIDTHxHEIGHT`` (each within FRAME_SIZE_RANGE) as (width, height); a ConfigError naming ``what``."""
    low, high = FRAME_SIZE_RANGE
    parts = text.lower().split("x") if isinstance(text, str) else []
    if (
        len(parts) != 2
        or not all(INTEGER.fullmatch(p.strip()) and len(p.strip()) <= 5 for p in parts)
        or not all(low <= int(p) <= high for p in parts)
    ):
        raise ConfigError(
            f"{what} {shown(text)}: expected WIDTHxHEIGHT, e.g. 640x480, from {low} to {high} pixels each"
        )
    return int(parts[0]), int(parts[1])


@attrs.frozen
class Key:
    default: Any
    type: type
    help: str
    #: What values it takes beyond its type (a :class:`Number`, :func:`frame_size`): raises a ConfigError.
    check: Callable[[Any, str], Any] | None = None


KERNEL_KEYS: dict[str, Key] = {
    "renderer": Key("moderngl", str, "renderer that draws the characters"),
    "character": Key(
        "Amber",
        str,
        "character (instance name) a script drives when none is configured, or a "
        "character configuration file (one instance per character it defines)",
    ),
    "skeleton": Key(None, str, "FILE.bvh[:FRAME]: the rest pose of a configured character without a skeleton"),
    "poses": Key([], list, "folders of BVH files added to every character as stored poses and clips"),
    "camera": Key("upper", str, "camera: upper, full, face, or x,y,z@tx,ty,tz"),
    "size": Key("640x480", str, "frame size, WIDTHxHEIGHT", frame_size),
    "fps": Key(30.0, float, "frames per second of renders and bakes", Number(*FPS_RANGE)),
    "engine.max_bake_seconds": Key(
        3600.0,
        float,
        "longest bake without a duration (seconds): a script ending later needs --duration",
        Number(1.0, MAX_SECONDS, unit=" s"),
    ),
    **{f"blending.{c.value}": Key("priority", str, f"blend policy for the {c.value} channel") for c in Channel},
    "plugins.load": Key(None, list, "load only these plugins (all when unset)"),
    "plugins.disable": Key([], list, "plugins not to load"),
    "plugins.strict": Key(False, bool, "a plugin that fails to load is an error"),
}

ENVIRONMENT = {
    "EMBR_LOAD_PLUGINS": "plugins.load",
    "EMBR_DISABLE_PLUGINS": "plugins.disable",
    "EMBR_STRICT_PLUGINS": "plugins.strict",
}

KEY_PATTERNS = ("plugins.choose.<kind>.<name>", "<table>.<name>.<option>", "scene.<instance>.<option>")

_PLACE = Number(-SCENE_EXTENT_M, SCENE_EXTENT_M)
_HEADING = Number(-360.0, 360.0)
_PERSONALITY = Number(-1.0, 1.0)

#: ``[scene.<instance>]`` options: (check, what is expected).
SCENE_OPTIONS: dict[str, tuple[Callable[[Any], bool], str]] = {
    "character": (lambda v: isinstance(v, str), "a character name or a configuration file"),
    "skeleton": (lambda v: isinstance(v, str), "a BVH file, FILE.bvh[:FRAME]"),
    "poses": (lambda v: isinstance(v, list) and all(isinstance(x, str) for x in v), "a list of folders"),
    "aliases": (lambda v: isinstance(v, list) and all(isinstance(x, str) for x in v), "a list of names"),
    "position": (
        lambda v: isinstance(v, list) and len(v) == 3 and all(_PLACE.holds(x) for x in v),
        f"[x, y, z] in metres, each from {-SCENE_EXTENT_M:g} to {SCENE_EXTENT_M:g}",
    ),
    "heading": (_HEADING.holds, "degrees, a number from -360 to 360"),
    "disabled_behaviours": (
        lambda v: isinstance(v, list) and all(isinstance(x, str) for x in v),
        "a list of behaviour names",
    ),
    "personality": (
        lambda v: isinstance(v, list) and len(v) == 4 and all(_PERSONALITY.holds(x) for x in v),
        "[spatial, temporal, power, fluidity], each in -1..1",
    ),
}
