"""The character-package contract: a named body the engine can drive.

A character plugin registers a :class:`CharacterPackage` under its name (and
aliases, e.g. the default character answers to ``Amber`` and ``Alfonse``);
``character = "…"`` in embr.toml or ``--character`` picks one. ``load`` is
called only when the character is used, so listing packages stays cheap. The
characters issue defines the character model ``load`` returns.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable


@runtime_checkable
class CharacterPackage(Protocol):
    name: str
    aliases: tuple[str, ...]

    def load(self) -> Any:
        """Read the character's configuration, skeleton, mesh and libraries."""
        ...
