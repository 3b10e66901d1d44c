"""Expressivity on a nucleus: the paper's four qualities measured on baked tracks of test gestures."""

import math

import numpy as np
import pytest

from embr_kernel import Config, Kernel
from embr_kernel.contracts.expressivity import bind
from embr_kernel.contracts.timeline import timeline
from embr_kernel.core import description as d
from embr_kernel.core.errors import ScriptError
from embr_kernel.engine import Engine, EventLog

from .conftest import run_embr

pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")
pytest.importorskip("embr_actuator_skeletal", reason="embr-actuator-skeletal is not installed")
pytest.importorskip("embr_frontend_embrscript", reason="embr-frontend-embrscript is not installed")

FPS = 60.0
FRAME = 1 / FPS
MOVING = ("breathing", "idle", "saccades", "gaze")  # off: the hands must meet their targets exactly
START = np.array([-0.25, -0.25, 0.25])  # the right hand's key before the stroke
STROKE = np.array([-0.15, -0.4, 0.45])  # the stroke's target (the nucleus key)
RETRACT = np.array([-0.3, -0.2, 0.2])


def engine(scene_config: str = "") -> Engine:
    overrides = [(f"behaviours.{name}.enabled", False, "test") for name in MOVING]
    return Engine(Kernel(Config.load(use_working_directory=False, environ={}, overrides=overrides)))


def nucleus(nid: int = 1, **values) -> str:
    return f"BEGIN NUCLEUS\n  NUCLEUS_ID:{nid}\n" + "".join(f"  {k}:{v}\n" for k, v in values.items()) + "END\n"


def key(at: int, group: str, target, hold: int = 0, nid: int | None = None, feedback: str = "") -> str:
    joint = "rhand" if group == "rarm" else "lhand"
    return (
        f"  BEGIN K_POSE\n    TIME_POINT:+{at}\n    HOLD:{hold}\n"
        + (f"    NUCLEUS:{nid}\n" if nid else "")
        + f"    BEGIN POSITION_CONSTRAINT\n      BODY_GROUP:{group}\n      JOINT:{joint}\n"
        f"      TARGET:{';'.join(f'{v:g}' for v in target)}\n"
        + (f"      FEEDBACK_ID:{feedback}\n" if feedback else "")
        + "    END\n  END\n"
    )


def sequence(*keys: str) -> str:
    return "BEGIN K_POSE_SEQUENCE\n  CHARACTER:Amber\n  START:0\n" + "".join(keys) + "END\n"


def gesture(nid: int | None = 1) -> str:
    """Right hand: to START by 0.5 s, the stroke to STROKE by 1.1 s (held 300 ms), back by 1.9 s."""
    return sequence(
        key(500, "rarm", START, feedback="start"),
        key(1100, "rarm", STROKE, 300, nid, "stroke"),
        key(1900, "rarm", RETRACT, feedback="retract"),
    )


def bake(text: str, seconds=None, eng: Engine | None = None):
    eng = eng or engine()
    log = EventLog()
    eng.subscribe(log)
    eng.submit(text, "gesture.embr")
    track = eng.bake(seconds, FPS)["Amber"]
    keys = {}
    for e in log.events:
        if e.kind == "key":
            for fid in e.feedback_ids:
                keys.setdefault(fid, e.scheduled)
    return eng, track, keys


def wrist(eng, track, joint="rhand"):
    return track.world_position[:, eng.instance("Amber").character.joint(joint)]


def at(track, positions, t):
    return positions[track.frame_at(t)]


# -- neutrality ------------------------------------------------------------------------------------


def test_all_four_at_zero_give_the_same_track_as_no_nucleus():
    _, plain, _ = bake(gesture(None))
    _, zero, _ = bake(nucleus(1, SPATIAL_EXT=0, TEMPORAL_EXT=0, POWER=0, FLUIDITY=0) + gesture(1))
    assert np.array_equal(plain.local_rotation, zero.local_rotation)


# -- temporal extent -------------------------------------------------------------------------------


def test_temporal_extent_lengthens_or_shortens_the_nucleus_by_the_formula():
    d = 0.6  # the stroke: 0.5 → 1.1 s
    for p in (1.0, -1.0, 0.5):
        eng, track, keys = bake(nucleus(1, TEMPORAL_EXT=p) + gesture())
        expected = 0.5 + max(d + 1.5 * p * math.log1p(d), FRAME)
        assert keys["stroke"] == pytest.approx(expected, abs=1e-9), p
        assert np.linalg.norm(at(track, wrist(eng, track), expected + FRAME) - STROKE) < 0.01, p
        hold = max(0.3 + 1.5 * p * math.log1p(0.3), 0.0)
        assert keys["retract"] == pytest.approx(expected + hold + 0.5, abs=1e-9), p  # the rest shifts along
    assert bake(nucleus(1, TEMPORAL_EXT=-1) + gesture())[2]["stroke"] == pytest.approx(0.5 + FRAME)


def test_a_bihanded_nucleus_over_two_sequences_keeps_both_hands_in_sync():
    left = [np.array([0.25, -0.25, 0.25]), np.array([0.15, -0.4, 0.45])]
    text = (
        nucleus(3, TEMPORAL_EXT=0.8, POWER=0.5)
        + gesture(3)
        + sequence(
            key(500, "larm", left[0], feedback="l-start"),
            key(1100, "larm", left[1], 300, 3, "l-stroke"),
            key(1900, "larm", RETRACT * [-1, 1, 1], feedback="l-retract"),
        )
    )
    eng, track, keys = bake(text)
    assert keys["stroke"] == keys["l-stroke"] and keys["retract"] == keys["l-retract"]
    assert keys["stroke"] > 1.4
    right, lefts = wrist(eng, track), wrist(eng, track, "lhand")
    mirrored = lefts * [-1, 1, 1]
    assert np.abs(right - mirrored).max() < 0.02  # the hands move as mirror images throughout


# -- spatial extent --------------------------------------------------------------------------------


def test_spatial_extent_scales_the_hands_bounding_box_about_its_centre_keeping_the_shape():
    right = [np.array([-0.2, -0.3, 0.3]), np.array([-0.12, -0.38, 0.4])]
    left = [np.array([0.22, -0.3, 0.28]), np.array([0.1, -0.35, 0.38])]

    def text(p):
        head = nucleus(1, SPATIAL_EXT=p) if p is not None else ""
        nid = 1 if p is not None else None
        return (
            head
            + sequence(key(600, "rarm", right[0], 0, nid, "r1"), key(1200, "rarm", right[1], 200, nid, "r2"))
            + sequence(key(600, "larm", left[0], 0, nid, "l1"), key(1200, "larm", left[1], 200, nid, "l2"))
        )

    def points(p):
        eng, track, keys = bake(text(p))
        r, l_ = wrist(eng, track), wrist(eng, track, "lhand")
        return np.array(
            [at(track, r, keys["r1"]), at(track, r, keys["r2"]), at(track, l_, keys["l1"]), at(track, l_, keys["l2"])]
        )

    original, scaled = points(None), points(1.0)

    def box(p):
        return p.max(0) - p.min(0), (p.max(0) + p.min(0)) / 2

    (size, centre), (size2, centre2) = box(original), box(scaled)
    assert np.allclose(size2, size * 1.8, atol=0.01)  # 1 + Scale_morph (0.8)
    assert np.allclose(centre2, centre, atol=0.01)

    def pairs(p):
        return np.array([np.linalg.norm(p[i] - p[j]) for i in range(4) for j in range(i + 1, 4)])

    assert np.allclose(pairs(scaled) / pairs(original), 1.8, atol=0.05)  # the same shape
    small = points(-1.0)
    assert np.allclose(box(small)[0], size * 0.2, atol=0.01)


def test_a_single_pose_nucleus_scales_about_the_gesture_space_centre():
    target = np.array([-0.15, -0.35, 0.35])
    text = nucleus(1, SPATIAL_EXT=0.5) + sequence(key(800, "rarm", target, 200, 1, "only"))
    eng, track, keys = bake(text)
    centre = np.array([0.0, -0.22, 0.28])
    expected = target + (target - centre) * 0.8 * 0.5
    assert np.linalg.norm(at(track, wrist(eng, track), keys["only"]) - expected) < 0.01


# -- power -----------------------------------------------------------------------------------------


def test_power_adds_a_wind_up_a_hold_a_faster_stroke_and_an_overshoot():
    eng, track, keys = bake(nucleus(1, POWER=1) + gesture())
    w = wrist(eng, track)
    u = (STROKE - START) / np.linalg.norm(STROKE - START)
    length = np.linalg.norm(STROKE - START)
    along = (w - START) @ u
    wind, hold = 0.25 * 0.6, 0.3
    prepared = 0.5 + wind
    assert along[track.frame_at(prepared)] == pytest.approx(-0.1 * length, abs=0.003)  # moved away first
    still = (track.time >= prepared + FRAME) & (track.time <= prepared + hold - FRAME)
    assert np.linalg.norm(w[still] - w[still][0], axis=1).max() < 0.001  # the 300 ms hold
    arrival = prepared + hold + 0.6 / 1.2  # the remainder 1.2× faster
    assert keys["stroke"] == pytest.approx(arrival, abs=1e-9)
    assert along[track.frame_at(arrival)] - length > 0.01  # at least 1 cm past the target
    settled = track.frame_at(arrival + 0.15)
    assert np.linalg.norm(w[settled] - STROKE) < 0.005  # and back on it
    assert abs(track.time[np.argmax(along)] - arrival) <= FRAME  # the farthest point: the stroke's end


def test_negative_power_slows_the_stroke_without_a_wind_up():
    eng, track, keys = bake(nucleus(1, POWER=-1) + gesture())
    assert keys["stroke"] == pytest.approx(0.5 + 0.6 / 0.8, abs=1e-9)
    along = (wrist(eng, track) - START) @ ((STROKE - START) / np.linalg.norm(STROKE - START))
    stroke = (track.time > 0.5) & (track.time < keys["stroke"])
    assert along[stroke].min() > -0.002 and along.max() <= np.linalg.norm(STROKE - START) + 0.002


def test_power_is_continuous_in_p():
    times = [bake(nucleus(1, POWER=p) + gesture())[2]["stroke"] for p in (0.0, 0.01, 0.5, 0.99, 1.0)]
    assert times[1] - times[0] < 0.02 and times[0] < times[2] < times[3] <= times[4]


def test_a_nucleus_on_the_last_pose_works():
    text = nucleus(1, POWER=1, SPATIAL_EXT=0.3, TEMPORAL_EXT=1, FLUIDITY=-1) + sequence(
        key(500, "rarm", START), key(1100, "rarm", STROKE, 0, 1, "last")
    )
    eng, track, keys = bake(text)
    assert keys["last"] > 1.1  # power and temporal extent made it later
    scaled = STROKE + (STROKE - [0, -0.22, 0.28]) * 0.8 * 0.3  # one key point: about the gesture centre
    assert np.linalg.norm(wrist(eng, track)[-1] - scaled) < 0.01  # settled on it after the overshoot


# -- fluidity --------------------------------------------------------------------------------------


def test_negative_fluidity_adds_rests_and_positive_removes_pauses():
    _, _, plain = bake(gesture(None))
    _, _, rests = bake(nucleus(1, FLUIDITY=-1) + gesture())
    _, _, flows = bake(nucleus(1, FLUIDITY=1) + gesture())
    assert rests["stroke"] == plain["stroke"] and rests["retract"] == pytest.approx(plain["retract"] + 0.3)
    assert flows["retract"] == pytest.approx(plain["retract"] - 0.3)  # the 300 ms hold is gone


# -- definitions, personality, API, inspection -----------------------------------------------------


def test_an_undefined_nucleus_is_an_error_and_nothing_runs(tmp_path):
    eng = engine()
    with pytest.raises(ScriptError, match="NUCLEUS:7 is not defined"):
        eng.submit(gesture(7), "undefined.embr")
    assert eng.busy_until() == 0.0
    path = tmp_path / "undefined.embr"
    path.write_text(gesture(7))
    result = run_embr("check", str(path))
    assert (
        result.returncode == 1 and "undefined.embr:14:" in result.stderr and "NUCLEUS:7 is not defined" in result.stderr
    )


def test_a_redefinition_replaces_the_nucleus_and_time_reset_clears_it():
    _, _, slow = bake(nucleus(1, TEMPORAL_EXT=1) + nucleus(1, TEMPORAL_EXT=-0.5) + gesture())
    _, _, expected = bake(nucleus(1, TEMPORAL_EXT=-0.5) + gesture())
    assert slow == expected
    eng = engine()
    eng.submit(nucleus(2, POWER=1), "define.embr")
    eng.submit("TIME_RESET\n", "reset.embr")
    with pytest.raises(ScriptError, match="NUCLEUS:2 is not defined"):
        eng.submit(gesture(2), "uses.embr")


def test_a_nucleus_from_an_earlier_script_binds_later_key_poses():
    eng = engine()
    eng.submit(nucleus(4, TEMPORAL_EXT=1), "define.embr")
    _, _, keys = bake(gesture(4), eng=eng)
    assert keys["stroke"] == pytest.approx(0.5 + 0.6 + 1.5 * math.log1p(0.6))


def test_the_characters_personality_is_added_and_clamped(tmp_path):
    config = tmp_path / "embr.toml"
    config.write_text(
        '[scene.Amber]\ncharacter = "default"\npersonality = [0.0, 0.0, 0.6, 0.0]\n'
        + "".join(f"\n[behaviours.{n}]\nenabled = false\n" for n in MOVING)
    )
    eng = Engine(Kernel(Config.load(config, environ={})))
    _, _, keys = bake(nucleus(1, POWER=0.7) + gesture(), eng=eng)
    _, _, full = bake(nucleus(1, POWER=1) + gesture())
    assert keys["stroke"] == pytest.approx(full["stroke"])  # 0.7 + 0.6, clamped to 1


def test_the_api_binds_a_nucleus_to_any_description():
    language = Kernel().frontends.get("embrscript")
    plain = language.parse(gesture(None), "plain.embr")
    bound = bind(plain, [(0, 1)], d.Nucleus(9, power=1.0))
    eng = engine()
    log = EventLog()
    eng.subscribe(log)
    eng.submit_description(bound)
    track = eng.bake(None, FPS)["Amber"]
    _, reference, _ = bake(nucleus(9, POWER=1) + gesture(9))
    assert np.allclose(track.local_rotation, reference.local_rotation)


def test_embr_expressivity_shows_the_keys_before_and_after(tmp_path):
    path = tmp_path / "power.embr"
    path.write_text(nucleus(1, POWER=1, SPATIAL_EXT=0.5) + gesture())
    result = run_embr("expressivity", str(path))
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0] == "NUCLEUS 1: spatial 0.5, temporal 0, power 1, fluidity 0"
    assert "added (preparation) at 650 ms, hold 300 ms" in result.stdout
    assert any("at 1100 ms, hold 300 ms" in line and "→  at 1450 ms, hold 0 ms" in line for line in lines)
    assert "added (settle) at 1600 ms, hold 150 ms" in result.stdout


def test_the_expressivity_report_is_a_plain_function(tmp_path):
    from embr_kernel.cli.engine_commands import expressivity_lines

    path = tmp_path / "power.embr"
    path.write_text(nucleus(1, POWER=1, SPATIAL_EXT=0.5) + gesture())
    engine = Engine(Kernel(Config.load(use_working_directory=False, environ={})))
    lines = expressivity_lines(engine, path)
    assert lines[0] == "NUCLEUS 1: spatial 0.5, temporal 0, power 1, fluidity 0"
    assert engine.sequences() == 0  # planned, nothing scheduled


def test_the_nucleus_keys_carry_the_spline_parameters_of_power_and_fluidity():
    from embr_kernel.contracts import expressivity

    language = Kernel().frontends.get("embrscript")
    sequence_ = language.parse(gesture(1), "g.embr").sequences[0]
    _, keys = timeline(sequence_, 0.0, 0.0)
    bound = expressivity.Bound("Amber", keys, lambda group, joint: np.zeros(3))
    (result,), changes = expressivity.apply([bound], {1: d.Nucleus(1, power=0.6, fluidity=-0.4)})
    kinds = [k.added for k in result]
    assert kinds == [None, "preparation", None, "settle", None]
    assert result[2].tcb == (0.6, 0.4, 0.6) and result[1].tcb == (0.6, 0.4, 0.6)
    assert result[0].tcb is None and result[4].tcb is None  # outside the nucleus: the sequence's
    assert [c.added for c in changes] == ["preparation", None, "settle"]


def test_per_key_spline_parameters_match_uniform_ones_when_equal():
    from embr_kernel import RotationKeys
    from embr_kernel.core import quaternion

    rng = np.random.default_rng(1)
    q = quaternion.normalize(rng.normal(size=(5, 3, 4)))
    times = [0.0, 0.2, 0.5, 0.7, 1.0]
    uniform = RotationKeys(times, q, "squad", (0.3, -0.2, 0.5))
    each = RotationKeys(times, q, "squad", np.tile([0.3, -0.2, 0.5], (5, 1)))
    mixed = RotationKeys(times, q, "squad", np.array([[0, 0, 0], [0, 0, 0], [1, 0, 1], [0, 0, 0], [0, 0, 0]]))
    for u in np.linspace(0, 1, 23):
        assert np.allclose(uniform.sample(u), each.sample(u))
    assert not np.allclose(mixed.sample(0.45), RotationKeys(times, q, "squad").sample(0.45))
