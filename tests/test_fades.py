"""Fades never hide a key: FADE_IN is in by the first key pose, FADE_OUT follows the last one's hold."""

import numpy as np
import pytest

from embr_kernel import Config, Kernel
from embr_kernel.engine import Engine, EventLog
from embr_kernel.engine.baking import SETTLE

pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")
pytest.importorskip("embr_actuator_skeletal", reason="embr-actuator-skeletal is not installed")
pytest.importorskip("embr_frontend_embrscript", reason="embr-frontend-embrscript is not installed")

FPS = 60.0
MOVING = ("breathing", "idle", "saccades", "gaze")  # off: the scripted motion is measured exactly


def still_engine() -> Engine:
    config = Config.load(
        use_working_directory=False,
        environ={},
        overrides=[(f"behaviours.{name}.enabled", False, "test") for name in MOVING],
    )
    return Engine(Kernel(config))


def key(time_point: str, hold: int, *constraints: str) -> str:
    return f"  BEGIN K_POSE\n    TIME_POINT:{time_point}\n    HOLD:{hold}\n" + "".join(constraints) + "  END\n"


def smile(value: float) -> str:
    return f"    BEGIN MORPH_TARGET\n      MORPH_KEY:ExpSmileOpen\n      MORPH_VALUE:{value}\n    END\n"


def right_hand(target: str) -> str:
    return f"    BEGIN POSITION_CONSTRAINT\n      BODY_GROUP:rarm\n      JOINT:rhand\n      TARGET:{target}\n    END\n"


def test_keys_at_a_faded_sequences_first_and_last_time_points_are_reached_then_it_fades_back():
    first, last = (-0.22, -0.28, 0.3), (-0.3, -0.2, 0.45)
    script = (
        "BEGIN K_POSE_SEQUENCE\n  CHARACTER:Amber\n  START:0\n  FADE_IN:300\n  FADE_OUT:400\n"
        + key("+100", 0, smile(0.8), right_hand(";".join(map(str, first))))  # before FADE_IN would be over
        + key("+600", 200, smile(0.3), right_hand(";".join(map(str, last))))
        + "END\n"
    )
    engine = still_engine()
    log = EventLog()
    engine.subscribe(log)
    engine.submit(script, "faded.embr")
    assert engine.busy_until() == pytest.approx(1.2)  # the last key's hold ends at 0.8 s, then 400 ms of fade
    track = engine.bake(None, FPS)["Amber"]
    assert track.time[-1] == pytest.approx(1.2 + SETTLE)  # the default bake follows the new end
    character = engine.instance("Amber").character
    smiles = track.morph_weights[:, track.morph_names.index("ExpSmileOpen")]
    hands = track.world_position[:, character.joint("rhand")]
    for t, value, target in ((0.1, 0.8, first), (0.6, 0.3, last), (0.8, 0.3, last)):
        frame = track.frame_at(t)
        assert smiles[frame] == pytest.approx(value, abs=1e-3), t
        assert np.linalg.norm(hands[frame] - target) < 0.01, t
    assert smiles[track.frame_at(1.0)] == pytest.approx(0.15, abs=1e-3)  # half way through the fade-out
    rest = character.rest_pose()
    after = track.frame_at(1.2)
    assert smiles[after] == pytest.approx(0.0, abs=1e-9)  # back on what is underneath: the rest pose
    assert np.allclose(np.abs(np.sum(track.local_rotation[after] * rest.rotation, axis=-1)), 1.0, atol=1e-6)
    ends = [e.scheduled for e in log.events if e.kind == "sequence-end"]
    assert ends == [pytest.approx(1.2)]


#: The corpus scripts that end with FADE_OUT:200 and a key at their last time point, with what the
#: last key's hands aim at (left out: tree's left hand, across the body beyond the arm's reach).
ENDINGS = {
    "circle": {"rhand": (-0.025, -0.3, 0.7), "lhand": (0.025, -0.3, 0.7)},
    "tree": {"rhand": (-0.25, -0.25, 0.5)},
    "testInverseKinematics": {"rhand": (-0.3, 0.0, 0.5), "lhand": (0.3, 0.0, 0.5)},
}


@pytest.mark.parametrize("name", sorted(ENDINGS))
def test_corpus_scripts_fading_out_after_their_last_key_reach_it(shared, name):
    path = shared / f"corpus/embr/scripts/Amber/{name}.embr"
    engine = still_engine()
    log = EventLog()
    engine.subscribe(log)
    engine.submit(path.read_text(), str(path))
    track = engine.bake(None, 30.0)["Amber"]
    last = max(e.scheduled for e in log.events if e.kind == "key")
    (end,) = [e.scheduled for e in log.events if e.kind == "sequence-end"]
    assert end == pytest.approx(last + 0.2)
    character = engine.instance("Amber").character
    for joint, target in ENDINGS[name].items():
        reached = track.world_position[track.frame_at(last), character.joint(joint)]
        assert np.linalg.norm(reached - target) < 0.03, joint
    rest = character.rest_pose().rotation  # faded back to what is underneath: nothing
    assert np.allclose(np.abs(np.sum(track.local_rotation[track.frame_at(end)] * rest, axis=-1)), 1.0, atol=1e-6)
