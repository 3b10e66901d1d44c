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
once plugins are loaded (:meth:`embr_kernel.kernel.Kernel.check_config`).
"""

from __future__ import annotations

import os
import re
import tomllib
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

import attrs

from .errors import ConfigError, did_you_mean
from .kinds import BY_KEY, BY_TABLE
from .pose import Channel

CONFIG_FILENAME = "embr.toml"

Path_ = tuple[str, ...]


@attrs.frozen
class Key:
    default: Any
    type: type
    help: str


KERNEL_KEYS: dict[str, Key] = {
    "renderer": Key("moderngl", str, "renderer that draws the characters"),
    "character": Key("Amber", str, "character (instance name) a script drives when none is configured, or a "
                                   "character configuration file (one instance per character it defines)"),
    "skeleton": Key(None, str, "FILE.bvh[:FRAME]: the rest pose of a configured character without a skeleton"),
    "poses": Key([], list, "folders of BVH files added to every character as stored poses and clips"),
    "camera": Key("upper", str, "camera: upper, full, face, or x,y,z@tx,ty,tz"),
    "size": Key("640x480", str, "frame size, WIDTHxHEIGHT"),
    "fps": Key(30.0, float, "frames per second of renders and bakes"),
    **{f"blending.{c.value}": Key("priority", str, f"blend policy for the {c.value} channel")
       for c in Channel},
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

#: ``[scene.<instance>]`` options: (check, what is expected).
SCENE_OPTIONS = {
    "character": (lambda v: isinstance(v, str), "a character name or a configuration file"),
    "skeleton": (lambda v: isinstance(v, str), "a BVH file, FILE.bvh[:FRAME]"),
    "poses": (lambda v: isinstance(v, list) and all(isinstance(x, str) for x in v), "a list of folders"),
    "aliases": (lambda v: isinstance(v, list) and all(isinstance(x, str) for x in v), "a list of names"),
    "position": (lambda v: isinstance(v, list) and len(v) == 3 and all(
        isinstance(x, (int, float)) and not isinstance(x, bool) for x in v), "[x, y, z] in metres"),
    "heading": (lambda v: isinstance(v, (int, float)) and not isinstance(v, bool), "degrees (a number)"),
    "disabled_behaviours": (lambda v: isinstance(v, list) and all(isinstance(x, str) for x in v),
                            "a list of behaviour names"),
    "personality": (lambda v: isinstance(v, list) and len(v) == 4 and all(
        isinstance(x, (int, float)) and not isinstance(x, bool) and -1 <= x <= 1 for x in v),
        "[spatial, temporal, power, fluidity], each in -1..1"),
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
    def load(cls, path: Path | str | None = None, *, overrides: Iterable[tuple[str, Any, str]] = (),
             environ: Mapping[str, str] | None = None, use_working_directory: bool = True) -> Config:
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
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise ConfigError(f"{path}: cannot read the configuration: {error}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        message = str(error)
        where = re.search(r"\(at line (\d+), column (\d+)\)", message)
        location = f"{path}:{where[1]}:{where[2]}" if where else f"{path}"
        message = re.sub(r"\s*\(at line \d+, column \d+\)", "", message)
        raise ConfigError(f"{location}: invalid TOML: {message}") from None
    settings = {}
    for key_path, value in _leaves(data):
        line = _line_of(text, key_path)
        source = f"{path}:{line}" if line else str(path)
        _check(key_path, value, source)
        settings[key_path] = Setting(value, source)
    return settings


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
    if key in KERNEL_KEYS:
        expected = KERNEL_KEYS[key].type
        if expected is list and isinstance(value, list) and all(isinstance(v, str) for v in value):
            return
        if expected is not list and isinstance(value, expected):
            return
        if expected is float and isinstance(value, int) and not isinstance(value, bool):
            return
        wanted = {str: "a string", bool: "true or false", list: "a list of strings", float: "a number"}[expected]
        raise ConfigError(f"{source}: {key} must be {wanted}, got {value!r}")
    if path[0] in BY_TABLE and len(path) == 3:
        return
    if path[0] == "scene" and len(path) == 3:
        if path[2] not in SCENE_OPTIONS:
            raise ConfigError(f"{source}: unknown scene option '{path[2]}'{did_you_mean(path[2], SCENE_OPTIONS)}; "
                              f"[scene.<instance>] takes {', '.join(SCENE_OPTIONS)}")
        check, expected = SCENE_OPTIONS[path[2]]
        if not check(value):
            raise ConfigError(f"{source}: {key} must be {expected}, got {value!r}")
        return
    if path[:2] == ("plugins", "choose") and len(path) == 4 and path[2] in BY_KEY:
        if isinstance(value, str):
            return
        raise ConfigError(f"{source}: {key} must name a distribution (a string), got {value!r}")
    raise ConfigError(f"{source}: unknown key '{key}'{_suggestion(path)}; valid keys: "
                      f"{', '.join(KERNEL_KEYS)}, {', '.join(_PATTERNS)} "
                      f"(<table>: {', '.join(BY_TABLE)}; <kind>: {', '.join(BY_KEY)})")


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


def parse_value(text: str) -> Any:
    """A ``--set`` value: TOML if it parses (``4``, ``true``, ``["a"]``), else the text."""
    try:
        return tomllib.loads(f"value = {text}")["value"]
    except tomllib.TOMLDecodeError:
        return text


def _line_of(text: str, path: Path_) -> int | None:
    """Best effort: the line where ``path`` is assigned, for error messages."""
    table: Path_ = ()
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.split("#", 1)[0].strip()
        header = re.fullmatch(r"\[\[?\s*([^\]]+?)\s*\]\]?", stripped)
        if header:
            table = _key_parts(header[1])
            if table == path:
                return number
            continue
        assignment = re.match(r"([^=]+?)\s*=", stripped)
        if assignment and table + _key_parts(assignment[1]) == path[:len(table + _key_parts(assignment[1]))]:
            return number
    return None


def _key_parts(dotted: str) -> Path_:
    return tuple(part.strip().strip("\"'") for part in dotted.split("."))
