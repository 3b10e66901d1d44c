"""The renderer contract: open → draw per frame → close.

A renderer plugin registers a :class:`RendererType` by name; ``renderer =
"moderngl"`` in embr.toml or ``--renderer`` picks one. ``open`` receives the
scene's characters (with placements), the frame size and the renderer's
options, and says whether to draw offscreen or into a window. The kernel's
player (:mod:`embr_kernel.output.player`) owns the clock and the loop: it calls
``draw`` once per frame with one pose per character and a camera, and, for a
window, ``poll_events`` to learn of closing, resizing and camera keys.

Shader parameters of a pose (``Pose.shader``) are the character's: each acts
on its mask as :mod:`embr_kernel.output.shading` defines. Capabilities:
``offscreen``, ``window``, ``shader-parameters``, ``shader-snippets``
(runs a character's own GLSL).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Protocol, runtime_checkable

import attrs
import numpy as np

from embr_kernel.core.character import Character
from embr_kernel.core.placement import Placement
from embr_kernel.core.pose import Pose
from embr_kernel.output.camera import Camera

OFFSCREEN, WINDOW, SHADER_PARAMETERS, SHADER_SNIPPETS = "offscreen", "window", "shader-parameters", "shader-snippets"
BACKGROUND = (0.82, 0.84, 0.87)  # every renderer clears to this (linear RGB)


@attrs.frozen(eq=False)
class SceneCharacter:
    """A character instance to draw: its name, its character and where it stands."""

    name: str
    character: Character
    placement: Placement = Placement()


@attrs.frozen
class Event:
    """Something a window reported: ``kind`` is ``close``, ``resize`` (size),
    ``key`` (key: ``1``…``3``, ``space``, ``escape``, ``q``…), ``drag``
    (dx, dy pixels, left button) or ``scroll`` (dy)."""

    kind: str
    key: str = ""
    size: tuple[int, int] = (0, 0)
    dx: float = 0.0
    dy: float = 0.0


@runtime_checkable
class RendererSession(Protocol):
    def draw(self, poses: Sequence[Pose], camera: Camera, overlay: str = "") -> np.ndarray | None:
        """Draw one pose per character (in ``open``'s order). Offscreen: return
        the frame as an (H, W, 3) uint8 array; in a window: show it, return None.
        ``overlay`` is a short text (frame time) a window shows in a corner."""
        ...

    def poll_events(self) -> list[Event]:
        """Window sessions: what happened since the last call (offscreen: [])."""
        ...

    def close(self) -> None: ...


@runtime_checkable
class RendererType(Protocol):
    name: str
    capabilities: frozenset[str]

    def open(
        self,
        characters: Sequence[SceneCharacter],
        size: tuple[int, int],
        options: Mapping[str, Any],
        window: bool = False,
    ) -> RendererSession:
        """Prepare to draw ``characters`` at ``size`` (width, height); raise the
        project's error (e.g. no display for a window) if it cannot."""
        ...
