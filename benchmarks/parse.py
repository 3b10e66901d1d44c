"""EMBRScript parse throughput over the real corpus, in lines per second (target: 100,000).

Run: ``python benchmarks/parse.py [--corpus ../shared/corpus/embr/scripts]``
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from embr_frontend_embrscript import format_script, parse


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument(
        "--corpus", type=Path, default=Path(__file__).resolve().parents[2] / "shared/corpus/embr/scripts"
    )
    args = parser.parse_args()
    texts = [p.read_text(encoding="utf-8") for p in sorted(args.corpus.rglob("*.embr"))]
    if not texts:
        raise SystemExit(f"no .embr files below {args.corpus}")
    lines = sum(t.count("\n") + 1 for t in texts)
    big = "\n".join(texts * 40)  # one long script, like a sign-language one
    runs = []
    for _ in range(7):
        start = time.perf_counter()
        for text in texts:
            parse(text)
        runs.append(time.perf_counter() - start)
    corpus_rate = lines / statistics.median(runs)
    start = time.perf_counter()
    script = parse(big)
    big_rate = (big.count("\n") + 1) / (time.perf_counter() - start)
    start = time.perf_counter()
    formatted = format_script(script)
    format_rate = (formatted.count("\n") + 1) / (time.perf_counter() - start)
    print(
        f"corpus: {len(texts)} scripts, {lines} lines: {corpus_rate:,.0f} lines/s "
        f"({corpus_rate / 100_000:.2f}× the 100,000 lines/s target)"
    )
    print(
        f"one {big.count(chr(10)) + 1:,}-line script: {big_rate:,.0f} "
        f"lines/s; formatting it: {format_rate:,.0f} lines/s"
    )


if __name__ == "__main__":
    main()
