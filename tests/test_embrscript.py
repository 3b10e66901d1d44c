"""EMBRScript: the real corpus, exact error locations, warnings, round trips, incremental reading."""

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from embr_kernel.core import description as d
from embr_kernel.core.errors import ScriptError

from .conftest import run_embr

embrscript = pytest.importorskip("embr_frontend_embrscript", reason="embr-frontend-embrscript is not installed")
parse, format_script = embrscript.parse, embrscript.format_script


def corpus_scripts(shared):
    files = sorted((shared / "corpus/embr/scripts").rglob("*.embr"))
    assert len(files) == 36
    return files


def test_every_corpus_script_parses_and_round_trips(shared):
    for path in corpus_scripts(shared):
        script = parse(path.read_text(encoding="utf-8"), str(path))
        assert script.sequences, path
        assert parse(format_script(script), "formatted") == script, path


def test_embr_check_on_the_corpus_exits_0(shared):
    result = run_embr("check", str(shared / "corpus/embr/scripts"))
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip().splitlines()[-1].startswith("36 files, 76 sequences, 253 key poses")
    assert "; 0 errors, " in result.stdout


def test_check_json_and_strict(shared):
    path = shared / "corpus/embr/scripts/Amber/leno-1.embr"
    result = run_embr("check", "--json", str(path))
    report = json.loads(result.stdout)
    assert result.returncode == 0 and report["errors"] == 0 and report["warnings"] > 0
    assert {x["severity"] for x in report["files"][0]["diagnostics"]} == {"warning"}
    assert run_embr("check", "--strict", str(path)).returncode == 1


def test_check_against_a_character_names_the_closest(tmp_path):
    pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")
    (tmp_path / "bad.embr").write_text(
        SEQUENCE.format(
            body="""  BEGIN K_POSE
   TIME_POINT:500
   BEGIN POSITION_CONSTRAINT
    BODY_GROUP:rarmm
    JOINT:rhand
    TARGET:0;0;0
   END
   BEGIN MORPH_TARGET
    MORPH_KEY:ExpSmile
    MORPH_VALUE:1
   END
  END"""
        )
    )
    result = run_embr("check", "--character", "Amber", str(tmp_path / "bad.embr"))
    assert result.returncode == 1
    assert "bad.embr:6:4: error: unknown body group 'rarmm' (did you mean 'rarm'?)" in result.stderr
    assert "bad.embr:11:4: error: unknown morph 'ExpSmile' (did you mean 'ExpSmileOpen'?)" in result.stderr


SEQUENCE = """BEGIN K_POSE_SEQUENCE
 CHARACTER:Amber
 START:asap
{body}
END
"""
POSE = """  BEGIN K_POSE
   TIME_POINT:+500
   HOLD:{hold}
   BEGIN POSITION_CONSTRAINT
    BODY_GROUP:rarm
    JOINT:rhand
    TARGET:{target}
   END
  END"""


def test_embr_fmts_work_is_a_plain_function(tmp_path):
    script = tmp_path / "s.embr"
    script.write_text(SEQUENCE.format(body=POSE.format(hold=0, target="0;0;0")).replace(" START", "\t\tSTART"))
    canonical = embrscript.format_file(script)
    assert canonical == format_script(parse(script.read_text(), "s.embr")) and "\t" not in canonical
    written = tmp_path / "out.embr"
    assert embrscript.format_file(script, written) == canonical and written.read_text() == canonical
    script.write_text(SEQUENCE.format(body=POSE.format(hold=-1, target="0;0;0")))
    with pytest.raises(ScriptError, match="HOLD must be >= 0"):
        embrscript.format_file(script, tmp_path / "never.embr")
    assert not (tmp_path / "never.embr").exists()


def error_of(text: str) -> str:
    with pytest.raises(ScriptError) as raised:
        parse(text, "s.embr")
    errors = [x for x in raised.value.diagnostics if x.severity == "error"]
    return f"{errors[0].location.line}:{errors[0].location.column}: {errors[0].message}"


@pytest.mark.parametrize(
    "text, expected",
    [
        (
            SEQUENCE.format(body="  BEGIN K_POSES\n  END"),
            "4:9: unknown element 'K_POSES' (expected BEGIN K_POSE, BEGIN ANIMATION)",
        ),
        (SEQUENCE.format(body=POSE.format(hold=0, target="0;0;0")) + "END\n", "14:1: END without a matching BEGIN"),
        ("TARGET:0;0;0\n", "1:1: TARGET outside an element (it belongs in a constraint)"),
        (
            SEQUENCE.format(body=POSE.format(hold=0, target="0;0;0")).replace(" CHARACTER:Amber\n", ""),
            "1:1: K_POSE_SEQUENCE needs CHARACTER",
        ),
        (SEQUENCE.format(body=POSE.format(hold=-100, target="0;0;0")), "6:9: HOLD must be >= 0, got -100"),
        (SEQUENCE.format(body=POSE.format(hold=0, target="0;zero;0")), "10:12: TARGET: expected x;y;z, got '0;zero;0'"),
        (SEQUENCE.format(body=POSE.format(hold="soon", target="0;0;0")), "6:9: HOLD: expected a number, got 'soon'"),
        (
            SEQUENCE.format(body="  WIGGLE\n" + POSE.format(hold=0, target="0;0;0")),
            "4:3: unknown keyword 'WIGGLE' (expected BEGIN, END, TIME_RESET or KEY:VALUE)",
        ),
        (
            SEQUENCE.format(body="  COLOUR:red\n" + POSE.format(hold=0, target="0;0;0")),
            "4:3: unknown keyword 'COLOUR' in K_POSE_SEQUENCE",
        ),
        (
            SEQUENCE.format(body=POSE.format(hold=0, target="0;0;0")).replace("   HOLD:0", "   CHARACTER:Amber"),
            "6:4: CHARACTER belongs in K_POSE_SEQUENCE, not in K_POSE",
        ),
        (SEQUENCE.format(body="  BEGIN\n  K_POSE"), "4:3: BEGIN needs the element's name on the same line"),
        (
            SEQUENCE.format(body=POSE.format(hold=0, target="0;0;0")).rstrip().rsplit("\n", 1)[0],
            "1:1: BEGIN K_POSE_SEQUENCE is never closed (expected END)",
        ),
        (
            SEQUENCE.format(body="  TIME_RESET\n" + POSE.format(hold=0, target="0;0;0")),
            "4:3: TIME_RESET inside K_POSE_SEQUENCE; put it between elements",
        ),
        (
            "BEGIN K_POSE\nEND\n",
            "1:7: K_POSE cannot stand at top level (expected BEGIN K_POSE_SEQUENCE, BEGIN NUCLEUS, BEGIN SPEECH)",
        ),
        (
            SEQUENCE.format(body=POSE.format(hold=0, target="0;0;0")).replace("START:asap", "START:soon"),
            "3:8: START: expected asap, +N, N or SPEECH_ID:MARK±N (milliseconds, >= 0), got 'soon'",
        ),
        (
            SEQUENCE.format(body=POSE.format(hold=0, target="1e999;0;0")),
            "10:12: TARGET: expected x;y;z, got '1e999;0;0'",
        ),
        ("BEGIN NUCLEUS\n SPATIAL_EXT:0.5\nEND\n", "1:1: NUCLEUS needs NUCLEUS_ID"),
    ],
)
def test_each_class_of_error_gives_its_line_and_column(text, expected):
    assert error_of(text) == expected


def test_all_errors_are_collected_and_shown_with_their_line():
    text = SEQUENCE.format(body=POSE.format(hold=-1, target="0;x;0"))
    with pytest.raises(ScriptError) as raised:
        parse(text, "s.embr")
    shown = str(raised.value)
    assert "s.embr:6:9: error: HOLD must be >= 0, got -1\n       HOLD:-1\n            ^" in shown
    assert "s.embr:10:12: error: TARGET: expected x;y;z, got '0;x;0'" in shown


def warnings_of(text: str) -> list[str]:
    return [f"{w.location.line}:{w.location.column}: {w.message}" for w in parse(text, "s.embr").warnings]


def test_dubious_but_original_constructs_are_warned_about():
    body = """  TIME_WARP:EXP;3
  BEGIN K_POSE
   TIME_POINT:+500
   BEGIN ORIENTATION_CONSTRAINT
    BODY_GROUP:rarm
    JOINT:rhand
    NORMAL:-1;0;0
    TIME_WARP:EXP;3
   END
   BEGIN SWIVEL_CONSTRAINT
    BODY_GROUP:rarm
    TARGET:30
   END
   BEGIN POSITION_CONSTRAINT
    BODY_GROUP:rarm
    JOINT:rhand
    TARGET:0.3
    TARGET:0.2;0.1
   END
  END"""
    script = parse(SEQUENCE.format(body=body), "s.embr")
    messages = warnings_of(SEQUENCE.format(body=body))
    assert any(m.startswith("10:12: NORMAL given as a vector without DIRECTION") for m in messages)
    assert not any("TIME_WARP" in m for m in messages)  # a constraint's warp shapes the motion into its key pose
    assert "15:12: TARGET on SWIVEL_CONSTRAINT read as SWIVEL_ANGLE (degrees), as the scripts meant" in messages
    assert "21:5: TARGET given twice in POSITION_CONSTRAINT; the last one counts" in messages
    assert "21:12: TARGET: 2 components read as 0.2;0.1;0.1, as the original did" in messages
    orientation, swivel, position = script.sequences[0].elements[0].constraints
    assert orientation.direction == (-1.0, 0.0, 0.0) and orientation.normal == d.DEFAULT_NORMAL
    assert swivel.angle == 30.0 and position.target == (0.2, 0.1, 0.1)
    assert orientation.time_warp == d.TimeWarp("EXP", 3.0) and position.time_warp is None


def test_the_description_keeps_times_and_locations():
    text = "TIME_RESET\nBEGIN NUCLEUS\n NUCLEUS_ID:3\n POWER:1.5\nEND\n" + SEQUENCE.format(
        body=POSE.format(hold=250, target=".5;-.2;.1").replace("HOLD:250", "HOLD:250\n   NUCLEUS:3")
    )
    script = parse(text, "s.embr")
    reset, nucleus, sequence = script.items
    assert isinstance(reset, d.TimeReset) and nucleus == d.Nucleus(3, power=1.5)
    assert any("POWER 1.5 is outside -1..1" in w.message for w in script.warnings)
    pose = sequence.elements[0]
    assert sequence.start == d.Start("asap") and pose.time_point == d.TimePoint(500, relative=True)
    assert pose.hold == 250 and pose.nucleus == 3 and pose.constraints[0].target == (0.5, -0.2, 0.1)
    assert str(pose.constraints[0].location) == "s.embr:13:4" and str(sequence.location) == "s.embr:6:1"


def test_crlf_comments_and_a_bom_are_fine():
    text = "\ufeff# a comment\r\n" + SEQUENCE.format(body=POSE.format(hold=0, target="0;0;0")).replace("\n", "\r\n")
    text = text.replace("TARGET:0;0;0", "TARGET:0;0;0  # where the hand goes")
    assert parse(text, "s.embr").sequences[0].elements[0].constraints[0].target == (0.0, 0.0, 0.0)


# -- incremental reading ----------------------------------------------------------------------------


def whole(text):
    return parse(text, "s.embr")


def incremental(text, cuts):
    parser = embrscript.IncrementalParser("s.embr")
    events, start = [], 0
    for cut in sorted(cuts):
        events += parser.feed(text[start:cut])
        start = cut
    events += parser.feed(text[start:]) + parser.finish()
    assert all(isinstance(e, embrscript.Accepted) for e in events)
    return d.Script(tuple(e.item for e in events))


@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_any_chunking_of_a_corpus_script_gives_the_same_description(shared, data):
    path = data.draw(st.sampled_from(corpus_scripts(shared)))
    text = path.read_text(encoding="utf-8")
    cuts = data.draw(st.lists(st.integers(0, len(text)), max_size=30))
    assert incremental(text, cuts) == whole(text)


def test_an_error_rejects_only_its_element_and_time_reset_is_immediate():
    good = SEQUENCE.format(body=POSE.format(hold=0, target="0;0;0"))
    bad = SEQUENCE.format(body=POSE.format(hold=-5, target="0;0;0"))
    parser = embrscript.IncrementalParser("net")
    first = parser.feed(bad[:40])
    assert first == []  # nothing takes effect before END
    events = parser.feed(bad[40:] + "TIME_RESET\n")
    assert isinstance(events[0], embrscript.Rejected) and "HOLD must be >= 0" in str(events[0].diagnostics[0])
    assert isinstance(events[1], embrscript.Accepted) and isinstance(events[1].item, d.TimeReset)
    (accepted,) = parser.feed(good)
    assert isinstance(accepted.item, d.Sequence)


# -- generated descriptions ------------------------------------------------------------------------

names = st.text("abcdefghijklmnopqrstuvwxyzABCXYZ_-.,0123456789", min_size=1, max_size=12).filter(
    lambda s: "#" not in s
)
numbers = st.floats(-1e6, 1e6, allow_nan=False).map(lambda x: float(f"{x:.6g}"))
vectors = st.tuples(numbers, numbers, numbers)
times = st.floats(0, 1e6, allow_nan=False).map(lambda x: float(f"{x:.6g}"))
ids = st.none() | names
constraints = st.one_of(
    st.builds(d.PositionConstraint, names, names, vectors, vectors, ids),
    st.builds(
        d.OrientationConstraint,
        names,
        names,
        vectors.filter(any),
        st.sampled_from([d.DEFAULT_NORMAL, *d.AXES.values()]) | vectors.filter(any),
        ids,
    ),
    st.builds(d.SwivelConstraint, names, numbers, ids),
    st.builds(d.LookAtConstraint, names, vectors, ids),
    st.builds(d.PoseTarget, names, names, numbers, ids),
    st.builds(d.MorphTarget, names, numbers, ids),
    st.builds(d.ShaderTarget, names, numbers, ids),
    st.builds(d.AutonomousTarget, names, numbers, ids),
)
time_points = st.builds(d.TimePoint, times, st.booleans())
elements = st.one_of(
    st.builds(
        d.KeyPose, time_points, st.lists(constraints, max_size=4).map(tuple), times, st.none() | st.integers(-5, 50)
    ),
    st.builds(d.Animation, time_points, names, names, times),
)
sequences = st.builds(
    d.Sequence,
    names,
    st.builds(d.Start, st.just("asap"), st.just(0.0))
    | st.builds(d.Start, st.sampled_from(["relative", "absolute"]), times),
    st.lists(elements, min_size=1, max_size=4).map(tuple),
    times,
    times,
    st.none()
    | st.builds(d.TimeWarp, st.sampled_from(["EXP", "TAN"]), st.floats(0.001, 1000).map(lambda x: float(f"{x:.6g}"))),
    st.none() | st.sampled_from(["linear", "slerp", "squad"]),
)
nuclei = st.builds(d.Nucleus, st.integers(-10, 100), *[st.floats(-1, 1).map(lambda x: float(f"{x:.4g}"))] * 4)
scripts = st.builds(
    d.Script,
    st.lists(st.one_of(sequences, nuclei, st.builds(d.TimeReset), st.builds(d.FeedbackMessage, names)), max_size=5).map(
        tuple
    ),
)


@settings(max_examples=150, deadline=None)
@given(scripts)
def test_parse_of_format_is_the_identity_on_generated_descriptions(script):
    assert parse(format_script(script), "generated") == script


# -- fuzzing ----------------------------------------------------------------------------------------


def mutate(text: str, data) -> str:
    lines = text.split("\n")
    for _ in range(data.draw(st.integers(1, 6))):
        kind = data.draw(st.sampled_from(["drop", "duplicate", "swap", "bytes", "huge", "nest", "long", "token"]))
        i = data.draw(st.integers(0, max(0, len(lines) - 1)))
        if kind == "drop" and lines:
            del lines[i]
        elif kind == "duplicate" and lines:
            lines.insert(i, lines[i])
        elif kind == "swap" and len(lines) > 1:
            j = data.draw(st.integers(0, len(lines) - 1))
            lines[i], lines[j] = lines[j], lines[i]
        elif kind == "bytes":
            lines.insert(i, data.draw(st.binary(max_size=40)).decode("utf-8", errors="replace"))
        elif kind == "huge":
            lines.insert(
                i,
                data.draw(
                    st.sampled_from(
                        [
                            "HOLD:1e308",
                            "TIME_POINT:+99999999999999999999",
                            "TARGET:1e308;-1e308;nan",
                            "NUCLEUS:999999999999999999999",
                        ]
                    )
                ),
            )
        elif kind == "nest":
            lines.insert(i, "BEGIN K_POSE_SEQUENCE\n" * data.draw(st.integers(1, 200)))
        elif kind == "long":
            lines.insert(i, "TARGET:" + ";".join(["1"] * data.draw(st.integers(1, 5000))))
        elif kind == "token" and lines:
            tokens = lines[i].split()
            if tokens:
                del tokens[data.draw(st.integers(0, len(tokens) - 1))]
            lines[i] = " ".join(tokens)
    return "\n".join(lines)


@settings(max_examples=120, deadline=2000)
@given(data=st.data())
def test_mutated_corpus_scripts_give_a_description_or_the_projects_error(shared, data):
    path = data.draw(st.sampled_from(corpus_scripts(shared)))
    text = mutate(path.read_text(encoding="utf-8"), data)
    try:
        result = parse(text, "fuzz.embr")
    except ScriptError as error:
        assert error.diagnostics and all(x.location.line >= 1 for x in error.diagnostics)
    else:
        assert isinstance(result, d.Script)
