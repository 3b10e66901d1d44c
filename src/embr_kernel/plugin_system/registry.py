"""Name-keyed registries: how configuration picks one implementation by name.

Plugins fill them through the ``register_*`` hooks. Resolving a name follows
three rules, in order:

1. a name beats an alias (the default character answers to ``Amber`` only
   while no installed character is named so);
2. ``[plugins.choose.<kind>]`` in embr.toml picks the distribution outright;
3. a built-in yields to an installed plugin claiming the same name; two
   installed plugins claiming it are a :class:`~embr_kernel.core.errors.NameConflictError`.
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Mapping
from typing import Any, Generic, Protocol, TypeVar

import attrs

from embr_kernel.core.errors import ConfigError, NameConflictError, UnknownNameError


class Named(Protocol):
    """What every registered implementation has: the name configuration picks it by."""

    @property
    def name(self) -> str: ...


T = TypeVar("T", bound=Named)

_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


@attrs.frozen
class Entry(Generic[T]):
    name: str
    value: T
    plugin: str
    distribution: str
    builtin: bool
    alias: bool = False


@attrs.frozen
class RegistryKind:
    """One registry: its kind (``"renderer"``), the hook that fills it, the
    members every implementation must have, and its embr.toml table."""

    kind: str
    hook: str
    members: tuple[str, ...]
    #: The embr.toml table of implementation options, e.g. ``"renderers"``.
    table: str

    @property
    def key(self) -> str:
        """``"blend_policy"``: the kind as a configuration key."""
        return self.kind.replace(" ", "_")


class Registry(Generic[T]):
    def __init__(
        self, kind: RegistryKind, choices: Mapping[str, str] | None = None, hints: Mapping[str, str] | None = None
    ):
        self.kind = kind
        self.choices = dict(choices or {})  # name -> distribution picked by configuration
        self.hints = dict(hints or {})  # name -> distribution that would provide it
        self._entries: dict[str, list[Entry[T]]] = {}

    def add(self, value: T, plugin: str, distribution: str, builtin: bool) -> None:
        """Register ``value`` under its ``name`` and ``aliases``; a malformed
        implementation raises ``TypeError`` (the plugin is then reported as failed)."""
        missing = [m for m in self.kind.members if not hasattr(value, m)]
        if missing:
            raise TypeError(f"{self.kind.kind} {value!r} lacks {', '.join(missing)}")
        names = [(value.name, False)] + [(a, True) for a in getattr(value, "aliases", ())]
        for name, _ in names:
            if not isinstance(name, str) or not _NAME.match(name):
                raise TypeError(f"{self.kind.kind} name {name!r} is not a plain name")
        for name, alias in names:
            self._entries.setdefault(name, []).append(Entry(name, value, plugin, distribution, builtin, alias))

    def withdraw(self, plugin: str) -> None:
        """Remove everything ``plugin`` registered (it failed later on)."""
        for name in list(self._entries):
            self._entries[name] = [e for e in self._entries[name] if e.plugin != plugin]
            if not self._entries[name]:
                del self._entries[name]

    def resolve(self, name: str) -> Entry[T]:
        entries = self._entries.get(name)
        if not entries:
            hint = self.hints.get(name)
            raise UnknownNameError(
                self.kind.kind, name, self.names(), f"; install it with: pip install {hint}" if hint else ""
            )
        named = [e for e in entries if not e.alias]
        entries = named or entries
        chosen = self.choices.get(name)
        if chosen is not None:
            for e in entries:
                if e.distribution == chosen:
                    return e
            raise ConfigError(
                f"plugins.choose.{self.kind.key}.{name} picks '{chosen}', but "
                f"{self.kind.kind} '{name}' comes from {_dists(entries)}"
            )
        installed = [e for e in entries if not e.builtin]
        if len({e.distribution for e in installed}) > 1:
            raise NameConflictError(self.kind.kind, name, {e.distribution for e in installed})
        return (installed or entries)[-1]

    def get(self, name: str) -> T:
        return self.resolve(name).value

    def names(self) -> list[str]:
        return sorted(self._entries)

    def implementations(self) -> dict[str, T]:
        """``{name: implementation}`` under each implementation's own name (aliases left out)."""
        chosen: dict[str, T] = {}
        for name in self.names():
            entry = self.resolve(name)
            if not entry.alias:
                chosen[name] = entry.value
        return chosen

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def entries(self) -> list[Entry[T]]:
        return [e for name in self.names() for e in self._entries[name]]

    def notes(self) -> list[str]:
        """How each shared name resolves, for ``embr plugins``."""
        notes = []
        for name in self.names():
            entries = self._entries[name]
            if len(entries) < 2:
                continue
            label = f"{self.kind.kind} '{name}'"
            try:
                winner = self.resolve(name)
            except (NameConflictError, ConfigError) as error:
                notes.append(f"conflict: {error}")
                continue
            losers = [e for e in entries if e is not winner]
            notes.append(f"{label}: {_dists([winner])} wins over {_dists(losers)}")
        return notes


def _dists(entries: list[Entry[Any]]) -> str:
    return " and ".join(
        sorted(
            {e.distribution + (" (built-in)" if e.builtin else "") + (" (alias)" if e.alias else "") for e in entries}
        )
    )
