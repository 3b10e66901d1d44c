"""The fuzz harness: mutated inputs through every reader, in this process, each case within a time
and memory budget, and the properties checked.

Properties of every case: the reader returns, or raises one of the project's errors
(:class:`~embr_kernel.core.errors.EmbrError`); it takes at most :data:`TIME_BUDGET` seconds and its peak
allocation stays under :data:`MEMORY_BUDGET` plus :data:`MEMORY_PER_BYTE` times the input's size
(traced with ``tracemalloc`` on every ``memory_sample``-th case; during every case the process's
peak resident size may not rise by more than that — a bound that costs nothing, as tracing slows a
reader several times). For
the script readers, a script the engine rejects leaves it unchanged: a running engine's next 60
frames equal an untouched engine's (checked on a sample of the rejections).

    from fuzz.harness import run
    report = run("embrscript", cases=2000, seed=1)
    assert not report.findings, report.summary()
"""

from __future__ import annotations

import random
import resource
import signal
import time
import tracemalloc
from contextlib import contextmanager

import attrs

from .readers import READERS

TIME_BUDGET = 10.0  # seconds a case may take
MEMORY_BUDGET = 300 * 2**20  # bytes a case may allocate at its peak, besides …
MEMORY_PER_BYTE = 20  # … this many per byte of its input
FRAMES = 60  # frames of a rejected script's engine compared with an untouched one's


class OverTime(BaseException):
    """A case ran past its time budget (a BaseException: a reader's ``except Exception`` cannot hide it)."""


@attrs.define
class Finding:
    reader: str
    case: int
    kind: str  # "exception", "time", "memory", "engine changed"
    message: str
    input: object = attrs.field(repr=False)


@attrs.define
class Report:
    reader: str
    cases: int = 0
    accepted: int = 0
    refused: int = 0
    engine_checks: int = 0
    slowest: float = 0.0
    slowest_case: int = -1
    peak_bytes: int = 0  # the most a traced case allocated at its peak
    #: The most the process's peak resident size rose during one read (not while a case is made:
    #: the mutator's own copies are its business, and ru_maxrss only ever rises).
    peak_resident: int = 0
    seconds: float = 0.0
    findings: list[Finding] = attrs.field(factory=list)

    def summary(self) -> str:
        head = (
            f"{self.reader}: {self.cases} cases ({self.accepted} read, {self.refused} refused) in "
            f"{self.seconds:.1f} s; slowest {self.slowest * 1000:.0f} ms (case {self.slowest_case}); peak "
            f"{self.peak_bytes / 2**20:.1f} MB traced, resident +{self.peak_resident / 2**20:.0f} MB in a read; "
            f"{self.engine_checks} engine checks; "
            f"{len(self.findings)} findings"
        )
        kinds: dict[str, int] = {}
        for f in self.findings:
            key = f"{f.kind}: {f.message.splitlines()[0][:160]}"
            kinds[key] = kinds.get(key, 0) + 1
        return "\n".join([head] + [f"  {n}× {key}" for key, n in sorted(kinds.items(), key=lambda i: -i[1])])


def case_input(reader: str, seed: int, case: int):
    """The input of case ``case`` of a run with ``seed``: its own random stream, so it can be replayed alone."""
    chosen = READERS[reader]
    rng = random.Random(f"{reader}:{seed}:{case}")
    seeds = _seeds(reader)
    return chosen.mutate(rng.choice(seeds), rng)


_SEEDS: dict[str, list] = {}


def _seeds(reader: str) -> list:
    if reader not in _SEEDS:
        _SEEDS[reader] = READERS[reader].seeds()
    return _SEEDS[reader]


def run(
    reader: str, cases: int, seed: int = 1, engine_checks: int = 3, memory_sample: int = 1, first: int = 0
) -> Report:
    """Cases ``first`` … ``first + cases - 1`` through ``reader``; ``engine_checks``: how many rejected
    scripts are also checked to leave a running engine unchanged; ``memory_sample``: trace the
    allocations of every n-th case (0: none, the resident-size bound only)."""
    from embr_kernel.core.errors import EmbrError

    chosen, report = READERS[reader], Report(reader)
    engines = _Engines() if chosen.script and engine_checks else None
    _warm_up(chosen, _seeds(reader))
    began = time.perf_counter()
    for case in range(first, first + cases):
        data = case_input(reader, seed, case)
        size = len(data)
        measure_memory = memory_sample > 0 and case % memory_sample == 0
        before = _resident()
        if measure_memory:
            tracemalloc.start()
        start = time.perf_counter()
        refused = False
        try:
            with _budget(TIME_BUDGET):
                chosen.read(data)
            report.accepted += 1
        except EmbrError:
            report.refused += 1
            refused = True
        except OverTime:
            report.findings.append(Finding(reader, case, "time", f"over {TIME_BUDGET:g} s", data))
        except Exception as error:  # a finding: only the project's errors may come out
            report.findings.append(Finding(reader, case, "exception", f"{type(error).__name__}: {error}", data))
        elapsed = time.perf_counter() - start
        if measure_memory:
            _, peak = tracemalloc.get_traced_memory()
            tracemalloc.stop()
            report.peak_bytes = max(report.peak_bytes, peak)
            if peak > MEMORY_BUDGET + MEMORY_PER_BYTE * size:
                report.findings.append(Finding(reader, case, "memory", f"{peak / 2**20:.0f} MB for {size} bytes", data))
        after = _resident()
        if after - before > MEMORY_BUDGET + MEMORY_PER_BYTE * size:
            report.findings.append(
                Finding(
                    reader,
                    case,
                    "memory",
                    f"resident size grew {(after - before) / 2**20:.0f} MB for {size} bytes",
                    data,
                )
            )
        report.peak_resident = max(report.peak_resident, after - before)
        if elapsed > report.slowest:
            report.slowest, report.slowest_case = elapsed, case
        report.cases += 1
        if refused and engines is not None and report.engine_checks < engine_checks:
            report.engine_checks += 1
            problem = engines.rejected_changes_nothing(data)
            if problem:
                report.findings.append(Finding(reader, case, "engine changed", problem, data))
    report.seconds = time.perf_counter() - began
    return report


def _warm_up(chosen, seeds: list) -> None:
    """Read one seed before the timed cases: a reader's first use imports its front-end and loads
    its lexicon and character, which is not the work a case's input causes."""
    from embr_kernel.core.errors import EmbrError

    try:
        chosen.read(seeds[0])
    except EmbrError:
        pass


def _resident() -> int:
    """The process's peak resident size so far, in bytes (Linux counts it in KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


@contextmanager
def _budget(seconds: float):
    """Raise :class:`OverTime` in this (main) thread after ``seconds``; elsewhere, only measure."""

    def expire(signum, frame):
        raise OverTime()

    try:
        previous = signal.signal(signal.SIGALRM, expire)
    except (ValueError, AttributeError):  # not the main thread, or no SIGALRM: measured only
        yield
        return
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


class _Engines:
    """Two engines on the default character: one gets the rejected scripts, one is left alone."""

    def __init__(self):
        self.pair = None

    @staticmethod
    def _engine():
        from embr_kernel import Config, Kernel
        from embr_kernel.engine import Engine

        return Engine(Kernel(Config.load(use_working_directory=False, environ={})))

    def rejected_changes_nothing(self, data) -> str:
        """ "" if submitting ``data`` is refused and the next frames match an untouched engine's."""
        import numpy as np

        from embr_kernel.core.errors import EmbrError

        if self.pair is None:
            self.pair = (self._engine(), self._engine())
        touched, untouched = self.pair
        try:
            with _budget(TIME_BUDGET):
                touched.submit(data if isinstance(data, str) else data.decode("utf-8", "replace"), "fuzz")
        except EmbrError:
            pass
        except (Exception, OverTime) as error:
            self.pair = None
            return f"Engine.submit raised {type(error).__name__}: {error}"
        else:
            self.pair = None  # the engine accepted it (the reader alone refused it): a fresh pair next time
            return ""
        for _ in range(FRAMES):
            t = touched.time + 1 / 30
            a, b = touched.advance(t), untouched.advance(t)
            for name in a:
                if not np.array_equal(a[name].rotation, b[name].rotation):
                    self.pair = None
                    return f"a rejected script changed {name}'s pose at {t:.3f} s"
        return ""
