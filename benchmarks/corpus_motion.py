"""Bake every EMBRScript of the shared corpus on the default character and report its motion.

For each script: rejected (with the errors) or baked; the largest frame-to-frame rotation of any
joint (degrees) with the joint, the time and the key pose active then, and every frame above
``--threshold`` degrees. ``../shared/corpus/embr/scripts`` must be present.

Run: ``python benchmarks/corpus_motion.py [--fps 60] [--threshold 10]``
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from embr_kernel.core.errors import ScriptError
from embr_kernel.engine import Engine, EventLog

CORPUS = Path(__file__).resolve().parents[1].parent / "shared" / "corpus" / "embr" / "scripts"


def rotation_steps(track) -> np.ndarray:
    """(F-1, J) degrees each joint's local rotation turns from one frame to the next."""
    q = track.local_rotation
    dot = np.abs(np.sum(q[1:] * q[:-1], axis=-1))
    return np.degrees(2 * np.arccos(np.clip(dot, 0.0, 1.0)))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--fps", type=float, default=60.0)
    parser.add_argument("--threshold", type=float, default=10.0)
    args = parser.parse_args()
    if not CORPUS.is_dir():
        raise SystemExit(f"{CORPUS} is not present")
    rejected, worst = 0, []
    frames, seconds = 0, 0.0
    for path in sorted(CORPUS.rglob("*.embr")):
        engine = Engine()
        log = EventLog()
        engine.subscribe(log)
        name = path.relative_to(CORPUS)
        try:
            engine.submit(path.read_text(encoding="utf-8", errors="replace"), str(name))
        except ScriptError as error:
            rejected += 1
            print(f"{name}: REJECTED\n  " + "\n  ".join(str(error).splitlines()))
            continue
        begin = time.perf_counter()
        track = engine.bake(fps=args.fps)["Amber"]
        seconds += time.perf_counter() - begin
        frames += track.frames
        steps = rotation_steps(track)
        frame, joint = np.unravel_index(np.argmax(steps), steps.shape) if steps.size else (0, 0)
        peak = float(steps[frame, joint]) if steps.size else 0.0
        late = max((e.actual - e.scheduled for e in log.events if e.kind == "key"), default=0.0)
        print(
            f"{name}: {track.duration:.1f} s; largest step {peak:.1f}° ({track.joint_names[joint]} at "
            f"{track.time[frame + 1]:.3f} s); keys at most {late * 1000:.1f} ms late"
        )
        keys = sorted(
            {
                t
                for e in log.events
                if e.kind in ("key", "sequence-start", "sequence-end")
                for t in (e.scheduled, e.scheduled + e.hold)
            }
        )
        for f, j in zip(*np.nonzero(steps > args.threshold), strict=True):
            t = track.time[f + 1]
            before = max([k for k in keys if k < t - 1e-9], default=0.0)
            after = min([k for k in keys if k >= t - 1e-9], default=track.duration)
            print(
                f"    {steps[f, j]:5.1f}° {track.joint_names[j]} at {t:.3f} s, between key times {before:.3f} "
                f"and {after:.3f} s ({(after - before) * 1000:.0f} ms apart)"
            )
        worst.append((peak, str(name)))
    print(
        f"\n{len(worst)} baked, {rejected} rejected; {frames} frames in {seconds:.1f} s "
        f"({seconds / max(frames, 1) * 1e6:.0f} µs per frame); largest step {max(worst)[0]:.1f}° ({max(worst)[1]})"
    )


if __name__ == "__main__":
    main()
