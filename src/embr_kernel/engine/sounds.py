"""The sounds an engine plays (:meth:`Engine.play`), kept while they play: a bake begun meanwhile
hears them, ``busy_until`` waits for them, and a later sound of a name replaces the earlier (its cut)."""

from __future__ import annotations

import itertools

from embr_kernel.core.audio import Sound


class Playing:
    def __init__(self) -> None:
        self._by_name: dict[str, Sound] = {}
        self._unnamed = itertools.count()

    def add(self, sound: Sound, now: float) -> None:
        """Keep ``sound`` (in place of one of its name), forgetting those silent by ``now``."""
        self._by_name = {n: s for n, s in self._by_name.items() if s.end > now}
        self._by_name[sound.name or f"~{next(self._unnamed)}"] = sound

    def at(self, now: float) -> tuple[Sound, ...]:
        """The sounds still playing or due at ``now``."""
        return tuple(s for s in self._by_name.values() if s.end > now)

    def end(self) -> float:
        """When the last falls silent (-inf: none)."""
        return max((s.end for s in self._by_name.values()), default=float("-inf"))
