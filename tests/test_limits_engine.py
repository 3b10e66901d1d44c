"""Issue 18, the engine under misuse: the bake horizon (``[engine] max_bake_seconds``), argument
checks on every public method, subscribers that raise, the pending heap, threads, and memory over
submit/stop cycles. Each case finishes within seconds and bounded memory."""

from __future__ import annotations

import gc
import math
import sys
import threading
import time
import tracemalloc

import numpy as np
import pytest

from embr_kernel import Config, Kernel
from embr_kernel.cli import main
from embr_kernel.core import description as d
from embr_kernel.core.errors import EmbrError, ScriptError, UnknownNameError, UsageError
from embr_kernel.engine import Engine, EventLog
from embr_kernel.engine.baking import MAX_BAKE_KEY

pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")
pytest.importorskip("embr_frontend_embrscript", reason="embr-frontend-embrscript is not installed")

HORIZON = 10.0  # seconds: the kernel's max_bake_seconds here, so that far is not far to read
BUDGET_S = 10.0  # each input class finishes within this
BUDGET_BYTES = 50 * 2**20


def script(time_point: str = "+500", hold: int = 0, start: str = "0", extra: str = "") -> str:
    """One sequence of one key pose on line ``4 + extra lines``, column 1."""
    return (
        f"BEGIN K_POSE_SEQUENCE\nCHARACTER:Amber\nSTART:{start}\n{extra}BEGIN K_POSE\nTIME_POINT:{time_point}\n"
        f"HOLD:{hold}\nBEGIN MORPH_TARGET\nMORPH_KEY:ExpSmileOpen\nMORPH_VALUE:0.5\nEND\nEND\nEND\n"
    )


@pytest.fixture(scope="module")
def kernel() -> Kernel:
    config = Config.load(use_working_directory=False, environ={}, overrides=[(MAX_BAKE_KEY, HORIZON, "test")])
    kernel = Kernel(config)
    Engine(kernel)  # loads the character once, outside the timed cases
    return kernel


@pytest.fixture
def engine(kernel) -> Engine:
    return Engine(kernel)


class Bounded:
    """A block that must finish within BUDGET_S and allocate at most ``limit`` bytes at its peak
    (None: not traced, as tracing slows frames several times)."""

    def __init__(self, limit: int | None = BUDGET_BYTES):
        self.limit = limit

    def __enter__(self):
        if self.limit is not None:
            tracemalloc.start()
        self.start = time.perf_counter()
        return self

    def __exit__(self, *_):
        self.seconds = time.perf_counter() - self.start
        assert self.seconds < BUDGET_S, f"took {self.seconds:.1f} s"
        if self.limit is not None:
            self.peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
            assert self.peak < self.limit, f"peaked at {self.peak / 2**20:.0f} MB"


# -- the time horizon -------------------------------------------------------------------------------

FAR = [  # (script, the line of what lies furthest, what the error says it is)
    (script("+20000"), 4, "this key pose is reached 20 s"),
    (script(hold=20000), 4, "this key pose is held until 20.5 s"),
    (script(start="20000"), 1, "this sequence starts 20 s"),
    (script(extra="FADE_OUT:20000\n"), 1, "this sequence ends 20.5 s"),
]


@pytest.mark.parametrize("text, line, what", FAR, ids=["time-point", "hold", "start", "fade-out"])
def test_a_bake_without_a_duration_past_the_horizon_is_refused_before_any_frame(engine, text, line, what):
    log = EventLog()
    engine.subscribe(log)
    engine.submit(text, "far.embr")
    with Bounded(), pytest.raises(ScriptError) as refused:
        engine.bake(fps=30)
    (diagnostic,) = refused.value.diagnostics
    assert str(diagnostic.location) == f"far.embr:{line}:1"
    assert what in diagnostic.message and "max_bake_seconds = 10 (test)" in diagnostic.message
    assert "--duration" in diagnostic.message
    assert engine.time == 0.0 and not [e for e in log.events if e.kind != "warning"]  # not one frame
    assert len(engine.scheduled()) == 3  # a far-future sequence is its start, its key and its end
    with Bounded(None):  # a duration always bounds the work
        track = engine.bake(1.0, 30)["Amber"]
    assert track.frames == 31


def test_a_far_marker_is_named_and_a_subscriber_cannot_stretch_a_bake_past_the_horizon(engine):
    late = engine.mark(30.0, ("late",), location="wait.bml:3:7")
    with Bounded(), pytest.raises(ScriptError, match=r"wait\.bml:3:7: error: this marker is due 30 s"):
        engine.bake(fps=30)
    engine.unmark([late])
    engine.submit(script("+200"), "near.embr")
    engine.subscribe(
        lambda e: (
            engine.mark(engine.time + 60.0, ("again",), location="later.bml:9:2") if e.kind == "sequence-end" else None
        )
    )
    with Bounded(), pytest.raises(ScriptError, match=r"later\.bml:9:2: error: this marker is due 6\d\.\d+ s"):
        engine.bake(fps=30)
    assert engine.time < 1.0  # refused on the frame it was scheduled


def test_the_command_line_refuses_a_far_script_with_the_default_horizon_and_bakes_a_duration(
    tmp_path, monkeypatch, capsys
):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "far.embr").write_text(script("+10000000"))  # 10,000 s: past the default 3,600 s
    with Bounded(500 * 2**20), pytest.raises(SystemExit) as exited:  # a command's whole budget (issue 18)
        main(["bake", "far.embr", "-o", "far.npz"])
    assert exited.value.code == 1
    err = capsys.readouterr().err
    assert "far.embr:4:1: error: this key pose is reached 10000 s" in err
    assert "max_bake_seconds = 3600 (default)" in err and "--duration" in err
    assert not (tmp_path / "far.npz").exists()
    with Bounded(None), pytest.raises(SystemExit) as exited:
        main(["bake", "far.embr", "-o", "far.npz", "--duration", "1"])
    assert exited.value.code == 0 and (tmp_path / "far.npz").is_file()


def test_a_live_engine_holds_a_far_sequence_as_three_pending_items(engine):
    with Bounded() as bounded:
        engine.submit(script("+5000000", hold=10**7, extra="FADE_IN:1000000\n"), "far.embr")
        for _ in range(30):
            engine.step(1 / 30)
    assert [e.kind for e in engine.scheduled()] == ["key", "sequence-end"]  # started, nothing made ahead
    assert bounded.peak < 5 * 2**20


@pytest.mark.parametrize("time_point, hold", [(math.inf, 0.0), (500.0, math.inf), (math.nan, 0.0)])
def test_a_description_with_times_past_any_float_is_a_located_error(engine, time_point, hold):
    """What a front-end's reader would refuse, from a front-end that does not: the factory refuses it too."""
    key = d.KeyPose(
        d.TimePoint(time_point, relative=True),
        (d.MorphTarget("ExpSmileOpen", 0.5),),
        hold=hold,
        location=d.Location("inf.embr", 5, 1),
    )
    description = d.Script((d.Sequence("Amber", elements=(key,), location=d.Location("inf.embr", 2, 1)),), "inf.embr")
    with Bounded(), pytest.raises(ScriptError, match=r"inf\.embr:2:1: error: this sequence's times add up past"):
        engine.submit_description(description)
    assert engine.sequences() == 0 and [e.kind for e in engine.scheduled() if e.kind != "warning"] == []


# -- arguments --------------------------------------------------------------------------------------

TEXT = script()
MISUSE = [  # (call, error, what the message says)
    (lambda e: e.advance(math.nan), UsageError, "t must be a finite number"),
    (lambda e: e.advance(math.inf), UsageError, "t must be a finite number"),
    (lambda e: e.advance(10**400), UsageError, "t must be a finite number"),
    (lambda e: e.advance("1"), UsageError, "t must be a number, got '1'"),
    (lambda e: e.advance(None), UsageError, "t must be a number"),
    (lambda e: e.advance(0.0), UsageError, "time runs forward"),
    (lambda e: e.step(-1.0), UsageError, "dt must be at least 0"),
    (lambda e: e.stop([0], fade=-1), UsageError, "fade must be at least 0"),
    (lambda e: e.stop([0], fade=math.inf), UsageError, "fade must be a finite number"),
    (lambda e: e.stop(0), UsageError, "sequences must be a sequence of integers"),
    (lambda e: e.stop(["0"]), UsageError, "sequences must hold integers"),
    (lambda e: e.stop([7]), UsageError, "unknown sequence 7"),
    (lambda e: e.mark(1, "abc"), UsageError, "feedback_ids must be a sequence of strings"),
    (lambda e: e.mark(1, ("a", 2)), UsageError, "each of feedback_ids must be a string"),
    (lambda e: e.mark(math.nan, ("a",)), UsageError, "at must be a finite number"),
    (lambda e: e.mark(1, ("a",), location=None), UsageError, "location must be a string"),
    (lambda e: e.mark(1, ("a",), instance="Nobody"), UnknownNameError, "unknown character 'Nobody'"),
    (lambda e: e.unmark([0]), UsageError, "0 is not a marker's handle"),
    (lambda e: e.unmark("a"), UsageError, "handles must be a sequence of integers"),
    (lambda e: e.enable_behaviour("idle", "no"), UsageError, "enabled must be True or False, got 'no'"),
    (lambda e: e.enable_behaviour(None), UsageError, "behaviour name must be a string"),
    (lambda e: e.enable_behaviour("dancing"), UnknownNameError, "unknown behaviour 'dancing'"),
    (lambda e: e.set_parameter("idleIntensity", math.nan), UsageError, "value must be a finite number"),
    (lambda e: e.set_parameter("idleIntensity", 0.5, instance=3), UsageError, "instance name must be a string"),
    (lambda e: e.set_parameter("noSuchThing", 0.5), UnknownNameError, "unknown autonomous parameter"),
    (lambda e: e.trigger(None), UsageError, "event must be a string"),
    (lambda e: e.submit(TEXT, None), UsageError, "source (the script's name in locations) must be a string"),
    (lambda e: e.submit(None), UsageError, "text must be a string"),
    (lambda e: e.submit(TEXT.encode()), UsageError, "decode the file's bytes first"),
    (lambda e: e.submit(TEXT, "x.embr", 3), UsageError, "frontend must be a string"),
    (lambda e: e.submit(TEXT, "x.embr", "klingon"), UnknownNameError, "unknown frontend 'klingon'"),
    (lambda e: e.submit_description(TEXT), UsageError, "expected a motion description"),
    (lambda e: e.plan(None), UsageError, "expected a motion description"),
    (lambda e: e.bake(math.nan), UsageError, "duration must be a finite number"),
    (lambda e: e.bake(-1.0), UsageError, "duration must be from 0 to 86400"),
    (lambda e: e.bake(1e9), UsageError, "duration must be from 0 to 86400"),
    (lambda e: e.bake(1.0, 0), UsageError, "fps must be positive"),
    (lambda e: e.bake(1.0, math.nan), UsageError, "fps must be a finite number"),
    (lambda e: e.bake(1.0, 30, log=5), UsageError, "log must be an EventLog"),
    (lambda e: e.subscribe(5), UsageError, "a subscriber must be callable"),
    (lambda e: e.instance(None), UsageError, "instance name must be a string"),
    (lambda e: e.behaviours(3), UsageError, "instance name must be a string"),
    (lambda e: e.pose(3), UsageError, "instance name must be a string"),
]


def state(engine: Engine) -> tuple:
    """What a call could change, comparable."""
    scheduler = engine.instance("Amber").scheduler
    poses = [
        p.rotation.tobytes() + p.morph.tobytes() + p.autonomous.tobytes()
        for p in (scheduler.held, scheduler.scripted, scheduler.shown)
    ]
    return (
        engine.time,
        engine.offset,
        engine.sequences(),
        engine.scheduled(),
        engine.behaviours(),
        engine.busy_until(),
        len(engine._subscribers),
        len(scheduler.segments),
        list(scheduler.events),
        poses,
    )


@pytest.fixture(scope="module")
def busy(kernel) -> Engine:
    """An engine with a sequence running, one to come and a marker set (the misuse cases share it:
    none may change it)."""
    engine = Engine(kernel)
    engine.submit(script("+800"), "a.embr")
    engine.submit(script("+500", start="+1000"), "b.embr")
    engine.mark(1.5, ("m",))
    engine.advance(0.1)
    return engine


@pytest.mark.parametrize("call, error, message", MISUSE, ids=[m[2][:40] for m in MISUSE])
def test_every_public_method_refuses_bad_arguments_and_changes_nothing(busy, call, error, message):
    before = state(busy)
    with Bounded(), pytest.raises(error) as raised:
        call(busy)
    assert message in str(raised.value) and isinstance(raised.value, EmbrError)
    assert state(busy) == before


@pytest.mark.parametrize(
    "arguments, message",
    [
        ({"seed": -1}, "seed must be an integer ≥ 0"),
        ({"seed": "1"}, "seed must be an integer"),
        ({"seed": True}, "seed must be an integer"),
        ({"scene": "Amber"}, "scene must be a sequence of InstanceSpec"),
        ({"scene": [1]}, "scene must hold InstanceSpec"),
        ({"characters": {"x": 1}}, "characters must map names"),
    ],
)
def test_an_engine_refuses_bad_construction(kernel, arguments, message):
    with pytest.raises(UsageError, match=message):
        Engine(kernel, **arguments)
    with pytest.raises(UsageError, match="kernel must be an embr_kernel.Kernel"):
        Engine("kernel")


def test_a_usage_error_is_also_a_type_and_a_value_error(busy):
    with pytest.raises(TypeError):
        busy.advance("soon")
    with pytest.raises(ValueError):
        busy.advance(math.nan)


# -- subscribers ------------------------------------------------------------------------------------


def test_a_raising_subscriber_never_leaves_a_submit_half_applied(engine):
    engine.submit(script("+800"), "first.embr")
    engine.step(0.1)
    heard = []

    def broken(event):
        if event.kind == "cancelled":
            raise RuntimeError("subscriber bug")

    engine.subscribe(broken)
    engine.subscribe(heard.append)
    with pytest.warns(UserWarning, match=r"feedback subscriber .* failed on a 'cancelled' event: RuntimeError"):
        engine.submit("TIME_RESET\n" + script("+300"), "reset.embr")  # the reset cancels the first
    assert engine.offset == engine.time and engine.sequences() == 2  # the reset and the new sequence: whole
    assert [e.sequence for e in engine.scheduled() if e.kind == "sequence-end"] == [1]
    assert [e.kind for e in heard] == ["cancelled"]  # the others still heard it
    with pytest.warns(UserWarning):
        engine.subscribe(lambda event: 1 / 0)
        engine.bake(fps=30)  # a subscriber failing on every event: the bake goes on
    assert [e.kind for e in heard].count("sequence-end") == 1


# -- the pending heap -------------------------------------------------------------------------------


def test_events_at_one_time_come_in_time_then_handle_order(engine):
    heard = EventLog()
    engine.subscribe(heard)
    engine.submit(script("+500", start="1000") + script("+500", start="1000"), "two.embr")
    marks = [engine.mark(1.0, (f"m{i}",)) for i in range(3)]  # set after the sequences, due with their starts
    engine.unmark([marks[1]])
    engine.bake(fps=20)
    at_one = [(e.kind, e.sequence, e.feedback_ids) for e in heard.events if e.scheduled == 1.0]
    assert at_one == [
        ("mark", None, ("m0",)),
        ("mark", None, ("m2",)),
        ("sequence-start", 0, ()),
        ("sequence-start", 1, ()),
    ]
    order = [(e.scheduled, e.sequence) for e in heard.events if e.kind in ("sequence-start", "key", "sequence-end")]
    assert order == sorted(order)


def test_ten_thousand_pending_items_are_set_and_delivered_quickly(engine):
    rng = np.random.default_rng(0)
    times = rng.choice([0.05, 0.1, 0.15], 10_000)
    with Bounded(None):  # sorting on every mark, as before the heap, took minutes
        handles = [engine.mark(float(t), ("x",)) for t in times]
        engine.unmark(handles[::2])
        delivered = EventLog()
        engine.subscribe(delivered)
        engine.advance(0.2)
    marks = [(e.scheduled, e.feedback_ids) for e in delivered.events if e.kind == "mark"]
    assert len(marks) == 5_000 and [m[0] for m in marks] == sorted(times[1::2])


# -- threads and memory -----------------------------------------------------------------------------


def test_four_threads_submit_step_and_read_at_once(engine):
    problems: list[BaseException] = []
    done = threading.Event()

    def guarded(work):
        def run():
            try:
                work()
            except BaseException as error:  # noqa: BLE001 - any failure fails the test
                problems.append(error)

        return threading.Thread(target=run)

    def submitter():
        for _ in range(40):
            engine.submit(script("+300"), "thread.embr")

    def stepper():
        while not done.is_set():
            engine.step(1 / 60)

    def reader():
        while not done.is_set():
            engine.scheduled(), engine.busy_until(), engine.pose("Amber"), engine.behaviours()
            engine.unmark([engine.mark(engine.time + 0.05, ("r",))])

    submitters = [guarded(submitter) for _ in range(2)]
    others = [guarded(stepper), guarded(reader)]
    with Bounded():
        for thread in submitters + others:
            thread.start()
        for thread in submitters:
            thread.join()
        done.set()
        for thread in others:
            thread.join()
    assert not problems and engine.sequences() == 80
    assert np.isfinite(engine.pose().rotation).all()


def test_ten_thousand_submit_stop_cycles_leave_memory_flat(engine):
    description = engine._frontend(TEXT, "cycle.embr", None).parse(TEXT, "cycle.embr")

    def cycles(count: int) -> None:
        for _ in range(count):
            engine.submit_description(description)
            engine.stop([engine.sequences() - 1])

    start = time.perf_counter()
    cycles(500)  # warm: caches filled
    gc.collect()
    blocks, objects = sys.getallocatedblocks(), len(gc.get_objects())
    cycles(9_300)
    tracemalloc.start()  # traced only at the end: tracing slows each cycle several times
    cycles(200)
    gc.collect()
    retained = tracemalloc.get_traced_memory()[0]
    tracemalloc.stop()
    seconds = time.perf_counter() - start
    assert engine.sequences() == 10_000 and [e for e in engine.scheduled() if e.kind != "warning"] == []
    assert len(gc.get_objects()) - objects < 100  # one object kept per cycle would be 9,500
    assert sys.getallocatedblocks() - blocks < 2_000
    assert retained < 10_000, f"{retained} bytes kept by 200 cycles"
    assert seconds < 20.0, f"took {seconds:.1f} s"
