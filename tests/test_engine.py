"""The motion engine on the default character: timing, interpolation, time warps, priorities,
fades, rejected scripts, feedback, TIME_RESET, determinism, several characters."""

import numpy as np
import pytest

from embr_kernel import Channel, Config, Kernel
from embr_kernel.core import quaternion
from embr_kernel.core.errors import ScriptError
from embr_kernel.core.placement import Placement
from embr_kernel.engine import Engine, EventLog, InstanceSpec, RotationKeys, TimeWarp

pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")
pytest.importorskip("embr_actuator_skeletal", reason="embr-actuator-skeletal is not installed")
pytest.importorskip("embr_frontend_embrscript", reason="embr-frontend-embrscript is not installed")

FPS = 60.0


def sequence(body: str, start: str = "0", extra: str = "", character: str = "Amber") -> str:
    return f"BEGIN K_POSE_SEQUENCE\n  CHARACTER:{character}\n  START:{start}\n{extra}{body}END\n"


def key(time_point: str, hold: int = 0, *constraints: str) -> str:
    return f"  BEGIN K_POSE\n    TIME_POINT:{time_point}\n    HOLD:{hold}\n" + "".join(constraints) + "  END\n"


def position(group: str, joint: str, target: str, feedback: str = "") -> str:
    fid = f"      FEEDBACK_ID:{feedback}\n" if feedback else ""
    return (
        f"    BEGIN POSITION_CONSTRAINT\n      BODY_GROUP:{group}\n      JOINT:{joint}\n      TARGET:{target}\n"
        f"{fid}    END\n"
    )


def morph(name: str, value: float, feedback: str = "") -> str:
    fid = f"      FEEDBACK_ID:{feedback}\n" if feedback else ""
    return f"    BEGIN MORPH_TARGET\n      MORPH_KEY:{name}\n      MORPH_VALUE:{value}\n{fid}    END\n"


#: The behaviours that move the body: off where a test measures scripted motion exactly.
MOVING = ("breathing", "idle", "saccades", "gaze")


def still_engine(seed: int = 0, scene=None) -> Engine:
    """An engine whose characters only blink: scripted motion, unmoved by breathing or sway."""
    config = Config.load(
        use_working_directory=False,
        environ={},
        overrides=[(f"behaviours.{name}.enabled", False, "test") for name in MOVING],
    )
    return Engine(Kernel(config), scene, seed)


def bake(*scripts: str, seconds: float | None = None, seed: int = 0, engine: Engine | None = None):
    engine = engine or still_engine(seed)
    log = EventLog()
    engine.subscribe(log)
    for text in scripts:
        engine.submit(text, "test.embr")
    return engine, engine.bake(seconds, FPS), log


def hand(engine, track, t, joint="rhand"):
    return track.world_position[track.frame_at(t), engine.instance("Amber").character.joint(joint)]


# -- time warps and interpolation ------------------------------------------------------------------


def test_time_warp_profiles_follow_the_hermite_definition():
    exp3, exp033, exp1, tan = TimeWarp("EXP", 3), TimeWarp("EXP", 0.33), TimeWarp("EXP", 1), TimeWarp("TAN", 1)
    for warp in (exp3, exp033, exp1, tan, TimeWarp("TAN", 3), TimeWarp("other", 2)):
        assert warp(0.0) == pytest.approx(0.0) and warp(1.0) == pytest.approx(1.0)
        u = np.linspace(0, 1, 501)
        assert np.all(np.diff(warp(u)) >= -1e-12)  # time runs forward
    assert exp3(0.25) == pytest.approx(0.40625) and exp3(0.25) > 0.25  # EXP;3 starts fast
    assert exp033(0.25) < 0.25  # EXP;0.33 starts slow
    assert exp1(0.3) == pytest.approx(0.3)  # EXP;1 is linear
    assert (exp3.m0, exp3.m1) == pytest.approx((2.0, 2.0 / 3.0))
    assert tan(0.25) == pytest.approx(1.0 - tan(0.75))  # TAN eases both ends alike
    assert np.all(np.diff(TimeWarp("EXP", 10)(np.linspace(0, 1, 501))) >= -1e-12)  # steep: still monotone


def test_squad_passes_every_key_holds_exactly_and_is_smooth():
    rng = np.random.default_rng(1)
    keys = quaternion.normalize(rng.normal(size=(4, 3, 4)))
    keys[2] = keys[1]  # a hold
    times = [0.0, 0.3, 0.6, 1.0]
    spline = RotationKeys(times, keys, "squad")
    for t, q in zip(times, keys, strict=True):
        assert np.allclose(np.abs(np.sum(spline.sample(t) * q, axis=-1)), 1.0)
    for u in np.linspace(0.3, 0.6, 13):
        assert np.allclose(np.abs(np.sum(spline.sample(u) * keys[1], axis=-1)), 1.0)
    steps = [
        np.max(1 - np.abs(np.sum(spline.sample(u) * spline.sample(u + 1e-3), axis=-1)))
        for u in np.linspace(0, 0.999, 400)
    ]
    assert max(steps) < 1e-4  # no jumps
    straight = RotationKeys([0.0, 0.5, 1.0], keys[[0, 1, 3]], "squad", tcb=(1.0, 0.0, 0.0))
    mid = straight.sample(0.25)
    along = quaternion.slerp(keys[0], keys[1], 0.5)
    axis_mid = quaternion.multiply(quaternion.conjugate(keys[0]), mid)
    axis_key = quaternion.multiply(quaternion.conjugate(keys[0]), quaternion.align(keys[0], keys[1]))
    assert np.allclose(np.cross(axis_mid[:, :3], axis_key[:, :3]), 0.0, atol=1e-6)  # tension 1: on the geodesic
    assert along.shape == mid.shape


# -- key poses --------------------------------------------------------------------------------------


def test_a_reachable_target_is_met_at_its_time_point_and_held_through_its_hold():
    target = (-0.22, -0.25, 0.35)
    script = "TIME_RESET\n" + sequence(key("+800", 600, position("rarm", "rhand", ";".join(map(str, target)), "reach")))
    engine, tracks, log = bake(script)
    track = tracks["Amber"]
    for t in np.arange(0.8, 1.4001, 1 / FPS):
        assert np.linalg.norm(hand(engine, track, t) - target) < 0.01, t
    assert np.linalg.norm(hand(engine, track, 0.4) - target) > 0.05  # it moved there over time
    reached = [e for e in log.events if e.kind == "key"]
    assert reached[0].feedback_ids == ("reach",) and abs(reached[0].actual - 0.8) <= 1 / FPS


def test_a_morph_reaches_its_value_and_the_final_key_is_evaluated():
    engine, tracks, _ = bake(sequence(key("+500", 0, morph("ExpSmileOpen", 0.8))), seconds=1.0)
    track = tracks["Amber"]
    index = track.morph_names.index("ExpSmileOpen")
    assert track.morph_weights[track.frame_at(0.5), index] == pytest.approx(0.8, abs=1e-3)
    assert track.morph_weights[track.frame_at(0.25), index] == pytest.approx(0.4, abs=0.02)
    assert track.morph_weights[-1, index] == pytest.approx(0.8, abs=1e-3)  # no fade-out: it stays


def test_every_key_of_a_sequence_is_met_though_the_next_one_begins_between_frames():
    # the second key's segment begins at 0.5 s, on the pose there (the first key's value), not on
    # the frame before it: otherwise a flat hold would sag and the first key would never be shown
    keys = key("+500", 0, morph("ExpSmileOpen", 0.6)) + key("+1500", 0, morph("ExpSmileOpen", 0.6))
    engine, tracks, _ = bake(sequence(keys), seconds=2.0)
    track = tracks["Amber"]
    index = track.morph_names.index("ExpSmileOpen")
    held = track.morph_weights[track.frame_at(0.5) : track.frame_at(1.5) + 1, index]
    assert held == pytest.approx(0.6, abs=1e-3)


def test_exp3_runs_ahead_of_the_unwarped_sequence_in_its_first_quarter():
    move = key("+1000", 0, position("rarm", "rhand", "-0.25;-0.3;0.4"))
    engine, plain, _ = bake(sequence(move))
    _, warped, _ = bake(sequence(move, extra="  TIME_WARP:EXP;3\n"))
    start = hand(engine, plain["Amber"], 0.0)
    goal = np.array([-0.25, -0.3, 0.4])
    for t in (0.1, 0.2, 0.25):
        progress = [
            np.linalg.norm(hand(engine, tr["Amber"], t) - start) / np.linalg.norm(goal - start)
            for tr in (plain, warped)
        ]
        assert progress[1] > progress[0] + 0.02, (t, progress)
    assert np.linalg.norm(hand(engine, warped["Amber"], 1.0) - goal) < 0.01  # still on time


def test_fades_start_from_the_current_pose_and_return_to_the_underlying_one():
    engine, tracks, _ = bake(
        sequence(
            key("+600", 600, position("rarm", "rhand", "-0.25;-0.3;0.4")), extra="  FADE_IN:300\n  FADE_OUT:400\n"
        ),
        seconds=2.0,
    )
    track = tracks["Amber"]
    rest = engine.instance("Amber").character.rest_pose().rotation
    assert np.allclose(track.local_rotation[0], rest, atol=1e-6)
    assert np.allclose(np.abs(np.sum(track.local_rotation[-1] * rest, axis=-1)), 1.0, atol=1e-6)  # back at rest
    assert largest_step(track) < 6.0


def largest_step(track) -> float:
    q = track.local_rotation
    return float(np.degrees(2 * np.arccos(np.clip(np.abs(np.sum(q[1:] * q[:-1], axis=-1)), 0, 1))).max())


def test_asap_overrides_its_groups_leaves_the_others_and_hands_back_smoothly():
    base = sequence(
        key("+500", 3000, position("rarm", "rhand", "-0.2;-0.3;0.3"), position("larm", "lhand", "0.2;-0.3;0.3"))
    )
    engine = still_engine()
    engine.submit(base, "base.embr")
    first = engine.bake(1.0, FPS)["Amber"]
    interrupt = sequence(
        key("+400", 400, position("rarm", "rhand", "-0.35;-0.1;0.55")),
        start="asap",
        extra="  FADE_IN:200\n  FADE_OUT:300\n",
    )
    engine.submit(interrupt, "asap.embr")
    second = engine.bake(2.0, FPS)["Amber"]
    character = engine.instance("Amber").character
    right, left = character.joint("rhand"), character.joint("lhand")
    at = second.time[0]
    during = second.frame_at(at + 0.45)  # after the fade-in and the key, before the fade-out
    assert np.linalg.norm(second.world_position[during, right] - [-0.35, -0.1, 0.55]) < 0.01
    assert np.linalg.norm(second.world_position[during, left] - [0.2, -0.3, 0.3]) < 0.01  # untouched
    after = second.frame_at(at + 1.6)
    assert np.linalg.norm(second.world_position[after, right] - [-0.2, -0.3, 0.3]) < 0.01  # handed back
    assert largest_step(second) < 8.0 and largest_step(first) < 8.0


def test_a_hand_target_holds_while_another_sequence_bends_the_spine():
    hold = sequence(key("+500", 2500, position("rarm", "rhand", "-0.2;-0.3;0.35")))
    bend = sequence(key("+800", 800, position("spine", "spine4", "0.05;-0.08;0.36")), start="800")
    engine, tracks, _ = bake(hold, bend, seconds=3.0)
    track = tracks["Amber"]
    spine = engine.instance("Amber").character.joint("spine4")
    assert (
        np.linalg.norm(track.world_position[track.frame_at(1.8), spine] - track.world_position[0, spine]) > 0.03
    )  # the spine did bend
    for t in np.arange(0.5, 3.0, 0.1):
        assert np.linalg.norm(hand(engine, track, t) - [-0.2, -0.3, 0.35]) < 0.01, t


# -- rejection, feedback, reset, determinism ---------------------------------------------------------


def test_a_rejected_script_changes_nothing_in_a_running_engine():
    good = sequence(key("+500", 500, position("rarm", "rhand", "-0.2;-0.3;0.35"), morph("ExpSmileOpen", 0.5)))
    bad = [
        sequence(key("+300", 0, morph("ExpSmileOpn", 1.0))),
        sequence(key("+300", 0, position("rarms", "rhand", "0;0;0"))),
        good + sequence(key("+300", 0, position("rarm", "rhand", "0;0;0")), character="Bob"),
    ]
    clean, _, _ = bake(good, seconds=0.2)
    expected = clean.bake(1.5, FPS)["Amber"]
    for text in bad:
        engine, _, _ = bake(good, seconds=0.2)
        with pytest.raises(ScriptError) as caught:
            engine.submit(text, "bad.embr")
        assert "bad.embr:" in str(caught.value)
        track = engine.bake(1.5, FPS)["Amber"]
        assert np.array_equal(track.local_rotation, expected.local_rotation)
        assert np.array_equal(track.morph_weights, expected.morph_weights)
    message = str(caught.value)
    assert "unknown character 'Bob'" in message or "Bob" in message


def test_errors_name_the_closest_name_and_every_problem_at_once():
    text = sequence(key("+300", 0, morph("ExpSmileOpn", 1.0), position("rarms", "rhand", "0;0;0")))
    with pytest.raises(ScriptError) as caught:
        still_engine().submit(text, "two.embr")
    errors = [d for d in caught.value.diagnostics if d.severity == "error"]
    assert len(errors) == 2
    assert any("ExpSmileOpen" in d.message for d in errors) and any("rarm" in d.message for d in errors)


def test_a_constraint_kind_without_its_actuator_names_the_distribution():
    kernel = Kernel(
        Config.load(
            overrides=[("plugins.disable", ["embr-actuator-skeletal"], "test")], use_working_directory=False, environ={}
        )
    )
    engine = Engine(kernel)
    with pytest.raises(ScriptError, match="install embr-actuator-skeletal"):
        engine.submit(sequence(key("+300", 0, position("rarm", "rhand", "0;0;0"))), "s.embr")


def test_feedback_reports_every_key_pose_within_a_frame_on_every_constraint_kind():
    look = (
        "    BEGIN LOOK_AT_CONSTRAINT\n      BODY_GROUP:headNeck\n      TARGET:0.5;-1;0.8\n"
        "      FEEDBACK_ID:look\n    END\n"
    )
    shader = "    BEGIN SHADER\n      SHADER_KEY:blushing\n      SHADER_VALUE:1\n      FEEDBACK_ID:blush\n    END\n"
    text = "TIME_RESET\n" + sequence(
        key("+333", 0, look) + key("+777", 100, shader) + key("+1001", 0, morph("ExpSmileOpen", 0.3, "smile"))
    )
    _, _, log = bake(text)
    keys = [e for e in log.events if e.kind == "key"]
    assert [e.feedback_ids for e in keys] == [("look",), ("blush",), ("smile",)]
    assert all(0 <= e.actual - e.scheduled <= 1 / FPS + 1e-9 for e in keys)
    kinds = [e.kind for e in log.events]
    assert kinds[0] == "sequence-start" and kinds[-1] == "sequence-end"


def test_time_reset_cancels_running_sequences_and_restarts_the_clock():
    engine = still_engine()
    log = EventLog()
    engine.subscribe(log)
    engine.submit(sequence(key("5000", 0, position("rarm", "rhand", "-0.2;-0.3;0.35"))), "long.embr")
    engine.submit("BEGIN NUCLEUS\n  NUCLEUS_ID:1\n  POWER:0.5\nEND\n", "n.embr")
    engine.bake(1.0, FPS)
    assert engine.nuclei
    still = engine.pose().rotation.copy()
    engine.submit("TIME_RESET\n" + sequence(key("500", 0, morph("ExpSmileOpen", 0.5))), "reset.embr")
    assert not engine.nuclei and any(e.kind == "cancelled" for e in log.events)
    engine.bake(1.0, FPS)
    assert np.allclose(engine.pose().rotation, still)  # the arm stays where the reset found it
    smile = [e for e in log.events if e.kind == "key"][-1]
    assert smile.scheduled == pytest.approx(engine.offset + 0.5)


def test_the_same_script_and_seed_bake_the_same_track_bit_for_bit():
    text = sequence(key("+400", 200, position("rarm", "rhand", "-0.2;-0.3;0.35"), morph("ExpSmileOpen", 0.5)))
    first = bake(text, seconds=6.0, seed=3)[1]["Amber"]
    second = bake(text, seconds=6.0, seed=3)[1]["Amber"]
    other = bake(text, seconds=6.0, seed=4)[1]["Amber"]
    assert np.array_equal(first.local_rotation, second.local_rotation)
    assert np.array_equal(first.morph_weights, second.morph_weights)  # blinking included
    if "blinking" in Kernel().behaviours:  # the seed is what the random behaviours draw from
        assert not np.array_equal(first.morph_weights, other.morph_weights)


def test_two_instances_each_have_their_own_scheduler():
    scene = [
        InstanceSpec("Amber", "default", ("Alfonse",)),
        InstanceSpec("Bea", "default", (), Placement((1.0, 0.0, 0.0), 30.0)),
    ]
    engine = still_engine(scene=scene)
    engine.submit(
        sequence(key("+500", 0, morph("ExpSmileOpen", 1.0)), character="Bea")
        + sequence(key("+500", 0, position("larm", "lhand", "0.2;-0.3;0.35")), character="Alfonse"),
        "two",
    )
    tracks = engine.bake(1.0, FPS)
    amber, bea = tracks["Amber"], tracks["Bea"]
    smile = amber.morph_names.index("ExpSmileOpen")
    assert bea.morph_weights[-1, smile] == pytest.approx(1.0) and amber.morph_weights[-1, smile] == 0.0
    lhand = engine.instance("Bea").character.joint("lhand")
    assert np.linalg.norm(amber.world_position[-1, lhand] - [0.2, -0.3, 0.35]) < 0.01
    assert np.linalg.norm(bea.world_position[-1, lhand] - bea.world_position[0, lhand]) < 1e-6


def test_scripts_may_arrive_while_frames_are_made():
    engine = still_engine()
    engine.advance(0.0)
    engine.step(0.5)
    engine.submit(sequence(key("+300", 0, morph("ExpSmileOpen", 0.6)), start="asap"), "late.embr")
    for _ in range(30):
        engine.step(1 / FPS)
    assert engine.pose().named(Channel.MORPH)["ExpSmileOpen"] == pytest.approx(0.6)
    with pytest.raises(ValueError, match="time runs forward"):
        engine.advance(0.1)


def test_an_animation_plays_its_clip_time_scaled_to_its_time_point():
    text = (
        "BEGIN K_POSE_SEQUENCE\n  CHARACTER:Amber\n  START:0\n  BEGIN ANIMATION\n    TIME_POINT:+2000\n"
        "    ANIMATION_CLIP:idle2\n    BODY_GROUP:all\n  END\nEND\n"
    )
    engine, tracks, _ = bake(text, seconds=2.5)
    track = tracks["Amber"]
    character = engine.instance("Amber").character
    clip = character.clip("idle2")
    joints = [character.skeleton.index(n) for n in clip.joint_names if n in character.skeleton.joint_names]
    assert largest_step(track) < 5.0
    end_rotation, _, _ = clip.sample(clip.duration)
    columns = [i for i, n in enumerate(clip.joint_names) if n in character.skeleton.joint_names]
    final = track.local_rotation[track.frame_at(2.0), joints]
    assert np.allclose(np.abs(np.sum(final * end_rotation[columns], axis=-1)), 1.0, atol=1e-6)
    quarter_rotation, _, _ = clip.sample(clip.duration / 4)  # time-scaled: 2 s of script play the whole clip
    quarter = track.local_rotation[track.frame_at(0.5), joints]
    assert np.allclose(np.abs(np.sum(quarter * quarter_rotation[columns], axis=-1)), 1.0, atol=1e-6)


@pytest.mark.parametrize("method", ["linear", "slerp", "squad"])
def test_every_interpolation_method_meets_the_keys_on_time(method):
    keys = "".join(
        key(f"+{t}", 0, position("rarm", "rhand", target))
        for t, target in ((500, "-0.2;-0.3;0.3"), (1000, "-0.3;-0.2;0.5"), (1500, "-0.2;-0.3;0.22"))
    )
    engine, tracks, _ = bake(sequence(keys, extra=f"  INTERPOLATION:{method}\n"), seconds=1.6)
    for t, target in ((0.5, (-0.2, -0.3, 0.3)), (1.0, (-0.3, -0.2, 0.5)), (1.5, (-0.2, -0.3, 0.22))):
        assert np.linalg.norm(hand(engine, tracks["Amber"], t) - target) < 0.01, (method, t)


def test_a_scene_of_two_instances_comes_from_embr_toml(tmp_path):
    config = tmp_path / "embr.toml"
    config.write_text(
        '[scene.Amber]\ncharacter = "default"\n\n[scene.Max]\ncharacter = "default"\n'
        "position = [1.2, 0.0, 0.0]\nheading = -20\n"
    )
    engine = Engine(Kernel(Config.load(config, environ={})))
    assert sorted(engine.instances) == ["Amber", "Max"]
    assert engine.instance("Max").spec.placement.position == (1.2, 0.0, 0.0)
    assert engine.instance("Alfonse").name == "Amber"  # the package's other names go to the first
    with pytest.raises(Exception, match="unknown scene option 'colour'"):
        bad = tmp_path / "bad.toml"
        bad.write_text('[scene.Amber]\ncolour = "red"\n')
        Config.load(bad, environ={})
