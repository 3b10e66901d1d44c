"""The loop between poses and a renderer: offline (every frame of a scene
into a writer) or live (wall-clock time, window events, camera control).

The player owns the clock and calls the renderer once per frame, so every
renderer plugin only draws.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

import attrs

from embr_kernel.core.pose import Pose
from embr_kernel.output.camera import PRESETS, Camera
from embr_kernel.output.renderer import RendererSession
from embr_kernel.output.track import Scene

PoseSource = Callable[[float], Sequence[Pose]]


def scene_source(scene: Scene, layouts) -> PoseSource:
    """Poses of every track at ``t`` (the frame at or before it)."""

    def poses(t: float) -> list[Pose]:
        return [track.pose(track.frame_at(t), layout) for track, layout in zip(scene.tracks, layouts, strict=True)]

    return poses


@attrs.define
class RenderStats:
    frames: int = 0
    seconds: float = 0.0

    @property
    def fps(self) -> float:
        return self.frames / self.seconds if self.seconds > 0 else 0.0


def render_offline(
    session: RendererSession,
    source: PoseSource,
    camera: Camera,
    duration: float,
    fps: float,
    writer,
    progress: Callable[[int, int], None] | None = None,
) -> RenderStats:
    """Draw frames at ``fps`` from 0 to ``duration`` seconds into ``writer``."""
    count = max(1, int(round(duration * fps)) + 1)
    stats = RenderStats()
    start = time.perf_counter()
    for i in range(count):
        writer.add(session.draw(source(i / fps), camera))
        stats.frames += 1
        if progress:
            progress(i + 1, count)
    stats.seconds = time.perf_counter() - start
    return stats


def play_live(
    session: RendererSession,
    source: PoseSource,
    camera: Camera,
    duration: float,
    presets: Callable[[str], Camera],
    loop: bool = True,
    clock=time.perf_counter,
    max_seconds: float | None = None,
) -> RenderStats:
    """Show ``source`` in real time until the window closes (or ``max_seconds``).
    Keys: space pauses, 1/2/3 pick the camera presets, q or escape close;
    dragging orbits, scrolling zooms."""
    stats = RenderStats()
    start = last = clock()
    paused_at: float | None = None
    offset = 0.0
    frame_ms = 0.0
    while True:
        now = clock()
        for event in session.poll_events():
            if event.kind == "close" or (event.kind == "key" and event.key in ("q", "escape")):
                stats.seconds = now - start
                return stats
            if event.kind == "key" and event.key in ("1", "2", "3"):
                camera = presets(PRESETS[int(event.key) - 1])
            elif event.kind == "key" and event.key == "space":
                if paused_at is None:
                    paused_at = now
                else:
                    offset += now - paused_at
                    paused_at = None
            elif event.kind == "drag":
                camera = camera.orbit(-event.dx * 0.3, event.dy * 0.3)
            elif event.kind == "scroll":
                camera = camera.zoom(0.9**event.dy)
        t = (paused_at if paused_at is not None else now) - start - offset
        if loop and duration > 0:
            t %= duration
        session.draw(source(min(t, duration)), camera, overlay=f"{frame_ms:5.1f} ms")
        stats.frames += 1
        after = clock()
        frame_ms = (after - last) * 1000.0
        last = after
        if max_seconds is not None and after - start >= max_seconds:
            stats.seconds = after - start
            return stats
