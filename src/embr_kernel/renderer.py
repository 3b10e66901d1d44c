"""The renderer contract: open → draw per frame → close.

A renderer plugin registers a :class:`RendererType` by name; ``embr.toml``
(``renderer = "moderngl"``) or ``--renderer`` picks one. The kernel's player
owns the clock and calls ``draw`` once per frame, so the loop stays in one
place. The renderers issue fleshes out the scene and camera types.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np

#: Capabilities a renderer may declare.
OFFSCREEN, WINDOW, SHADER_PARAMETERS = "offscreen", "window", "shader-parameters"


@runtime_checkable
class RendererSession(Protocol):
    def draw(self, poses: Sequence[Any], camera: Any) -> np.ndarray | None:
        """Draw one pose per character; offscreen, return the frame as an
        (H, W, 3) uint8 array, in a window, update it and return ``None``."""
        ...

    def close(self) -> None: ...


@runtime_checkable
class RendererType(Protocol):
    name: str
    capabilities: frozenset[str]

    def open(self, characters: Sequence[Any], size: tuple[int, int],
             options: Mapping[str, Any]) -> RendererSession:
        """Prepare to draw ``characters`` (with their placements) at ``size``
        (width, height); ``options`` are this renderer's entries of embr.toml."""
        ...
