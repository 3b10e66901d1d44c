"""``embr serve --record OUT``: every frame the server makes, kept (compactly: local rotations,
translations and scalars) and written when it stops — ``OUT.npz`` (or a scene folder, for several
characters) with the feedback as ``OUT.jsonl`` beside it; an ``.mp4``/``.gif`` OUT is that track
rendered, with its sound. At most ``[engine] max_bake_seconds`` are kept; then recording stops
with one warning, the serving goes on.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

from embr_kernel.engine import Engine
from embr_kernel.engine.feedback import Event

log = logging.getLogger("embr.serve")


class Recorder:
    def __init__(self, engine: Engine, output: str):
        self.engine, self.output = engine, Path(output)
        self.limit = float(engine.kernel.config["engine.max_bake_seconds"])
        self.times: list[float] = []
        self.poses: dict[str, list] = {name: [] for name in engine.instances}
        self.events: list[Event] = []
        self.full = False
        self._unsubscribe = engine.subscribe(self.events.append)

    def frame(self, t: float, poses) -> None:
        """On the engine's thread, after each frame."""
        if self.full:
            return
        if self.times and t - self.times[0] > self.limit:
            self.full = True
            log.warning(json.dumps({"event": "record_full", "seconds": self.limit, "output": str(self.output)}))
            return
        self.times.append(t)
        for name, pose in poses.items():
            self.poses[name].append(pose)

    def write(self) -> Path | None:
        """The recording, written whole (None: no frame was made)."""
        from embr_kernel.output.soundtrack import with_soundtrack
        from embr_kernel.output.track import PoseTrack, Scene

        self._unsubscribe()
        if not self.times:
            return None
        fps = float(self.engine.kernel.config["fps"])
        if len(self.times) > 1:
            fps = (len(self.times) - 1) / max(self.times[-1] - self.times[0], 1e-9)
        sounds = [e.sound for e in self.events if e.sound is not None]
        tracks = [
            with_soundtrack(PoseTrack.from_poses(self.engine.instances[n].character, self.times, p, n), sounds, fps)
            for n, p in self.poses.items()
        ]
        scene = Scene(tuple(tracks), {n: i.spec.placement for n, i in self.engine.instances.items()})
        video = self.output.suffix.lower() in (".mp4", ".gif")
        stem = self.output.with_suffix("")  # OUT is .npz, .mp4 or .gif (embr serve checks)
        if len(tracks) == 1:
            track_path = stem.with_suffix(".npz")
            tracks[0].save(track_path)
        else:
            track_path = stem
            scene.save(track_path)
        stem.with_suffix(".jsonl").write_text("".join(e.to_json() + "\n" for e in self.events), encoding="utf-8")
        if video:
            from embr_kernel.cli import render_scene

            render_scene(scene, self.output, fps)
            return self.output
        return track_path
