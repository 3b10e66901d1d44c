"""A long fuzzing run of the EMBRScript parser: mutated corpus scripts must give a description or the
project's ScriptError, nothing else, each within a time bound.

    python fuzz/fuzz_embrscript.py [--inputs 100000] [--seed 1] [--corpus ../shared/corpus/embr/scripts]

Mutations: dropped, duplicated and swapped lines and tokens, random bytes, huge numbers, deep nesting,
very long lines, invalid UTF-8. Prints the count, the outcomes and the slowest input's time.
"""

from __future__ import annotations

import argparse
import random
import time
from pathlib import Path

from embr_frontend_embrscript import parse
from embr_kernel.errors import ScriptError

HUGE = ["HOLD:1e308", "TIME_POINT:+99999999999999999999", "TARGET:1e308;-1e308;nan", "NUCLEUS:9" * 30,
        "START:-1", "SWIVEL_ANGLE:inf", "MORPH_VALUE:1e-400"]
TIME_LIMIT = 1.0  # seconds per input


def mutate(text: str, rng: random.Random) -> str:
    lines = text.split("\n")
    for _ in range(rng.randint(1, 8)):
        kind = rng.choice(["drop", "duplicate", "swap", "bytes", "huge", "nest", "long", "token", "utf8", "splice"])
        i = rng.randrange(max(1, len(lines)))
        if kind == "drop" and lines:
            del lines[i]
        elif kind == "duplicate" and lines:
            lines.insert(i, lines[i])
        elif kind == "swap" and len(lines) > 1:
            j = rng.randrange(len(lines))
            lines[i], lines[j] = lines[j], lines[i]
        elif kind == "bytes":
            lines.insert(i, bytes(rng.randrange(256) for _ in range(rng.randint(1, 60))).decode("latin-1"))
        elif kind == "huge":
            lines.insert(i, rng.choice(HUGE))
        elif kind == "nest":
            lines.insert(i, "\n".join(["BEGIN " + rng.choice(["K_POSE_SEQUENCE", "K_POSE", "POSE_TARGET", "X"])]
                                      * rng.randint(1, 500)))
        elif kind == "long":
            lines.insert(i, rng.choice(["TARGET:", "CHARACTER:", "BEGIN ", "#"]) + "1;" * rng.randint(1, 20000))
        elif kind == "token" and lines:
            tokens = lines[i].split()
            if tokens:
                tokens.insert(rng.randrange(len(tokens) + 1), rng.choice(tokens + ["END", "BEGIN", ":", "::"]))
            lines[i] = " ".join(tokens)
        elif kind == "utf8":
            lines.insert(i, b"\xff\xfe\xc3(".decode("utf-8", errors="replace"))
        elif kind == "splice" and lines:
            cut = rng.randrange(len(lines[i]) + 1)
            lines[i] = lines[i][:cut] + lines[i][cut:][::-1]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--inputs", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--corpus", type=Path, default=Path(__file__).resolve().parents[2] / "shared/corpus/embr/scripts")
    args = parser.parse_args()
    scripts = [p.read_text(encoding="utf-8") for p in sorted(args.corpus.rglob("*.embr"))]
    if not scripts:
        raise SystemExit(f"no .embr files below {args.corpus}")
    rng = random.Random(args.seed)
    outcomes = {"description": 0, "ScriptError": 0}
    slowest = 0.0
    start = time.perf_counter()
    for n in range(args.inputs):
        text = mutate(rng.choice(scripts), rng)
        began = time.perf_counter()
        try:
            parse(text, "fuzz.embr")
            outcomes["description"] += 1
        except ScriptError:
            outcomes["ScriptError"] += 1
        elapsed = time.perf_counter() - began
        slowest = max(slowest, elapsed)
        if elapsed > TIME_LIMIT:
            raise SystemExit(f"input {n} took {elapsed:.2f} s (seed {args.seed})")
    total = time.perf_counter() - start
    print(f"{args.inputs} inputs in {total:.1f} s: {outcomes['description']} descriptions, "
          f"{outcomes['ScriptError']} ScriptErrors, no other exception; slowest input {slowest * 1000:.1f} ms")


if __name__ == "__main__":
    main()
