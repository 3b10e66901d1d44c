"""``python -m fuzz [--reader NAME ...] [--cases N] [--first K] [--seed S] [--memory-sample M] [--out DIR]``:
a fuzz run over the readers (default: all), one summary per reader; each finding's input is written
to DIR (default ``fuzz-findings``) as ``READER-CASE.txt``, to be replayed with
``fuzz.harness.case_input``. Exit 1 if anything was found. A long run: ``--cases 100000
--memory-sample 100`` (every case bounded by the resident size, every 100th traced); cases are
numbered, so ``--first`` splits a run over several processes."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .harness import run
from .readers import READERS


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m fuzz", description=__doc__.splitlines()[0])
    parser.add_argument("--reader", action="append", choices=sorted(READERS), help="a reader (repeat; default all)")
    parser.add_argument("--cases", type=int, default=2000, help="cases per reader (default 2000)")
    parser.add_argument("--first", type=int, default=0, help="the first case's number (default 0)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument(
        "--memory-sample",
        type=int,
        default=1,
        help="trace the allocations of every M-th case (default 1: all; 0: none)",
    )
    parser.add_argument("--engine-checks", type=int, default=20, help="rejected scripts checked on an engine")
    parser.add_argument("--out", type=Path, default=Path("fuzz-findings"))
    args = parser.parse_args(argv)
    found = 0
    for name in args.reader or sorted(READERS):
        report = run(name, args.cases, args.seed, args.engine_checks, args.memory_sample, args.first)
        print(report.summary(), flush=True)
        for finding in report.findings:
            args.out.mkdir(parents=True, exist_ok=True)
            data = finding.input if isinstance(finding.input, str) else finding.input.decode("latin-1")
            (args.out / f"{name}-{finding.case}.txt").write_text(data, encoding="utf-8", errors="replace")
        found += len(report.findings)
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
