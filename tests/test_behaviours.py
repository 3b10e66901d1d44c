"""Autonomous behaviours in the engine on the default character: breathing, blinking, saccades,
idle motion, gaze reflexes, configuration-defined and event-based behaviours, stillness."""

import math
from itertools import pairwise

import numpy as np
import pytest
from scipy import stats

from embr_kernel import Channel, Config, Kernel
from embr_kernel.contracts.segment import Segment
from embr_kernel.core import quaternion
from embr_kernel.engine import Engine, InstanceSpec

pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")
pytest.importorskip("embr_frontend_embrscript", reason="embr-frontend-embrscript is not installed")
breathing = pytest.importorskip("embr_autonomous_breathing", reason="embr-autonomous-breathing is not installed")
saccades = pytest.importorskip("embr_autonomous_saccades", reason="embr-autonomous-saccades is not installed")
pytest.importorskip("embr_autonomous_gaze", reason="embr-autonomous-gaze is not installed")
pytest.importorskip("embr_autonomous_idle", reason="embr-autonomous-idle is not installed")

FPS = 60.0
MOVING_PLUGINS = ("breathing", "idle", "saccades", "gaze", "blinking")


def engine_with(*off: str, seed: int = 0, **kwargs) -> Engine:
    config = Config.load(
        use_working_directory=False,
        environ={},
        overrides=[(f"behaviours.{name}.enabled", False, "test") for name in off],
    )
    return Engine(Kernel(config), seed=seed, **kwargs)


def parameter_key(at: str, hold: int, **values) -> str:
    body = "".join(
        f"    BEGIN AUTONOMOUS_BEHAVIOR\n      BEHAVIOR_KEY:{k}\n      BEHAVIOR_VALUE:{v}\n    END\n"
        for k, v in values.items()
    )
    return f"  BEGIN K_POSE\n    TIME_POINT:{at}\n    HOLD:{hold}\n{body}  END\n"


def sequence(*keys: str) -> str:
    return "BEGIN K_POSE_SEQUENCE\n  CHARACTER:Amber\n  START:0\n" + "".join(keys) + "END\n"


def periods(signal: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Times between successive upward crossings of the signal's mid level."""
    middle = (signal.max() + signal.min()) / 2
    up = np.flatnonzero((signal[1:] >= middle) & (signal[:-1] < middle))
    return np.diff(times[up])


def morph(track, name):
    return track.morph_weights[:, track.morph_names.index(name)]


@pytest.fixture(scope="module")
def minute():
    """A minute of an empty script, for the statistics of breathing, blinks, saccades and idle
    motion: at 30 fps (half the work of FPS), still 6 frames per 0.2 s blink."""
    engine = Engine(seed=11)
    return engine, engine.bake(60.0, 30.0)["Amber"]


# -- breathing -------------------------------------------------------------------------------------


def test_the_breathing_period_is_one_over_the_frequency(minute):
    _, track = minute
    measured = periods(morph(track, "inspire"), track.time)
    assert abs(np.median(measured) - 1 / 0.35) < 0.05 / 0.35
    chest = track.local_rotation[:, track.joint_names.index("spine01")]
    turned = 2 * np.degrees(np.arccos(np.clip(np.abs(chest @ chest[0]), 0, 1)))
    assert abs(np.median(periods(turned, track.time)) - 1 / 0.35) < 0.05 / 0.35  # the chest too


def test_ramping_the_frequency_halves_the_period_without_a_jump():
    engine = engine_with()
    engine.submit(sequence(parameter_key("+2000", 0, breathingFrequency=0.7)), "faster.embr")
    track = engine.bake(32.0, FPS)["Amber"]
    after = track.time > 4.0
    assert abs(np.median(periods(morph(track, "inspire")[after], track.time[after])) - 1 / 0.7) < 0.05 / 0.7
    frequency = track.autonomous_values[:, track.autonomous_names.index("breathingFrequency")]
    assert frequency[track.frame_at(1.0)] == pytest.approx(0.35 + 0.35 / 2, abs=0.01)  # a linear ramp
    assert np.abs(np.diff(morph(track, "inspire"))).max() < 0.02  # the phase stays continuous


def test_breathing_goes_on_under_a_gesture():
    engine = engine_with("idle", "saccades", "gaze")
    engine.submit(
        "BEGIN K_POSE_SEQUENCE\n  CHARACTER:Amber\n  START:0\n  BEGIN K_POSE\n    TIME_POINT:+500\n"
        "    HOLD:8000\n    BEGIN POSITION_CONSTRAINT\n      BODY_GROUP:rarm\n      JOINT:rhand\n"
        "      TARGET:-0.22;-0.25;0.35\n    END\n  END\nEND\n",
        "reach.embr",
    )
    track = engine.bake(8.0, FPS)["Amber"]
    held = track.time > 1.0
    chest = track.local_rotation[held, track.joint_names.index("spine01")]
    assert np.degrees(2 * np.arccos(np.clip(np.abs(chest @ chest[0]), 0, 1))).max() > 0.3  # still breathing
    hand = track.world_position[held, engine.instance("Amber").character.joint("rhand")]
    assert np.linalg.norm(hand - [-0.22, -0.25, 0.35], axis=1).max() < 0.004  # the hand holds its target


def test_the_corpus_script_ramping_breathing_bakes_and_the_parameters_follow(shared):
    path = shared / "corpus/embr/scripts/Amber/testAutonomousBehavior.embr"
    engine = engine_with()
    engine.submit(path.read_text(), str(path))
    track = engine.bake(None, FPS)["Amber"]
    names = track.autonomous_names
    frequency = track.autonomous_values[:, names.index("breathingFrequency")]
    amplitude = track.autonomous_values[:, names.index("breathingAmplitude")]
    # keys at 3, 6 (held to 8) and 10 s; the sequence fades out over its last 200 ms, back to the defaults
    for t, f, a in ((3.0, 0.4, 0.3), (6.0, 1.2, 1.0), (8.0, 1.2, 1.0), (9.75, 0.5, 0.3875), (10.5, 0.35, 0.1)):
        assert frequency[track.frame_at(t)] == pytest.approx(f, abs=0.02), t
        assert amplitude[track.frame_at(t)] == pytest.approx(a, abs=0.03), t
    fast = (track.time > 6.2) & (track.time < 8.0)
    assert morph(track, "inspire")[fast].max() > 2 * morph(track, "inspire")[track.time < 2.5].max()  # deeper


# -- blinking --------------------------------------------------------------------------------------


def blink_count(closure):
    closed = closure > 0.5
    return int(np.sum(closed[1:] & ~closed[:-1]))


def test_a_minute_of_an_empty_script_blinks_as_often_as_the_timing_model_says(minute):
    pytest.importorskip("embr_autonomous_blinking", reason="embr-autonomous-blinking is not installed")
    # 0.2 s blinks with gaps uniform in [0, 4] s: a renewal process of mean 2.2 s, variance 16/12.
    _, track = minute
    mean, variance = 2.2, 16 / 12
    expected, sd = 60 / mean, math.sqrt(60 * variance / mean**3)
    assert abs(blink_count(morph(track, "ModBlinkLeft")) - expected) < 4 * sd
    assert np.array_equal(morph(track, "ModBlinkLeft"), morph(track, "ModBlinkRight"))


def test_a_script_driving_the_eyelids_wins_over_blinking_and_blinking_resumes():
    pytest.importorskip("embr_autonomous_blinking", reason="embr-autonomous-blinking is not installed")
    engine = engine_with(seed=2)
    engine.set_parameter("blinkProbability", 300.0)  # blink often
    script = sequence(
        "  BEGIN K_POSE\n    TIME_POINT:+1000\n    HOLD:3000\n    BEGIN MORPH_TARGET\n"
        "      MORPH_KEY:ModBlinkLeft\n      MORPH_VALUE:0.4\n    END\n  END\n"
    )
    engine.submit(script, "lids.embr")
    track = engine.bake(8.0, FPS)["Amber"]
    left = morph(track, "ModBlinkLeft")
    during = (track.time >= 1.0) & (track.time <= 4.0)
    assert np.allclose(left[during], 0.4, atol=1e-9)  # exactly the script
    assert blink_count(morph(track, "ModBlinkRight")[during]) >= 3  # the other eye kept blinking
    assert blink_count(left[track.time > 4.2]) >= 3  # and this one blinks again after


# -- stillness, determinism, switching -------------------------------------------------------------


def test_idle_intensity_zero_gives_a_perfectly_still_character():
    engine = engine_with(seed=5)
    engine.submit(sequence(parameter_key("+300", 0, idleIntensity=0)), "still.embr")
    track = engine.bake(20.0, FPS)["Amber"]
    still = track.time >= 0.3
    for array in (track.local_rotation, track.local_translation, track.morph_weights):
        assert np.abs(array[still] - array[still][0]).max() < 1e-9
    assert np.abs(np.diff(track.local_rotation[~still], axis=0)).max() > 0  # it moved before


def test_the_same_seed_bakes_the_same_and_another_seed_differs():
    first, second, other = (Engine(seed=s).bake(10.0, FPS)["Amber"] for s in (3, 3, 4))
    assert np.array_equal(first.local_rotation, second.local_rotation)
    assert np.array_equal(first.morph_weights, second.morph_weights)
    assert not np.array_equal(first.local_rotation, other.local_rotation)


def test_behaviours_switch_on_and_off_by_config_and_at_run_time():
    engine = engine_with("idle")
    expected = {"blinking": True, "breathing": True, "gaze": True, "idle": False, "saccades": True, "startle": True}
    if "blinking" not in Kernel().behaviours:  # uninstalled: the rest still run
        del expected["blinking"]
    assert engine.behaviours() == expected
    engine.enable_behaviour("breathing", False)
    track = engine.bake(2.0, FPS)["Amber"]
    inspire = morph(track, "inspire")
    assert inspire[track.frame_at(0.4) :].max() == 0.0 and inspire[: track.frame_at(0.3)].max() > 0  # faded out
    with pytest.raises(Exception, match="unknown behaviour 'breath'.*did you mean 'breathing'"):
        engine.enable_behaviour("breath")


def test_an_instance_can_do_without_a_behaviour(tmp_path):
    config = tmp_path / "embr.toml"
    config.write_text('[scene.Amber]\ncharacter = "default"\ndisabled_behaviours = ["saccades", "idle"]\n')
    engine = Engine(Kernel(Config.load(config, environ={})))
    assert not engine.behaviours()["saccades"] and not engine.behaviours()["idle"]
    config.write_text('[scene.Amber]\ncharacter = "default"\ndisabled_behaviours = ["sacades"]\n')
    with pytest.raises(Exception, match="unknown behaviour 'sacades'"):
        Engine(Kernel(Config.load(config, environ={})))


# -- saccades --------------------------------------------------------------------------------------


def test_saccade_statistics_over_a_minute_match_the_documented_model(minute):
    engine, _ = minute
    made = engine.instance("Amber").scheduler.behaviours["saccades"].behaviour.history
    away = [s for s in made if not s.start.any()]  # each away saccade draws the amplitude
    assert len(away) > 20
    amplitudes = np.array([s.amplitude for s in away])
    # A = −6.9 ln(P / 15.7), P ~ U(0, 15], truncated at 15°: P(A ≤ a) ∝ 1 − 15.7/15 · e^(−a/6.9) from a₀
    a0 = -6.9 * math.log(15 / 15.7)
    top = 1 - 15.7 / 15 * math.exp(-saccades.MAX_AMPLITUDE / 6.9)
    assert amplitudes.min() >= a0 - 1e-9 and amplitudes.max() <= saccades.MAX_AMPLITUDE

    def model(a):
        return np.clip((1 - 15.7 / 15 * np.exp(-np.asarray(a) / 6.9)) / top, 0, 1)

    assert stats.kstest(amplitudes, model).pvalue > 0.01
    # fixations: gamma, shape 4, mean 1 s, from one saccade's end to the next's start
    gaps = np.array([b.time - (a.time + a.length) for a, b in pairwise(made)])
    assert (
        stats.kstest(gaps, stats.gamma(saccades.INTERVAL_SHAPE, scale=1.0 / saccades.INTERVAL_SHAPE).cdf).pvalue > 0.01
    )
    lengths = np.array([s.length for s in made])
    assert np.allclose(lengths, 0.021 + 0.0022 * np.array([s.amplitude for s in made]))


def look_at(target: str, at: str, hold: int) -> str:
    return (
        f"  BEGIN K_POSE\n    TIME_POINT:{at}\n    HOLD:{hold}\n    BEGIN LOOK_AT_CONSTRAINT\n"
        f"      BODY_GROUP:eyes\n      TARGET:{target}\n    END\n  END\n"
    )


def eye_speed(track, joint):
    q = track.local_rotation[:, joint]
    return np.degrees(2 * np.arccos(np.clip(np.abs(np.sum(q[1:] * q[:-1], axis=-1)), 0, 1))) * FPS


def test_no_saccade_starts_while_a_look_at_moves_the_eyes_and_pursuit_has_no_jumps():
    engine = engine_with("idle", seed=4)
    engine.set_parameter("saccadeInterval", 200.0)  # saccade often
    path = [(-0.6 + 0.12 * k, -1.5, 0.55) for k in range(11)]  # a target moving across, 0.2 s per step
    script = sequence(*(look_at(";".join(map(str, p)), f"+{1000 + 200 * k}", 0) for k, p in enumerate(path)))
    engine.submit(script, "pursuit.embr")
    track = engine.bake(5.0, FPS)["Amber"]
    made = engine.instance("Amber").scheduler.behaviours["saccades"].behaviour.history
    assert not [s for s in made if 0.05 < s.time < 3.0]  # the look-at moves the eyes from 0 to 3 s
    assert [s for s in made if s.time > 3.2]  # and saccades come back after
    eye = track.joint_names.index("eye.L")
    pursuit = (track.time[1:] > 1.1) & (track.time[1:] < 2.9)
    assert eye_speed(track, eye)[pursuit].max() < 60  # smooth: no saccadic velocity (~200°/s and up)


def test_the_vor_keeps_the_gaze_on_its_fixation_while_the_head_nods():
    engine = engine_with("idle", "saccades", "breathing")
    target = np.array([0.25, -1.2, 0.6])
    engine.submit(sequence(look_at(";".join(map(str, target)), "+600", 0)), "fixate.embr")
    engine.bake(1.5, FPS)
    character = engine.instance("Amber").character
    head = character.joint("head")
    nod = Segment([Nod(head, math.radians(12))], engine.time, engine.time + 0.4, 1.0, 0.0, 0.4)
    engine.instance("Amber").scheduler.add(nod, 99, 99)
    track = engine.bake(2.0, FPS)["Amber"]
    pitch = track.local_rotation[:, head]
    assert np.degrees(2 * np.arccos(np.clip(np.abs(pitch @ pitch[0]), 0, 1))).max() > 10  # the head did nod
    for eye in ("eye.L", "eye.R"):
        j = track.joint_names.index(eye)
        rest = character.rest_pose()
        _, rest_world = character.skeleton.world(rest.rotation, rest.translation)
        axis = quaternion.rotate(quaternion.conjugate(rest_world[j]), [0, -1, 0])
        gaze = quaternion.rotate(track.world_rotation[:, j], np.broadcast_to(axis, (track.frames, 3)))
        wanted = target - track.world_position[:, j]
        wanted /= np.linalg.norm(wanted, axis=1, keepdims=True)
        error = np.degrees(np.arccos(np.clip(np.sum(gaze * wanted, axis=1), -1, 1)))
        assert error.max() < 2.0, (eye, error.max())


class Nod:
    """A test actuator: the head pitches down by ``angle`` and back (sin²)."""

    channel, kinematic, depth = Channel.ROTATION, False, 0

    def __init__(self, joint: int, angle: float):
        self.indices, self.angle = np.array([joint]), angle

    def begin(self, pose):
        self.start = pose.rotation[self.indices].copy()

    def sample(self, u, pose):
        turn = np.array([math.sin(self.angle * u / 2), 0, 0, math.cos(self.angle * u / 2)])
        return quaternion.multiply(self.start, turn[None])


# -- idle motion -----------------------------------------------------------------------------------


def test_idle_motion_shifts_the_weight_with_the_feet_planted(minute):
    engine, track = minute
    character = engine.instance("Amber").character
    pelvis = track.world_position[:, 0]
    assert np.ptp(pelvis[:, 0]) > 0.01  # the hips drift sideways
    for foot in ("foot.L", "foot.R"):
        ankle = track.world_position[:, character.joint(foot)]
        assert np.linalg.norm(ankle - ankle[0], axis=1).max() < 0.002, foot
    head = track.local_rotation[:, character.joint("head")]
    assert 0.3 < np.degrees(2 * np.arccos(np.clip(np.abs(head @ head[0]), 0, 1))).max() < 8  # a gentle sway
    assert np.degrees(np.abs(np.diff(track.local_rotation[:, 1], axis=0))).max() < 1  # no jerk


# -- configuration-defined and event-based behaviours ----------------------------------------------


def test_an_event_fires_its_behaviour_within_one_frame():
    engine = engine_with()
    engine.bake(0.5, FPS)
    engine.trigger("startle")
    track = engine.bake(2.0, FPS)["Amber"]
    surprise = morph(track, "ExpSurprise")
    assert surprise[0] == 0.0 and surprise[1] > 0.05  # the next frame
    assert surprise.max() == pytest.approx(1.0, abs=0.02) and surprise[-1] == 0.0


def test_a_feedback_id_of_a_script_fires_an_event():
    engine = engine_with()
    script = sequence(
        "  BEGIN K_POSE\n    TIME_POINT:+500\n    HOLD:0\n    BEGIN MORPH_TARGET\n"
        "      MORPH_KEY:ExpSmileOpen\n      MORPH_VALUE:0.3\n      FEEDBACK_ID:startle\n    END\n  END\n"
    )
    engine.submit(script, "startle.embr")
    track = engine.bake(2.0, FPS)["Amber"]
    surprise = morph(track, "ExpSurprise")
    first = int(np.flatnonzero(surprise > 0)[0])
    assert abs(track.time[first] - 0.5) <= 1.5 / FPS


def test_the_linux_build_configuration_breathes_from_its_xml(shared):
    from embr_kernel.assets.bvh import read_bvh
    from embr_kernel.assets.embr_config import read_config
    from embr_kernel.assets.loader import build_character
    from embr_kernel.core.character import Mesh

    skeleton = read_bvh(shared / "corpus/embr/bvh/poseNeutral.bvh").skeleton()
    names = ("inspire", "ModBlinkLeft", "ModBlinkRight")
    mesh = Mesh(
        np.zeros((0, 3), np.float32),
        np.zeros((0, 3), np.float32),
        np.zeros((0, 3), np.uint32),
        np.zeros((0, 4), int),
        np.zeros((0, 4)),
        np.zeros((len(skeleton), 4, 4)),
        morph_names=names,
        morph_deltas=np.zeros((3, 0, 3), np.float32),
    )
    spec = read_config(shared / "corpus/embr/config/linuxBuild-characterConfiguration.xml")[0]
    character = build_character(spec, skeleton, mesh)
    engine = engine_with(scene=[InstanceSpec("Amber", "linux")], characters={"linux": character})
    assert "breathing" in engine.behaviours()
    notes = [e.message for e in engine.scheduled() if e.kind == "warning"]
    assert any("clip 'breathing'" in n for n in notes)  # its skeletal part's BVH is not in the corpus
    track = engine.bake(12.0, FPS)["Amber"]
    inspire = morph(track, "inspire")
    amplitude = character.autonomous_defaults["breathingAmplitude"]
    frequency = character.autonomous_defaults["breathingFrequency"]
    cycle = 1 / frequency
    for phase, value in ((0.0, 0.5), (0.25, 1.0), (0.75, 0.0), (0.5, 0.5)):  # the XML's morphKeys × α
        t = 2 * cycle + phase * cycle
        assert inspire[track.frame_at(t)] == pytest.approx(value * amplitude, abs=0.02 * max(amplitude, 0.1)), phase


def test_embr_behaviours_lists_each_with_its_parameters():
    from .conftest import run_embr

    result = run_embr("behaviours")
    assert result.returncode == 0, result.stderr
    assert "breathing: plugin embr-autonomous-breathing" in result.stdout
    assert "breathingFrequency = 0.35 Hz  [0, 3]" in result.stdout
    assert "startle: the character's configuration, event (startle); startleIntensity = 1" in result.stdout


def test_the_behaviour_listing_is_a_plain_function():
    from embr_kernel.cli.engine_commands import behaviour_lines

    lines = behaviour_lines(Engine(Kernel(Config.load(use_working_directory=False, environ={}))))
    assert lines[0].startswith("Amber (") and "  breathing: plugin embr-autonomous-breathing" in lines


def test_a_behaviour_that_raises_is_stopped_and_reported_never_fatal(fake_site):
    fake_site.add(
        "embr-broken-behaviour",
        """
        import embr_kernel as embr
        from embr_kernel import Parameter

        class Broken:
            def update(self, frame):
                if frame.time > 0.5:
                    raise ZeroDivisionError("oops")
                return []

        class BrokenType:
            name = "broken"
            parameters = (Parameter("brokenness", 1.0),)
            def create(self, character, rng, options):
                return Broken()

        @embr.hookimpl
        def register_behaviours(register):
            register(BrokenType())
    """,
    )
    from embr_kernel.engine import EventLog

    engine = Engine()
    log = EventLog()
    engine.subscribe(log)
    track = engine.bake(1.5, FPS)["Amber"]
    assert track.frames == 91 and "broken" not in engine.behaviours()
    (warning,) = [e for e in log.events if e.kind == "warning"]
    assert "behaviour 'broken' failed and was stopped: ZeroDivisionError('oops')" in warning.message


def test_a_behaviour_with_an_unknown_stage_is_left_out_with_a_warning(fake_site):
    fake_site.add(
        "embr-misstaged-behaviour",
        """
        import embr_kernel as embr

        class Glance:
            stage = "gase"
            def update(self, frame):
                return []

        class GlanceType:
            name = "glance"
            parameters = ()
            def create(self, character, rng, options):
                return Glance()

        @embr.hookimpl
        def register_behaviours(register):
            register(GlanceType())
    """,
    )
    from embr_kernel.engine import EventLog

    engine = Engine()
    log = EventLog()
    engine.subscribe(log)
    engine.step(0.1)
    assert "glance" not in engine.behaviours()
    (warning,) = [e for e in log.events if e.kind == "warning" and "glance" in e.message]
    assert "its stage is 'gase', not one of body, gaze" in warning.message


def test_a_configured_behaviour_plays_a_compound_clip_on_its_group():
    """The paper's compound animations (here sequential(idle2, reverse(idle2))) run through a
    configuration-defined periodic behaviour, as offsets on the group's joints, scaled by α."""
    import attrs

    from embr_kernel.core import animation
    from embr_kernel.core.character import BehaviourDefinition, SkeletalAnimation

    character = Kernel().character()
    clip = character.clips["idle2"]
    clips = animation.Library({name: (lambda n=name: character.clips[n]) for name in character.clips})
    clips.add("sway", animation.sequential([clip, animation.reverse(clip)], "sway"))  # the shared one stays as it is
    definition = BehaviourDefinition(
        "sway", "periodic", "swayFrequency", skeletal_animations=(SkeletalAnimation("sway", "spine", "swayWeight"),)
    )
    custom = attrs.evolve(
        character,
        behaviours=(definition,),
        clips=clips,
        autonomous_defaults={**character.autonomous_defaults, "swayFrequency": 0.25, "swayWeight": 1.0},
    )
    engine = engine_with(*MOVING_PLUGINS, scene=[InstanceSpec("Amber", "custom")], characters={"custom": custom})
    track = engine.bake(8.0, FPS)["Amber"]
    spine = [custom.joint(n) for n in ("spine05", "spine02")]
    turn = track.local_rotation[:, spine]
    angle = np.degrees(2 * np.arccos(np.clip(np.abs(np.sum(turn * turn[0], axis=-1)), 0, 1)))
    assert angle.max() > 0.5  # the clip moves the spine …
    assert np.abs(track.local_rotation[-1, spine] - track.local_rotation[0, spine]).max() < 0.02  # … and back, a cycle
    legs = custom.joint("upperleg01.L")
    assert np.allclose(track.local_rotation[:, legs], track.local_rotation[0, legs])  # only the group's joints
    engine.set_parameter("swayWeight", 0.0)
    still = engine.bake(1.0, FPS)["Amber"]
    assert np.allclose(still.local_rotation[:, spine], character.rest_pose().rotation[spine], atol=1e-9)
