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
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

import attrs

from embr_kernel.assets.files import read_bytes
from embr_kernel.core.errors import ConfigError, did_you_mean, shown
from embr_kernel.core.names import check_instance_name
from embr_kernel.core.numbers import MAX_INTEGER_DIGITS
from embr_kernel.plugin_system.config_keys import (
    ENVIRONMENT,
    KERNEL_KEYS,
    KEY_PATTERNS,
    MAX_CONFIG_BYTES,
    MAX_CONFIG_DEPTH,
    SCENE_OPTIONS,
    Path_,
)
from embr_kernel.plugin_system.kinds import BY_KEY, BY_TABLE

CONFIG_FILENAME = "embr.toml"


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
        return {(p[0], p[1]) for p in self.settings if p[0] in BY_TABLE}  # their paths are (table, name, option)

    def items(self) -> Iterator[tuple[str, Setting]]:
        for p in sorted(self.settings, key=_display_order):
            yield ".".join(p), self.settings[p]


def _display_order(path: Path_) -> tuple[int, Path_]:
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
        holds, described = SCENE_OPTIONS[path[2]]
        if not holds(value):
            raise ConfigError(f"{source}: {key} must be {described}, got {shown(value)}")
        return
    if path[:2] == ("plugins", "choose") and len(path) == 4 and path[2] in BY_KEY:
        if isinstance(value, str):
            return
        raise ConfigError(f"{source}: {key} must name a distribution (a string), got {shown(value)}")
    raise ConfigError(
        f"{source}: unknown key '{key}'{_suggestion(path)}; valid keys: "
        f"{', '.join(KERNEL_KEYS)}, {', '.join(KEY_PATTERNS)} "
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
