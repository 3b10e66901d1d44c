"""What ``embr serve`` hands out over HTTP on its WebSocket port: a character's avatar (the
skinned glTF its configuration names), for a viewer that draws the pose stream
(``GET /v1/avatar/INSTANCE.glb``)."""

from __future__ import annotations

import functools
from pathlib import Path

from embr_kernel.assets.embr_config import read_config
from embr_kernel.core.character import Character
from embr_kernel.core.errors import EmbrError

PREFIX = "/v1/avatar/"


def avatar_path(character: Character) -> Path | None:
    """The glTF file ``character`` was built from (None: a skeleton-only character, or none known)."""
    if not character.source or not character.source.endswith(".xml"):
        return None
    return _avatar(character.source, character.name)


@functools.lru_cache(maxsize=16)
def _avatar(source: str, name: str) -> Path | None:
    try:
        specs = read_config(source)
    except (EmbrError, OSError):
        return None
    spec = next((s for s in specs if s.name == name), specs[0] if len(specs) == 1 else None)
    if spec is None or spec.avatar is None or not spec.avatar[0].is_file():
        return None
    return spec.avatar[0]


def url(instance: str, character: Character) -> str | None:
    """Where the server serves ``instance``'s avatar (None: it has none)."""
    return f"{PREFIX}{instance}.glb" if avatar_path(character) is not None else None


@functools.lru_cache(maxsize=16)
def avatar_bytes(path: Path) -> bytes:
    return path.read_bytes()
