"""embr.toml: the effective configuration, and where each value came from.

Sources, later ones winning: the kernel's defaults, the file (``--config`` or
``embr.toml`` in the working directory), the environment (``EMBR_LOAD_PLUGINS``,
``EMBR_DISABLE_PLUGINS``, ``EMBR_STRICT_PLUGINS``) and the command line
(``--renderer``, ``--character``, ``--skeleton``, ``--poses``, ``--set KEY=VALUE``). A key the kernel does
not know is an error naming the file, its line and the valid keys.

Layout::

    renderer = "moderngl"          # a name from `embr plugins`
    character = "default"          # or a character configuration: "rig/characters.xml"
    skeleton = "poseNeutral.bvh:0" # BVH[:frame] for a configuration that names no skeleton
    poses = ["bvh"]                # BVH folders: each file a stored pose and a clip

    [blending]                     # blend policy per pose channel
    rotation = "priority"

    [plugins]
    disable = ["embr-autonomous-blinking"]
    load = ["embr-actuator-morph"] # only these (omit to load all)
    strict = false                 # a failing plugin stops everything

    [plugins.choose.renderer]      # two distributions register "moderngl"
    moderngl = "embr-renderer-moderngl"

    [renderers.moderngl]           # options of one implementation
    msaa = 4

    [scene.Amber]                  # character instances (default: Amber, the default character)
    character = "default"          # or a configuration file (its character named like the instance)
    skeleton = "poseNeutral.bvh"   # as the top-level keys, for this instance (paths: relative to embr.toml)
    poses = ["bvh"]
    aliases = ["Alfonse"]
    position = [0.0, 0.0, 0.0]
    heading = 0.0
    disabled_behaviours = ["saccades"]   # autonomous behaviours this instance does without
    personality = [0.2, 0.0, 0.3, 0.0]  # default expressivity, added to every nucleus

    [behaviours.idle]              # every behaviour also takes enabled = false
    enabled = false

Implementation options are checked against what the implementation declares
once plugins are loaded (:meth:`embr_kernel.plugin_system.kernel.Kernel.check_config`), by every command.

Every number, in the file, on the command line (``--fps``, ``--set``) or in a scene table, goes
through one validator, :class:`Number`: written as a plain number (ASCII digits, sign, point,
exponent; at most ``MAX_INTEGER_DIGITS`` digits for an integer), finite, and within its key's range.
"""

from __future__ import annotations

import math
import os
import re
import tomllib
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

import attrs

from embr_kernel.assets.files import read_bytes
from embr_kernel.core.errors import ConfigError, did_you_mean, shown
from embr_kernel.core.names import check_instance_name
from embr_kernel.core.numbers import INTEGER, MAX_INTEGER_DIGITS, NUMBER
from embr_kernel.core.pose import Channel
from embr_kernel.plugin_system.kinds import BY_KEY, BY_TABLE

CONFIG_FILENAME = "embr.toml"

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

_PATTERNS = ("plugins.choose.<kind>.<name>", "<table>.<name>.<option>", "scene.<instance>.<option>")

_PLACE = Number(-SCENE_EXTENT_M, SCENE_EXTENT_M)
_HEADING = Number(-360.0, 360.0)
_PERSONALITY = Number(-1.0, 1.0)

#: ``[scene.<instance>]`` options: (check, what is expected).
SCENE_OPTIONS = {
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


@attrs.frozen
class Setting:
    value: Any
    source: str  # "default", "embr.toml:4", "EMBR_LOAD_PLUGINS", "--set"


@attrs.frozen
class Config:
    settings: Mapping[Path_, Setting]
    path: Path | None = None

    @classmethod
    def default(cls) -> Config:
        return cls.load(use_working_directory=False, environ={})

    @classmethod
    def load(
        cls,
        path: Path | str | None = None,
        *,
        overrides: Iterable[tuple[str, Any, str]] = (),
        environ: Mapping[str, str] | None = None,
        use_working_directory: bool = True,
    ) -> Config:
        """Defaults, then the file, the environment and ``overrides``
        (``(dotted key, value, source)``)."""
        settings = {tuple(k.split(".")): Setting(key.default, "default") for k, key in KERNEL_KEYS.items()}
        if path is None and use_working_directory and Path(CONFIG_FILENAME).is_file():
            path = Path(CONFIG_FILENAME)
        if path is not None:
            path = Path(path)
            settings.update(_read_file(path))
        environ = os.environ if environ is None else environ
        for variable, key in ENVIRONMENT.items():
            if variable in environ:
                settings[tuple(key.split("."))] = Setting(_from_environment(variable, environ[variable]), variable)
        for key, value, source in overrides:
            key_path = tuple(key.split("."))
            _check(key_path, value, source)
            settings[key_path] = Setting(value, source)
        return cls(settings, path)

    def __getitem__(self, key: str) -> Any:
        return self.settings[tuple(key.split("."))].value

    def source(self, key: str) -> str:
        return self.settings[tuple(key.split("."))].source

    def choices(self, kind_key: str) -> dict[str, str]:
        """``{name: distribution}`` picked under ``[plugins.choose.<kind_key>]``."""
        return {p[3]: s.value for p, s in self.settings.items() if p[:3] == ("plugins", "choose", kind_key)}

    def options(self, table: str, name: str) -> dict[str, Setting]:
        """The ``[<table>.<name>]`` entries, e.g. ``options("renderers", "moderngl")``."""
        return {p[2]: s for p, s in self.settings.items() if p[:2] == (table, name)}

    def scene(self) -> dict[str, dict[str, Any]]:
        """``{instance: {option: value}}`` from the ``[scene.<instance>]`` tables, in file order."""
        scene: dict[str, dict[str, Any]] = {}
        for p, setting in self.settings.items():
            if p[0] == "scene":
                scene.setdefault(p[1], {})[p[2]] = setting.value
        return scene

    def option_tables(self) -> set[tuple[str, str]]:
        return {p[:2] for p in self.settings if p[0] in BY_TABLE}

    def items(self) -> Iterator[tuple[str, Setting]]:
        for p in sorted(self.settings, key=_display_order):
            yield ".".join(p), self.settings[p]


def _display_order(path: Path_) -> tuple:
    key = ".".join(path)
    return (list(KERNEL_KEYS).index(key) if key in KERNEL_KEYS else len(KERNEL_KEYS), path)


def _read_file(path: Path) -> dict[Path_, Setting]:
    try:
        text = read_bytes(path, MAX_CONFIG_BYTES).decode("utf-8")
    except UnicodeDecodeError as error:
        raise ConfigError(f"{path}: cannot read the configuration: {error}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        message = str(error)
        where = re.search(r"\(at line (\d+), column (\d+)\)", message)
        location = f"{path}:{where[1]}:{where[2]}" if where else f"{path}"
        message = re.sub(r"\s*\(at line \d+, column \d+\)", "", message)
        raise ConfigError(f"{location}: invalid TOML: {message}") from None
    except RecursionError:  # inline tables or arrays nested past the interpreter's stack
        raise ConfigError(f"{path}: tables or arrays nested more than {MAX_CONFIG_DEPTH} deep") from None
    except ValueError:  # an integer past the interpreter's digit limit
        raise ConfigError(f"{path}: an integer of thousands of digits (at most {MAX_INTEGER_DIGITS})") from None
    _check_depth(data, path)
    lines = _lines(text)
    settings = {}
    for key_path, value in _leaves(data):
        line = next((lines[key_path[:n]] for n in range(len(key_path), 0, -1) if key_path[:n] in lines), None)
        source = f"{path}:{line}" if line else str(path)
        _check(key_path, value, source)
        settings[key_path] = Setting(value, source)
    return settings


def _check_depth(data: Any, path: Path) -> None:
    """Refuse tables and arrays nested deeper than MAX_CONFIG_DEPTH (without recursing)."""
    stack = [(data, 0)]
    while stack:
        value, depth = stack.pop()
        if depth > MAX_CONFIG_DEPTH:
            raise ConfigError(f"{path}: tables or arrays nested more than {MAX_CONFIG_DEPTH} deep")
        children = value.values() if isinstance(value, dict) else value if isinstance(value, list) else ()
        stack.extend((child, depth + 1) for child in children)


def _is_leaf(path: Path_) -> bool:
    if path[0] == "scene":
        return len(path) >= 3
    if path[0] in BY_TABLE:
        return len(path) >= 3
    if path[:2] == ("plugins", "choose"):
        return len(path) >= 4
    return ".".join(path) in KERNEL_KEYS


def _is_prefix(path: Path_) -> bool:
    if path[0] == "scene":
        return len(path) <= 2
    if path[0] in BY_TABLE:
        return len(path) <= 2
    if path[:2] == ("plugins", "choose"):
        return len(path) == 2 or (len(path) == 3 and path[2] in BY_KEY)
    return any(key.startswith(".".join(path) + ".") for key in KERNEL_KEYS)


def _leaves(data: Mapping[str, Any], prefix: Path_ = ()) -> Iterator[tuple[Path_, Any]]:
    for key, value in data.items():
        path = prefix + (key,)
        if isinstance(value, dict) and not _is_leaf(path):
            if not value and not _is_prefix(path):
                yield path, value  # an empty table of an unknown name: reported by _check
            yield from _leaves(value, path)
        else:
            yield path, value


def _check(path: Path_, value: Any, source: str) -> None:
    """Raise a ConfigError naming ``source`` unless ``path`` = ``value`` is valid."""
    key = ".".join(path)
    _check_numbers(key, value, source)
    if key in KERNEL_KEYS:
        expected, check = KERNEL_KEYS[key].type, KERNEL_KEYS[key].check
        ok = (
            (expected is list and isinstance(value, list) and all(isinstance(v, str) for v in value))
            or (
                expected is not list
                and isinstance(value, expected)
                and not (isinstance(value, bool) and expected is not bool)
            )
            or (expected is float and isinstance(value, int) and not isinstance(value, bool))
        )
        if not ok:
            wanted = {
                str: "a string",
                bool: "true or false",
                list: "a list of strings",
                float: "a number",
                int: "an integer",
            }[expected]
            raise ConfigError(f"{source}: {key} must be {wanted}, got {shown(value)}")
        if check is not None:
            check(value, f"{source}: {key}")
        return
    if path[0] in BY_TABLE and len(path) == 3:
        return
    if path[0] == "scene" and len(path) == 3:
        check_instance_name(path[1], source)
        if path[2] not in SCENE_OPTIONS:
            raise ConfigError(
                f"{source}: unknown scene option '{path[2]}'{did_you_mean(path[2], SCENE_OPTIONS)}; "
                f"[scene.<instance>] takes {', '.join(SCENE_OPTIONS)}"
            )
        check, expected = SCENE_OPTIONS[path[2]]
        if not check(value):
            raise ConfigError(f"{source}: {key} must be {expected}, got {shown(value)}")
        return
    if path[:2] == ("plugins", "choose") and len(path) == 4 and path[2] in BY_KEY:
        if isinstance(value, str):
            return
        raise ConfigError(f"{source}: {key} must name a distribution (a string), got {shown(value)}")
    raise ConfigError(
        f"{source}: unknown key '{key}'{_suggestion(path)}; valid keys: "
        f"{', '.join(KERNEL_KEYS)}, {', '.join(_PATTERNS)} "
        f"(<table>: {', '.join(BY_TABLE)}; <kind>: {', '.join(BY_KEY)})"
    )


def _check_numbers(key: str, value: Any, source: str) -> None:
    """Every number anywhere in ``value`` is finite and, an integer, of at most MAX_INTEGER_DIGITS digits."""
    stack = [value]
    while stack:
        item = stack.pop()
        if isinstance(item, (list, dict)):
            stack.extend(item.values() if isinstance(item, dict) else item)
        elif isinstance(item, float) and not math.isfinite(item):
            raise ConfigError(f"{source}: {key} must be a finite number, got {item!r}")
        elif isinstance(item, int) and not isinstance(item, bool) and abs(item) >= 10**MAX_INTEGER_DIGITS:
            raise ConfigError(f"{source}: {key}: an integer has at most {MAX_INTEGER_DIGITS} digits")


def _suggestion(path: Path_) -> str:
    key = ".".join(path)
    if path[0] == "scene":
        return " (instances go in a table each: [scene.<instance>] with " + ", ".join(SCENE_OPTIONS) + ")"
    if path[0] in BY_TABLE:
        return f" (options go in a table per implementation: [{path[0]}.<name>])"
    if path[:2] == ("plugins", "choose"):
        return f" (expected [plugins.choose.<kind>] with <kind> one of {', '.join(BY_KEY)})"
    candidates = [*KERNEL_KEYS, *BY_TABLE]
    return did_you_mean(key, candidates) or did_you_mean(path[0], candidates)


def _from_environment(variable: str, text: str) -> Any:
    if KERNEL_KEYS[ENVIRONMENT[variable]].type is list:
        return [name.strip() for name in text.split(",") if name.strip()]
    flag = text.strip().lower()
    if flag in ("1", "true", "yes", "on"):
        return True
    if flag in ("", "0", "false", "no", "off"):
        return False
    raise ConfigError(f"{variable}={text!r}: expected 1 or 0")


def parse_value(text: str, what: str = "--set") -> Any:
    """A ``--set`` value: TOML if it parses (``4``, ``true``, ``["a"]``), else the text."""
    if len(text) > MAX_CONFIG_BYTES:
        raise ConfigError(f"{what}: a value of {len(text)} characters (at most {MAX_CONFIG_BYTES})")
    try:
        return tomllib.loads(f"value = {text}")["value"]
    except tomllib.TOMLDecodeError:
        return text
    except RecursionError:
        raise ConfigError(f"{what}: arrays or tables nested more than {MAX_CONFIG_DEPTH} deep") from None
    except ValueError:  # an integer past the interpreter's digit limit
        raise ConfigError(f"{what}: an integer has at most {MAX_INTEGER_DIGITS} digits") from None


def _lines(text: str) -> dict[Path_, int]:
    """Best effort, in one pass: the line where each table or key is first written, for messages."""
    lines: dict[Path_, int] = {}
    table: Path_ = ()
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.split("#", 1)[0].strip()  # scans, not regular expressions: linear in the line
        if stripped.startswith("[") and stripped.endswith("]"):
            table = _key_parts(stripped.strip("[]"))
            lines.setdefault(table, number)
            continue
        key, assigned, _ = stripped.partition("=")
        if assigned and key.strip():
            lines.setdefault(table + _key_parts(key), number)
    return lines


def _key_parts(dotted: str) -> Path_:
    return tuple(part.strip().strip("\"'") for part in dotted.split("."))
