"""Character instances: a character *type* (skeleton, mesh, capabilities: a character package)
placed in the world under an instance name that scripts address with ``CHARACTER:``.

The scene comes from ``[scene.<instance>]`` tables in embr.toml; without any, it is one instance
of the configured ``character`` (by default ``Amber``, the default character). Unless its table
says ``aliases``, the first instance of a character package also answers to the package's other
names (``Alfonse``, ``default``).
"""

from __future__ import annotations

import attrs

from ..errors import ConfigError, UnknownNameError
from ..track import Placement


@attrs.frozen
class InstanceSpec:
    name: str
    character: str  # a name the character registry knows
    aliases: tuple[str, ...] = ()
    placement: Placement = Placement()

    @property
    def names(self) -> tuple[str, ...]:
        return (self.name, *self.aliases)


def scene_from_config(kernel) -> list[InstanceSpec]:
    """The configured instances (every character checked to exist)."""
    tables = kernel.config.scene()
    if not tables:
        tables = {kernel.config["character"]: {}}
    specs, given = [], set(tables)
    for name, options in tables.items():
        character = options.get("character", name)
        try:
            package = kernel.characters.get(character)
        except UnknownNameError as error:
            raise ConfigError(f"scene instance '{name}': {error}") from None
        package_names = [package.name, *getattr(package, "aliases", ())]
        aliases = options.get("aliases")
        if aliases is None:  # the character package's other names, to its first instance
            aliases = [n for n in package_names if n not in given]
        given.update(aliases)
        specs.append(InstanceSpec(name, character, tuple(aliases),
                                  Placement(tuple(float(v) for v in options.get("position", (0, 0, 0))),
                                            float(options.get("heading", 0.0)))))
    seen: dict[str, str] = {}
    for spec in specs:
        for n in spec.names:
            if n in seen and seen[n] != spec.name:
                raise ConfigError(f"scene: the name '{n}' is given to both '{seen[n]}' and '{spec.name}'")
            seen[n] = spec.name
    return specs
