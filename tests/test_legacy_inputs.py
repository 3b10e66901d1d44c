"""What the original EMBR ran without complaint is read, not refused: each form either works as
docs/embrscript.md says or gets a located warning saying what happens."""

import json

import numpy as np
import pytest

from embr_kernel import Config, Kernel
from embr_kernel.core import description as d
from embr_kernel.engine import Engine, EventLog

from .conftest import run_embr

embrscript = pytest.importorskip("embr_frontend_embrscript", reason="embr-frontend-embrscript is not installed")
parse = embrscript.parse

POSITION = """   BEGIN POSITION_CONSTRAINT
    BODY_GROUP:rarm
    JOINT:rhand
    TARGET:-0.22;-0.28;0.3
   END
"""


def script(constraints: str, time_point: str = "+300", start: str = "asap") -> str:
    return (
        f"BEGIN K_POSE_SEQUENCE\n CHARACTER:Amber\n START:{start}\n BEGIN K_POSE\n  TIME_POINT:{time_point}\n"
        f"{constraints} END\nEND\n"
    )


def orientation(*parameters: str) -> str:
    return (
        "   BEGIN ORIENTATION_CONSTRAINT\n    BODY_GROUP:rarm\n    JOINT:rhand\n"
        + "".join(f"    {p}\n" for p in parameters)
        + "   END\n"
    )


def located(parsed: d.Script) -> list[str]:
    return [f"{w.location.line}:{w.location.column}: {w.message}" for w in parsed.warnings]


def still_engine() -> Engine:
    config = Config.load(
        use_working_directory=False,
        environ={},
        overrides=[(f"behaviours.{name}.enabled", False, "test") for name in ("breathing", "idle", "saccades", "gaze")],
    )
    return Engine(Kernel(config))


def test_direction_zero_checks_and_bakes_with_one_located_warning_and_no_orientation():
    pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")
    text = script(POSITION + orientation("NORMAL:Zaxis", "DIRECTION:0;0;0"))
    parsed = parse(text, "legacy.embr")
    (warning,) = parsed.warnings
    assert (warning.severity, str(warning.location)) == ("warning", "legacy.embr:15:15")
    assert "DIRECTION is the zero vector" in warning.message and "dropped" in warning.message
    assert parsed == parse(script(POSITION), "legacy.embr")  # what runs: the position constraint alone
    engine = still_engine()
    log = EventLog()
    engine.subscribe(log)
    engine.submit(text, "legacy.embr")
    track = engine.bake(0.4, 30.0)["Amber"]
    reported = [e for e in log.events if e.kind == "warning"]
    assert [e.location for e in reported] == ["legacy.embr:15:15"]
    hand = track.world_position[track.frame_at(0.3), engine.instance("Amber").character.joint("rhand")]
    assert np.linalg.norm(hand - [-0.22, -0.28, 0.3]) < 0.01


@pytest.mark.parametrize(
    "parameters, where, says",
    [
        (("NORMAL:Yaxis",), "11:4", "ORIENTATION_CONSTRAINT without DIRECTION"),  # the original's default: 0;0;0
        (("DIRECTION:1;0;0", "NORMAL:0;0;0"), "15:12", "NORMAL is the zero vector"),
        (("NORMAL:0;0;0",), "14:12", "NORMAL is the zero vector"),  # read as the direction: the same, one warning
    ],
)
def test_orientations_that_aim_nowhere_are_dropped_with_one_warning(parameters, where, says):
    parsed = parse(script(POSITION + orientation(*parameters)), "s.embr")
    (message,) = located(parsed)
    assert message.startswith(f"{where}: {says}") and "dropped" in message
    assert (
        parsed.sequences[0].elements[0].constraints
        == parse(script(POSITION), "s.embr").sequences[0].elements[0].constraints
    )


def test_a_dropped_orientation_says_its_feedback_id_goes_with_it():
    (message,) = located(parse(script(orientation("DIRECTION:0;0;0", "FEEDBACK_ID:aimed")), "s.embr"))
    assert "its FEEDBACK_ID is not reported" in message


def test_normal_as_a_vector_without_direction_is_the_direction():
    parsed = parse(script(orientation("NORMAL:0.2;-0.2;1")), "s.embr")
    assert located(parsed) == [
        "9:12: NORMAL given as a vector without DIRECTION: read as the direction the "
        "joint's default axis (local -Z) points along"
    ]
    (constraint,) = parsed.sequences[0].elements[0].constraints
    assert constraint.direction == (0.2, -0.2, 1.0) and constraint.normal == d.DEFAULT_NORMAL


def test_swivel_target_is_the_swivel_angle():
    swivel = "   BEGIN SWIVEL_CONSTRAINT\n    BODY_GROUP:rarm\n    TARGET:30\n    JOINT:rhumerus\n   END\n"
    parsed = parse(script(POSITION + swivel), "s.embr")
    assert located(parsed) == [
        "13:12: TARGET on SWIVEL_CONSTRAINT read as SWIVEL_ANGLE (degrees), as the scripts meant"
    ]  # JOINT on a swivel: no effect, as in the original
    assert parsed.sequences[0].elements[0].constraints[1] == d.SwivelConstraint("rarm", 30.0)


def test_a_constraints_own_time_warp_shapes_its_key_without_a_warning():
    parsed = parse(script(POSITION.replace("   END", "    TIME_WARP:EXP;3\n   END")), "s.embr")
    assert parsed.warnings == ()
    assert parsed.sequences[0].elements[0].constraints[0].time_warp == d.TimeWarp("EXP", 3.0)


def morph_key(time_point: str, value: float) -> str:
    return (
        f" BEGIN K_POSE\n  TIME_POINT:{time_point}\n  BEGIN MORPH_TARGET\n   MORPH_KEY:ExpSmileOpen\n"
        f"   MORPH_VALUE:{value}\n  END\n END\n"
    )


def test_keys_at_plus_0_and_absolute_starts_before_any_time_reset_work_as_documented():
    pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")
    engine = still_engine()
    engine.bake(1.0, 30.0)  # the engine has run for a second, with no TIME_RESET yet
    log = EventLog()
    engine.subscribe(log)
    at_zero = "BEGIN K_POSE_SEQUENCE\n CHARACTER:Amber\n START:1500\n" + morph_key("+0", 0.6) + "END\n"
    parsed = parse(at_zero, "s.embr")
    assert parsed.warnings == ()
    engine.submit(at_zero, "s.embr")
    track = engine.bake(1.0, 50.0)["Amber"]
    (key,) = [e for e in log.events if e.kind == "key"]
    assert key.scheduled == pytest.approx(1.54)  # 1.5 s after the engine started, and a key takes 40 ms
    smile = track.morph_weights[:, track.morph_names.index("ExpSmileOpen")]
    assert smile[track.frame_at(1.54)] == pytest.approx(0.6, abs=1e-3)
    assert smile[track.frame_at(1.48)] == 0.0


def test_every_corpus_script_is_read_by_embr_check_without_an_error(shared):
    pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")
    folder = shared / "corpus/embr/scripts"
    result = run_embr("check", "--json", "--character", "Amber", str(folder))
    report = json.loads(result.stdout)
    assert result.returncode == 0, result.stderr
    assert len(report["files"]) == len(list(folder.rglob("*.embr"))) == 36
    assert {p.parent.name for p in folder.rglob("*.embr")} == {"Amber", "embots"}
    errors = [(f["path"], x) for f in report["files"] for x in f["diagnostics"] if x["severity"] == "error"]
    assert errors == [] and report["errors"] == 0
