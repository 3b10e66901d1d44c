"""BML's cost from ``submit`` to the first posed frame (parse, speech plan, solve, compile, plan),
and the timing solver alone on chains of 10 to 2,000 syncs.

Targets (the BML issue): one nod ≤ 16.7 ms, AsapExamples' ``bml1.xml`` (20 speech syncs, 19
behaviours) ≤ 50 ms with the text estimate, and a block of 200 behaviours. Medians of several runs
on the default character (behaviours running), in milliseconds.

At the reader's limits (issue 18): a chain of ``MAX_BEHAVIOURS`` behaviours and a speech of
``MAX_SPEECH_SYNCS`` syncs must solve and compile (``embr_frontend_bml.parse``) within 60 s; one run
each, in seconds (``--limits``: they take a while).

Run: ``python benchmarks/bml.py [--limits]``
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import numpy as np
from embr_frontend_bml.solver import ORIGIN, Difference, Phase, equal, solve

from embr_kernel.engine import Engine

CORPUS = Path(__file__).resolve().parents[2] / "shared/corpus/bml/AsapExamples/bmlscripts/bml1.xml"
NOD = '<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="b"><head id="h1" lexeme="NOD"/></bml>'


def many(count: int) -> str:
    lexemes = ["BEAT", "CONDUIT", "NOD", "RAISE_BROWS"]
    parts = []
    for i in range(count):
        kind = ("gesture", "gesture", "head", "faceLexeme")[i % 4]
        ref = f' start="x{i - 1}:end"' if i else ""
        parts.append(f'<{kind} id="x{i}" lexeme="{lexemes[i % 4]}"{ref}/>')
    return '<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="big">' + "".join(parts) + "</bml>"


def speech(syncs: int) -> str:
    """One speech of ``syncs`` marks, a nod's stroke on the last."""
    words = "".join(f'w{i} <sync id="s{i}"/>' for i in range(syncs))
    return (
        '<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="talk">'
        f'<speech id="sp"><text>{words}</text></speech><head id="h" lexeme="NOD" stroke="sp:s{syncs - 1}"/></bml>'
    )


def solve_and_compile_s(text: str) -> float:
    """Seconds to read, solve and compile ``text`` to its motion description."""
    from embr_frontend_bml import parse

    start = time.perf_counter()
    parse(text, "bench.xml")
    return time.perf_counter() - start


def submit_to_frame_ms(text: str, repeats: int = 5, realizer: bool = False) -> float:
    """Median ms from submitting ``text`` (to the engine, or to a ``BMLRealizer`` on it: scene
    targets, arm-length fit, markers) to the first posed frame."""
    from embr_frontend_bml import BMLRealizer

    runs = []
    for _ in range(repeats):
        engine = Engine()
        engine.advance(0.0)
        live = BMLRealizer(engine) if realizer else None
        start = time.perf_counter()
        (live or engine).submit(text, "bench.xml")
        engine.step(1 / 60)
        runs.append((time.perf_counter() - start) * 1000)
    return statistics.median(runs)


def solver_ms(syncs: int) -> float:
    rng = np.random.default_rng(syncs)
    variables = [ORIGIN] + [f"v{i}" for i in range(syncs)]
    system, phases = [], []
    for i in range(1, syncs):
        a, b = f"v{i - 1}", f"v{i}"
        system.append(Difference(b, a, 0.0, "order"))
        phases.append(Phase(a, b, float(rng.uniform(0.1, 0.6)), 1.0))
        if i % 7 == 0:
            system += equal(ORIGIN, b, 0.4 * i, why="pinned")
    runs = []
    for _ in range(3):
        start = time.perf_counter()
        solve(variables, system, phases)
        runs.append((time.perf_counter() - start) * 1000)
    return statistics.median(runs)


def main() -> None:
    submit_to_frame_ms(NOD, 1)  # warm: imports, compiled kernels, the lexicon
    rows = [("one nod", submit_to_frame_ms(NOD), 16.7)]
    if CORPUS.is_file():
        rows.append(("AsapExamples bml1.xml (19 behaviours)", submit_to_frame_ms(CORPUS.read_text()), 50.0))
        rows.append(("  the same through BMLRealizer", submit_to_frame_ms(CORPUS.read_text(), realizer=True), 50.0))
    rows.append(("200 behaviours in a chain", submit_to_frame_ms(many(200), 3), None))
    print(f"{'submit → first posed frame':<40} {'ms':>9} {'target':>8}")
    for label, ms, target in rows:
        print(f"{label:<40} {ms:9.1f} {f'≤ {target:g}' if target else '':>8}")
    print(f"{'solver alone (chain, every 7th pinned)':<40}")
    for syncs in (10, 100, 500, 2000):
        print(f"  {syncs:5d} syncs {solver_ms(syncs):27.1f}")
    if "--limits" in sys.argv:
        from embr_frontend_bml.parser import MAX_BEHAVIOURS, MAX_SPEECH_SYNCS

        print(f"{'at the limits: solve + compile':<40} {'s':>9} {'target':>8}")
        for label, text in (
            (f"{MAX_BEHAVIOURS:,} behaviours in a chain", many(MAX_BEHAVIOURS)),
            (f"a speech of {MAX_SPEECH_SYNCS:,} syncs", speech(MAX_SPEECH_SYNCS)),
        ):
            print(f"{label:<40} {solve_and_compile_s(text):9.1f} {'≤ 60':>8}")


if __name__ == "__main__":
    main()
