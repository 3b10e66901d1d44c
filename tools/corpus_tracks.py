"""Bake every EMBRScript of the outside corpus on the default character, or compare two such bakes:
the check that a refactoring changed no motion.

    python tools/corpus_tracks.py bake DIR           # one DIR/<name>.npz per corpus script
    python tools/corpus_tracks.py compare OLD NEW    # the largest difference per script; exit 1 over 1e-6

Each script is baked alone on a fresh engine (seed 0, 30 fps, its own length); a script the engine
refuses is recorded as its error text, compared as text.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

CORPUS = Path(__file__).resolve().parents[2] / "shared" / "corpus" / "embr" / "scripts"
FIELDS = (
    "local_rotation",
    "local_translation",
    "world_position",
    "morph_weights",
    "shader_values",
    "autonomous_values",
)
TOLERANCE = 1e-6


def bake(folder: Path) -> None:
    from embr_kernel import Config, Kernel
    from embr_kernel.core.errors import EmbrError
    from embr_kernel.engine import Engine

    folder.mkdir(parents=True, exist_ok=True)
    kernel = Kernel(Config.load(use_working_directory=False, environ={}))
    for path in sorted(CORPUS.rglob("*.embr")):
        name = "-".join(path.relative_to(CORPUS).with_suffix("").parts)
        engine = Engine(kernel)
        try:
            engine.submit(path.read_text(encoding="utf-8", errors="replace"), str(path.relative_to(CORPUS)))
            track = next(iter(engine.bake(fps=30).values()))
        except EmbrError as error:
            (folder / f"{name}.txt").write_text(str(error), encoding="utf-8")
            print(f"{name}: refused")
            continue
        np.savez_compressed(folder / f"{name}.npz", time=track.time, **{f: getattr(track, f) for f in FIELDS})
        print(f"{name}: {len(track.time)} frames")


def compare(old: Path, new: Path) -> int:
    names = sorted({p.stem for p in old.iterdir()} | {p.stem for p in new.iterdir()})
    worst, failed = 0.0, []
    for name in names:
        a, b = _read(old, name), _read(new, name)
        if isinstance(a, str) or isinstance(b, str):
            same = a == b
            print(f"{name}: {'same refusal' if same else 'DIFFERENT (refused in one)'}")
            failed += [] if same else [name]
            continue
        if a["time"].shape != b["time"].shape:
            print(f"{name}: DIFFERENT frame counts {len(a['time'])} / {len(b['time'])}")
            failed.append(name)
            continue
        largest = max((float(np.max(np.abs(a[f] - b[f]))) if a[f].size else 0.0) for f in ("time", *FIELDS))
        worst = max(worst, largest)
        print(f"{name}: max difference {largest:.2e}")
        if largest > TOLERANCE:
            failed.append(name)
    print(f"{len(names)} scripts, largest difference {worst:.2e}; {len(failed)} over {TOLERANCE:g}: {failed}")
    return 1 if failed else 0


def _read(folder: Path, name: str):
    if (folder / f"{name}.txt").exists():
        return (folder / f"{name}.txt").read_text(encoding="utf-8")
    with np.load(folder / f"{name}.npz") as data:
        return {k: data[k] for k in data.files}


if __name__ == "__main__":
    if len(sys.argv) >= 3 and sys.argv[1] == "bake":
        bake(Path(sys.argv[2]))
    elif len(sys.argv) == 4 and sys.argv[1] == "compare":
        sys.exit(compare(Path(sys.argv[2]), Path(sys.argv[3])))
    else:
        sys.exit(__doc__)
