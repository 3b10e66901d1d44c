"""Character instances: a character *type* placed in the world under an instance name that scripts
address with ``CHARACTER:``.

A type is an installed character package, or a character of a configuration file (the original
EMBR's, on a BVH skeleton, or one's own avatar). The scene comes from ``[scene.<instance>]`` tables
in embr.toml; without any, it is one instance of the configured ``character`` (by default
``Amber``, the default character), or, where that names a configuration, one instance per
``<character>`` of it, named as there and standing side by side, as the original registered every
character. Unless its table says ``aliases``, the first instance of a character package also
answers to the package's other names (``Alfonse``, ``default``), and the first instance of a
configuration to the name it replaces (``Amber``), so that the original scripts drive it.

A character from a configuration runs the autonomous behaviours the configuration declares; the
behaviour plugins run on it only where embr.toml enables them (``[behaviours.breathing]
enabled = true``), as the original ran only what its configuration named.

An instance name is an identifier (:func:`~embr_kernel.core.names.check_instance_name`): it names the
instance's track file in a scene folder, so it can never lead a write outside it.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypedDict, overload

import attrs

from embr_kernel.assets.bvh import read_skeleton
from embr_kernel.assets.character_spec import CharacterSpec
from embr_kernel.assets.embr_config import read_config
from embr_kernel.assets.library_entries import with_builders, with_bvh_folders
from embr_kernel.assets.loader import is_configuration, load_character
from embr_kernel.core.character import Character
from embr_kernel.core.errors import ConfigError, UnknownNameError, did_you_mean
from embr_kernel.core.names import check_instance_name
from embr_kernel.core.placement import Placement
from embr_kernel.plugin_system.config_keys import KERNEL_KEYS

if TYPE_CHECKING:
    from embr_kernel.plugin_system.config import Config
    from embr_kernel.plugin_system.kernel import Kernel


class _Files(TypedDict):
    """What every instance of one scene table or command takes from files: its skeleton and poses."""

    skeleton: str | None
    poses: tuple[Path, ...]


#: How far apart the instances of a configuration of several characters stand (metres).
SPACING = 1.4


@attrs.frozen
class InstanceSpec:
    name: str
    character: str  # a name the character registry knows, or the name of a character of `configuration`
    aliases: tuple[str, ...] = ()
    placement: Placement = Placement()
    #: The character configuration file that defines ``character`` (None: an installed character).
    configuration: Path | None = None
    #: ``FILE.bvh[:FRAME]``: the skeleton of a configured character that names none.
    skeleton: str | None = None
    #: Folders of BVH files added to the character as stored poses and clips.
    poses: tuple[Path, ...] = ()
    #: Behaviours this instance does without (the plugins' that embr.toml does not enable for a
    #: configured character).
    disabled_behaviours: tuple[str, ...] = ()

    @property
    def names(self) -> tuple[str, ...]:
        return (self.name, *self.aliases)

    def load(self, kernel: Kernel) -> Character:
        """The instance's character: the installed one, or the configuration's on its skeleton."""
        if self.configuration is None:
            character = kernel.character(self.character)
        else:
            skeleton = read_skeleton(self.skeleton) if self.skeleton else None
            character = load_character(
                self.configuration, self.character, skeleton, skeleton_source=f"the skeleton of {self.skeleton}"
            )
            character = _borrowed(kernel, self.character, character)
        return with_bvh_folders(character, self.poses)


def _borrowed(kernel: Kernel, name: str, character: Character) -> Character:
    """A configured character with the stored poses and clips it lacks from the installed character
    package answering to its name, where that package offers builders (see CharacterPackage)."""
    try:
        package = kernel.characters.get(name)
    except (UnknownNameError, KeyError):
        return character
    builders = getattr(package, "builders", None)
    return with_builders(character, *builders()) if builders else character


def scene_from_config(
    kernel: Kernel, character: str | None = None, skeleton: str | None = None, poses: Iterable[str | Path] = ()
) -> list[InstanceSpec]:
    """The configured instances (every character checked to exist). ``character``, ``skeleton``
    and ``poses`` are a command's own options: ``character`` (an installed name or a
    configuration file) replaces the character of a one-instance scene, ``skeleton`` the
    configured one, ``poses`` are added to the configured ones."""
    config = kernel.config
    tables = config.scene()
    if character and len(tables) > 1:
        raise ConfigError(
            "--character picks the character of a one-instance scene; this scene has "
            f"{', '.join(tables)} (set each in [scene.<name>])"
        )
    if character or not tables:
        name, options = next(iter(tables.items())) if tables else (None, {})
        return character_instances(kernel, character, skeleton, poses, name, options)
    specs: list[InstanceSpec] = []
    given = set(tables)
    for name, options in tables.items():
        reference = _reference(config, f"scene.{name}.character", options.get("character", name))
        specs += _instances(kernel, name, options, reference, True, given, skeleton, poses)
        given.update(n for spec in specs for n in spec.names)
    seen: dict[str, str] = {}
    for spec in specs:
        for n in spec.names:
            if n in seen and seen[n] != spec.name:
                raise ConfigError(f"scene: the name '{n}' is given to both '{seen[n]}' and '{spec.name}'")
            seen[n] = spec.name
    return specs


def character_instances(
    kernel: Kernel,
    reference: str | None = None,
    skeleton: str | None = None,
    poses: Iterable[str | Path] = (),
    name: str | None = None,
    options: Mapping[str, Any] | None = None,
) -> list[InstanceSpec]:
    """The instances one character (default: embr.toml's ``character``) makes on its own: an
    installed character's one (named ``name``, by default embr.toml's ``character`` or ``Amber``),
    or one per character of a configuration file, the first also answering to ``name``.
    ``options``: a scene table's."""
    if reference is None:
        reference = _reference(kernel.config, "character", kernel.config["character"])
    if name is None:
        configured = kernel.config["character"]
        name = KERNEL_KEYS["character"].default if is_configuration(configured) else configured
    return _instances(kernel, name, options or {}, reference, False, {name}, skeleton, poses)


def _instances(
    kernel: Kernel,
    name: str,
    options: Mapping[str, Any],
    reference: str,
    from_table: bool,
    given: set[str],
    skeleton: str | None,
    poses: Iterable[str | Path],
) -> list[InstanceSpec]:
    config = kernel.config
    check_instance_name(name, "scene")
    x, y, z = (float(v) for v in options.get("position", (0, 0, 0)))  # checked: three numbers
    placement = Placement((x, y, z), float(options.get("heading", 0.0)))
    if skeleton is None:
        key = f"scene.{name}.skeleton" if "skeleton" in options else "skeleton"
        skeleton = _path(config, key, options.get("skeleton", config["skeleton"]))
    folders = [
        *(_path(config, "poses", p) for p in config["poses"]),
        *(_path(config, f"scene.{name}.poses", p) for p in options.get("poses", ())),
        *poses,
    ]
    common = _Files(skeleton=skeleton, poses=tuple(Path(p) for p in folders))
    if is_configuration(reference):
        return _configured(kernel, name, Path(reference), options, placement, from_table, common)
    try:
        package = kernel.characters.get(reference)
    except UnknownNameError as error:
        raise ConfigError(f"scene instance '{name}': {error}") from None
    aliases = options.get("aliases")
    if aliases is None:  # the character package's other names, to its first instance
        aliases = [n for n in (package.name, *getattr(package, "aliases", ())) if n not in given]
    return [InstanceSpec(name, reference, tuple(aliases), placement, **common)]


def _configured(
    kernel: Kernel,
    name: str,
    path: Path,
    options: Mapping[str, Any],
    placement: Placement,
    from_table: bool,
    common: _Files,
) -> list[InstanceSpec]:
    """The instances of configuration ``path``: for a ``[scene.<name>]`` table, its character
    ``name`` (or its only one); otherwise one per character, the first also answering to ``name``."""
    characters = read_config(path)
    for c in characters:
        check_instance_name(c.name, f"{path}: <character name>")
    if from_table:
        chosen = [c for c in characters if c.name == name] or (characters if len(characters) == 1 else [])
        if not chosen:
            names = [c.name for c in characters]
            raise ConfigError(
                f"scene instance '{name}': {path} defines {', '.join(names)}; name the instance "
                f"after one of them{did_you_mean(name, names)}"
            )
        return [
            InstanceSpec(
                name,
                chosen[0].name,
                tuple(options.get("aliases", ())),
                placement,
                path,
                disabled_behaviours=_plugins_off(kernel, chosen[0]),
                **common,
            )
        ]
    defined = {c.name for c in characters}
    extra = tuple(n for n in (name, *options.get("aliases", ())) if n not in defined)
    count = len(characters)
    return [
        InstanceSpec(
            c.name,
            c.name,
            extra if k == 0 else (),
            Placement(
                (SPACING * ((count - 1) / 2 - k) + placement.position[0], *placement.position[1:]), placement.heading
            ),
            path,
            disabled_behaviours=_plugins_off(kernel, c),
            **common,
        )
        for k, c in enumerate(characters)
    ]


def _plugins_off(kernel: Kernel, spec: CharacterSpec) -> tuple[str, ...]:
    """The behaviour plugins a configured character goes without: those embr.toml does not enable
    (its own behaviours, even one named like a plugin's, run)."""
    own = {b.name for b in spec.behaviours}
    enabled = {
        name
        for name in kernel.behaviours.implementations()
        if (setting := kernel.config.options("behaviours", name).get("enabled")) is not None and setting.value is True
    }
    return tuple(sorted(set(kernel.behaviours.implementations()) - own - enabled))


def _reference(config: Config, key: str, value: str) -> str:
    """A ``character`` value: a configuration file's path (see :func:`_path`), or a character's name."""
    path = _path(config, key, value)
    return path if is_configuration(path) else value


@overload
def _path(config: Config, key: str, value: str) -> str: ...
@overload
def _path(config: Config, key: str, value: None) -> None: ...
def _path(config: Config, key: str, value: str | None) -> str | None:
    """``value`` of ``key`` as a path: relative to embr.toml's folder when the file gave it."""
    if value is None:
        return None
    setting, file = config.settings.get(tuple(key.split("."))), config.path
    from_file = setting is not None and file is not None and setting.source.startswith(str(file))
    return str(file.parent / value) if file is not None and from_file and not Path(value).is_absolute() else value
