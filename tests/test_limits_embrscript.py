"""Bounded reading of EMBRScript (issue 18): every time within its range, numbers in the language's
own grammar, CR/LF/CRLF line ends, a cap on diagnostics with short excerpts, limits on nesting, line
length and size, a located warning for a redefined nucleus — each a located diagnostic, fast, in
memory linear in the input."""

from __future__ import annotations

import re
import resource
import time
import tracemalloc

import pytest

from embr_kernel.core import description as d
from embr_kernel.core.errors import ScriptError

embrscript = pytest.importorskip("embr_frontend_embrscript", reason="embr-frontend-embrscript is not installed")
limits = embrscript.parser
parse = embrscript.parse

SEQUENCE = """BEGIN K_POSE_SEQUENCE
  CHARACTER:Amber
  START:{start}
  FADE_IN:{fade_in}
  FADE_OUT:{fade_out}
  BEGIN K_POSE
    TIME_POINT:{time_point}
    HOLD:{hold}
    BEGIN MORPH_TARGET
      MORPH_KEY:smile
      MORPH_VALUE:{value}
      TIME_WARP:{warp}
    END
  END
END
"""
DEFAULTS = dict(start="+0", fade_in="0", fade_out="0", time_point="+500", hold="0", value="1", warp="EXP;3")
LINE = {"start": 3, "fade_in": 4, "fade_out": 5, "time_point": 7, "hold": 8, "value": 11, "warp": 12}


def script(**values: str) -> str:
    return SEQUENCE.format(**(DEFAULTS | values))


def diagnostics_of(text: str, **options) -> list[d.Diagnostic]:
    with pytest.raises(ScriptError) as raised:
        parse(text, "s.embr", **options)
    return raised.value.diagnostics


def only_error(text: str) -> d.Diagnostic:
    errors = [x for x in diagnostics_of(text) if x.severity == "error"]
    assert len(errors) == 1, errors
    return errors[0]


class Budget:
    """``with Budget(seconds, megabytes): ...`` asserts the block took less time and grew the
    process's peak memory (``ru_maxrss``) by less (tracemalloc would slow the parser's loops
    tenfold)."""

    def __init__(self, seconds: float, megabytes: float):
        self.seconds, self.megabytes = seconds, megabytes

    def __enter__(self):
        self.rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        self.start = time.perf_counter()
        return self

    def __exit__(self, *exc):
        elapsed = time.perf_counter() - self.start
        grown = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - self.rss) / 1024  # KiB on Linux
        if exc[0] is None:
            assert elapsed < self.seconds, f"took {elapsed:.1f} s"
            assert grown < self.megabytes, f"peak memory grew by {grown:.0f} MB"


# -- times ----------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "key, value, message",
    [
        ("time_point", "1e12", "TIME_POINT: at most 86400000 ms (24 h: MAX_TIME_MS), got '1e12'"),
        ("time_point", "1e308", "TIME_POINT: at most 86400000 ms"),
        ("time_point", "+86400001", "TIME_POINT: at most 86400000 ms"),
        ("time_point", "+1e400", "TIME_POINT: expected +N, N or SPEECH_ID:MARK±N (milliseconds, >= 0), got '+1e400'"),
        ("time_point", "++5", "TIME_POINT: expected +N, N or SPEECH_ID:MARK±N"),
        ("hold", "1e15", "HOLD: at most 86400000 ms (24 h: MAX_TIME_MS), got '1e15'"),
        ("hold", "nan", "HOLD: expected a number, got 'nan'"),
        ("start", "1000000000000", "START: at most 86400000 ms"),
        ("start", "+inf", "START: expected asap, +N, N or SPEECH_ID:MARK±N (milliseconds, >= 0), got '+inf'"),
        ("fade_in", "1e308", "FADE_IN: at most 86400000 ms"),
        ("fade_out", "-5", "FADE_OUT must be >= 0, got -5"),
        ("warp", "EXP;1e-9", "TIME_WARP: expected EXP;σ or TAN;σ with σ from 0.001 to 1000, got 'EXP;1e-9'"),
        ("warp", "TAN;1e6", "TIME_WARP: expected EXP;σ or TAN;σ with σ from 0.001 to 1000"),
        ("warp", "EXP;nan", "TIME_WARP: expected EXP;σ or TAN;σ"),
    ],
)
def test_far_future_and_non_finite_times_are_located_errors(key, value, message):
    error = only_error(script(**{key: value}))
    assert message in error.message
    assert (error.location.source, error.location.line) == ("s.embr", LINE[key])
    assert error.location.column == SEQUENCE.splitlines()[LINE[key] - 1].index(":") + 2  # the value


def test_times_up_to_the_horizon_are_read():
    read = parse(
        script(start="86400000", time_point="+86400000", hold="86400000", fade_in="86400000", warp="TAN;1000"), "s.embr"
    ).sequences[0]
    assert read.start == d.Start("absolute", 86_400_000.0) and read.fade_in == 86_400_000.0
    assert read.elements[0].time_point == d.TimePoint(86_400_000.0, True) and read.elements[0].hold == 86_400_000.0


# -- numbers --------------------------------------------------------------------------------------


@pytest.mark.parametrize("value", ["1_0", "١٢", "１", "nan", "inf", "-infinity", "0x10", "1e400", "1,5", "5e", ""])
def test_numbers_follow_the_languages_grammar_not_pythons(value):
    error = only_error(script(value=value))
    assert error.message == f"MORPH_VALUE: expected a number, got '{value}'"
    assert (error.location.line, error.location.column) == (11, 19)


def test_a_number_has_a_digit_cap():
    error = only_error(script(value="1" * 5000))
    assert error.message == "MORPH_VALUE: a number has at most 64 characters (MAX_NUMBER_CHARS), got 5,000"
    assert len(str(error)) < 600  # neither the message nor the excerpt holds the 5,000 digits


@pytest.mark.parametrize("value, read", [("1.", 1.0), (".5", 0.5), ("+2", 2.0), ("-0.25e-2", -0.0025), ("3E2", 300.0)])
def test_the_languages_numbers_are_read(value, read):
    constraint = parse(script(value=value), "s.embr").sequences[0].elements[0].constraints[0]
    assert constraint.value == read


@pytest.mark.parametrize("value", ["1_0", "٣", "2147483648", "1" * 100, "1.0"])
def test_nucleus_ids_are_whole_numbers_within_an_int(value):
    error = only_error(f"BEGIN NUCLEUS\n  NUCLEUS_ID:{value}\nEND\n")
    assert error.message.startswith("NUCLEUS_ID: expected a whole number from -2147483648 to 2147483647")
    assert (error.location.line, error.location.column) == (2, 14)


# -- line ends ------------------------------------------------------------------------------------


@pytest.mark.parametrize("end", ["\n", "\r\n", "\r"])
def test_cr_lf_and_crlf_all_end_lines(end):
    text = ("# a comment first: it must not swallow the script\n" + script()).replace("\n", end)
    assert parse(text, "s.embr") == parse(script(), "s.embr")
    error = only_error(text.replace("MORPH_VALUE:1", "MORPH_VALUE:x"))
    assert (error.location.line, error.location.column) == (12, 19)
    assert embrscript.EmbrScript().claims(text)


def test_line_ends_split_between_chunks_are_one_line_end():
    text = ("# comment\r\n" + script().replace("\n", "\r\n", 5)).replace("\n", "\r", 3)
    parser = embrscript.IncrementalParser("s.embr")
    events = [e for ch in text for e in parser.feed(ch)] + parser.finish()
    assert [type(e) for e in events] == [embrscript.Accepted]
    assert events[0].item == parse(text, "s.embr").items[0] == parse(script(), "s.embr").items[0]
    assert parser.line == text.count("\n") + text.count("\r") - text.count("\r\n")


# -- error caps and excerpts ----------------------------------------------------------------------


def test_16000_bad_tokens_on_one_200_kb_line_cost_linear_memory():
    text = "BEGIN K_POSE_SEQUENCE\n  CHARACTER:Amber\n" + "WIGGLE:1 " * 16_000 + "\nEND\n"
    assert 140_000 < len(text) < 200_000
    with Budget(10, 100):
        with pytest.raises(ScriptError) as raised:
            parse(text, "s.embr")
        shown = str(raised.value)
    diagnostics = raised.value.diagnostics
    assert len(diagnostics) == d.MAX_ERRORS + 1
    assert str(diagnostics[0]).startswith("s.embr:3:1: error: unknown keyword 'WIGGLE' in K_POSE_SEQUENCE")
    assert diagnostics[-1].message.startswith(
        "15,900 more errors and warnings, the first of them here, are not shown (at most 100 per file"
    )
    assert diagnostics[-1].location == d.Location("s.embr", 3, 901)
    assert len(shown) < 101 * 400  # each excerpt is at most EXCERPT_CHARS of the line


def test_an_excerpt_is_at_most_200_characters_around_its_column():
    line = "WIGGLE:1 " * 500 + "MORPH_VALUE:x " + "WIGGLE:1 " * 500
    column = line.index("MORPH_VALUE") + 1
    shown = str(d.Diagnostic("error", d.Location("s.embr", 4, column), "a message", line))
    _, excerpt, caret = shown.split("\n")
    assert len(excerpt) <= 4 + 2 + d.EXCERPT_CHARS and excerpt.startswith("    …") and excerpt.endswith("…")
    assert excerpt[caret.index("^") :].startswith("MORPH_VALUE:x")
    short = str(d.Diagnostic("error", d.Location("s.embr", 1, 3), "m", "\tHOLD:-1"))
    assert short.split("\n")[1:] == ["     HOLD:-1", "      ^"]  # short lines unchanged


def test_max_errors_caps_the_diagnostics_and_hidden_errors_still_reject():
    text = "WIGGLE\n" * 10
    diagnostics = diagnostics_of(text, max_errors=3)
    assert [x.location.line for x in diagnostics] == [1, 2, 3, 4]
    assert diagnostics[-1].message.startswith("7 more errors and warnings") and diagnostics[-1].severity == "error"
    twice = "BEGIN K_POSE_SEQUENCE\n  CHARACTER:Amber\n" + "  START:0\n" * 6 + "  BEGIN K_POSE\n  END\nEND\n"
    warned = parse(twice, "s.embr", max_errors=2)
    assert len(warned.warnings) == 3 and warned.warnings[-1].severity == "warning"
    assert warned.warnings[-1].message.startswith("4 more errors and warnings")
    hidden = twice.replace("  BEGIN K_POSE\n", "  HOLD:1\n  BEGIN K_POSE\n")  # the error comes after the warnings
    assert diagnostics_of(hidden, max_errors=2)[-1].severity == "error"


def test_embr_check_takes_max_errors(tmp_path, embr):
    path = tmp_path / "bad.embr"
    path.write_text("WIGGLE\n" * 30)
    result = embr("check", "--max-errors", "5", str(path))
    assert result.returncode == 1
    lines = [x for x in result.stderr.splitlines() if ": error: " in x]
    assert len(lines) == 6 and lines[0].startswith(f"{path}:1:1: error: unknown keyword 'WIGGLE'")
    assert lines[-1].startswith(f"{path}:6:1: error: 25 more errors and warnings, the first of them here")


# -- structural limits ----------------------------------------------------------------------------


def test_100000_begins_on_one_line_are_a_clear_error():
    with Budget(10, 100):
        diagnostics = diagnostics_of("BEGIN X " * 100_000 + "\n")
    assert len(diagnostics) <= d.MAX_ERRORS + 1
    shown = [str(x).split("\n")[0] for x in diagnostics]
    assert shown[:2] == [
        "s.embr:1:1: error: BEGIN X is never closed (expected END)",
        "s.embr:1:7: error: unknown element 'X' (expected BEGIN K_POSE_SEQUENCE, BEGIN NUCLEUS, BEGIN SPEECH)",
    ]
    assert any("BEGIN X nests deeper than 16 levels (MAX_DEPTH" in x.message for x in diagnostics)


def test_nesting_deeper_than_max_depth_is_located_and_skipped():
    text = "BEGIN K_POSE_SEQUENCE\n" * (limits.MAX_DEPTH + 4) + "  WIGGLE\n" + "END\n" * (limits.MAX_DEPTH + 4)
    diagnostics = diagnostics_of(text + script())
    deep = [x for x in diagnostics if "nests deeper" in x.message]
    assert [str(x.location) for x in deep] == [f"s.embr:{limits.MAX_DEPTH + 1}:7"]
    assert not any("WIGGLE" in x.message for x in diagnostics)  # what it holds is skipped
    parser = embrscript.IncrementalParser("s.embr")
    events = parser.feed(text + script()) + parser.finish()
    assert [type(e) for e in events][-1] is embrscript.Accepted  # the script after it is read again


def test_a_line_longer_than_the_limit_is_located_whole_or_in_chunks():
    long = "# " + "x" * limits.MAX_LINE_CHARS
    error = only_error(script() + long + "\n" + script())
    assert str(error.location) == f"s.embr:16:{limits.MAX_LINE_CHARS + 1}"
    assert "line longer than 1,000,000 characters (MAX_LINE_CHARS)" in error.message
    parser = embrscript.IncrementalParser("net")
    events = parser.feed(script() + long[:600_000]) + parser.feed(long[600_000:]) + parser.feed("\r\n" + script())
    events += parser.finish()
    assert [type(e) for e in events] == [embrscript.Accepted, embrscript.Rejected, embrscript.Accepted]
    assert str(events[1].diagnostics[0].location) == f"net:16:{limits.MAX_LINE_CHARS + 1}"
    assert parser.line == 31


def test_a_submission_larger_than_the_limit_is_one_located_error():
    text = script() + "#" * (limits.MAX_SCRIPT_CHARS - len(script()) + 1)
    with Budget(10, 200):
        error = only_error(text)
    assert str(error.location) == f"s.embr:16:{limits.MAX_SCRIPT_CHARS - len(script()) + 1}"
    assert (
        error.message == "the script holds 67,108,865 characters; one submission may hold at most 67,108,864 "
        "(MAX_SCRIPT_CHARS)"
    )


def test_an_incremental_element_larger_than_the_limit_is_rejected_and_skipped(monkeypatch):
    monkeypatch.setattr(limits, "MAX_SCRIPT_CHARS", 1000)
    padded = script().replace("  BEGIN K_POSE\n", "  # padding\n" * 100 + "  BEGIN K_POSE\n")
    parser = embrscript.IncrementalParser("net")
    events = parser.feed(padded + script()) + parser.finish()
    assert [type(e) for e in events] == [embrscript.Rejected, embrscript.Accepted]
    (error,) = events[0].diagnostics
    assert re.fullmatch(
        r"net:\d+:1: error: BEGIN K_POSE_SEQUENCE at line 1 holds more than 1,000 characters "
        r"\(MAX_SCRIPT_CHARS\); it is rejected",
        str(error),
    )


# -- ids ------------------------------------------------------------------------------------------


def test_speech_text_is_bounded_per_speech_and_per_script():
    # planning costs about 0.1 ms a character: 100,000 took 10 s and more
    speech = embrscript.speech

    def said(n: int, text: str) -> str:
        return f"BEGIN SPEECH\n  SPEECH_ID:s{n} CHARACTER:Amber VOICE:en-us\n  TEXT:{text}\nEND\n"

    error = only_error(said(0, "a" * (speech.MAX_TEXT_CHARS + 1)))
    assert (str(error.location), error.message) == (
        "s.embr:3:8",  # the text after TEXT:
        f"TEXT: {speech.MAX_TEXT_CHARS + 1:,} characters, more than the {speech.MAX_TEXT_CHARS:,} one SPEECH says",
    )
    words = "w " * (speech.MAX_TEXT_CHARS // 2 - 10)
    error = only_error("".join(said(n, words) for n in range(3)))
    assert str(error.location) == "s.embr:11:8" and error.message == (
        f"TEXT: the script's SPEECHes say more than the {speech.MAX_SCRIPT_CHARS:,} characters of one script"
    )
    assert len(parse("".join(said(n, words) for n in range(2)), "s.embr").items) == 2


def test_a_redefined_nucleus_is_a_located_warning_and_replaces_it_for_what_follows():
    text = (
        "BEGIN NUCLEUS\n  NUCLEUS_ID:3\n  POWER:1\nEND\nBEGIN NUCLEUS\n  NUCLEUS_ID:3\n  POWER:-1\nEND\n"
        "TIME_RESET\nBEGIN NUCLEUS\n  NUCLEUS_ID:3\nEND\n"
    )
    read = parse(text, "s.embr")
    (warning,) = read.warnings
    assert str(warning).startswith(
        "s.embr:6:14: warning: NUCLEUS_ID:3 is already defined (at s.embr:1:1); "
        "this definition replaces it for what follows"
    )
    assert [item.power for item in read.items if isinstance(item, d.Nucleus)] == [1.0, -1.0, 0.0]


# -- memory ---------------------------------------------------------------------------------------


def test_memory_for_reading_is_linear_in_the_input():
    peaks = []
    for copies in (40, 160):
        text = script() * copies * 10
        tracemalloc.start()
        parse(text, "s.embr")
        peaks.append(tracemalloc.get_traced_memory()[1] / len(text))
        tracemalloc.stop()
    assert max(peaks) < 20  # bytes held per character of input
    assert peaks[1] < 1.5 * peaks[0]
