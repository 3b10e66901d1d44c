"""The default character: agent-space placement, names, poses, morphs, masks, joint frames."""

import importlib.util

import numpy as np
import pytest

from embr_kernel import Kernel
from embr_kernel.assets.bvh import read_bvh
from embr_kernel.assets.embr_names import missing_names
from embr_kernel.assets.retarget import pose_from_bvh
from embr_kernel.core import quaternion

from .conftest import run_embr

pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")


@pytest.fixture(scope="module")
def amber():
    return Kernel().character("Amber")


def world(character, pose=None):
    pose = pose or character.rest_pose()
    return character.skeleton.world(pose.rotation)


def test_it_answers_to_the_original_names():
    kernel = Kernel()
    assert kernel.character("Amber") is kernel.character("Alfonse") is kernel.character()
    assert kernel.characters.resolve("Amber").alias


def test_rest_pose_follows_agent_space(amber):
    positions, _ = world(amber)
    at = {n: positions[amber.joint(n)] for n in ("spine1", "head", "headEnd", "leyeEnd", "lhand", "rhand", "lhumerus")}
    assert at["head"][2] > at["spine1"][2] + 0.5  # head above the pelvis on +Z
    assert at["headEnd"][1] < at["head"][1] - 0.05 and at["leyeEnd"][1] < at["head"][1]  # facing -Y
    assert at["lhand"][0] > 0.1 and at["rhand"][0] < -0.1  # left hand on +X
    assert abs(at["spine1"][0]) < 1e-6 and abs(at["spine1"][2]) < 0.15  # origin at the pelvis
    tip = positions[amber.joint("3Dist.Left")]
    arm = np.linalg.norm(at["lhumerus"] - at["lhand"]) + np.linalg.norm(at["lhand"] - tip)
    assert 0.5 < arm < 0.8


def test_hands_hang_where_the_original_rest_targets_put_them(amber):
    positions, _ = world(amber)
    for hand, target in (("lhand", (0.25, 0, 0)), ("rhand", (-0.25, 0, 0))):
        assert np.linalg.norm(positions[amber.joint(hand)] - target) < 0.1
        assert positions[amber.joint(hand)][2] < positions[amber.joint("lhumerus")][2] - 0.4
    chest = positions[amber.joint("spine4")][2]
    assert 0.3 <= chest <= 0.5


def test_every_name_the_original_scripts_use_resolves(amber):
    assert missing_names(amber) == {
        "required": {k: [] for k in missing_names(amber)["required"]},
        "used": {k: [] for k in missing_names(amber)["used"]},
    }
    result = run_embr("character", "check", "Amber")
    assert result.returncode == 0 and "every EMBR name" in result.stdout


def test_parameters_shaders_and_masks(amber):
    assert amber.autonomous_defaults["breathingFrequency"] == 0.35
    assert amber.autonomous_defaults["breathingAmplitude"] == 0.1
    assert amber.autonomous_defaults["blinkIntensity"] == 1.0 and amber.autonomous_defaults["blinkProbability"] == 4000
    shaders = {s.name: s for s in amber.shaders}
    assert shaders["blushing"].region == "cheeks" and shaders["paling"].region == "face"
    mesh = amber.mesh
    cheeks = mesh.masks["cheeks"]
    near = mesh.positions[cheeks > 0.5]
    assert len(near) > 20 and np.all(near[:, 2] > 0.6) and np.all(near[:, 1] < -0.05)  # on the face, in front
    assert mesh.masks["face"].max() == pytest.approx(1, abs=0.05)


def test_logical_morphs_mix_the_face_units(amber):
    matrix = amber.morph_matrix()
    smile = matrix[amber.morph("ExpSmileOpen")]
    names = amber.mesh.morph_names
    assert smile[names.index("mouthSmileLeft")] > 0.5 and smile[names.index("jawOpen")] > 0
    blink = amber.mesh.morph_deltas[names.index("eyeBlinkLeft")]
    moved = amber.mesh.positions[np.linalg.norm(blink, axis=1) > 0.002]
    assert len(moved) > 100 and np.mean(moved[:, 0]) > 0.01  # the left eyelid is on +X
    assert "inspire" in names and np.linalg.norm(amber.mesh.morph_deltas[names.index("inspire")], axis=1).max() > 0.005


def test_breathing_compound_is_inspire_then_its_reverse(amber):
    breathing = amber.clip("breathing")
    values = [breathing.sample(t)[2][0] for t in np.linspace(0, breathing.duration, 9)]
    assert values[0] == pytest.approx(0) and values[4] == pytest.approx(1) and values[-1] == pytest.approx(0)


def fingertip_distances(character, pose):
    positions, rotations = character.skeleton.world(pose.rotation)
    hand = character.joint("lhand")
    frame = quaternion.to_matrix(quaternion.multiply(rotations[hand], character.embr_frame(hand)))
    palm = (positions[hand] + positions[character.joint("3Mcp.Left")]) / 2 - frame[:, 2] * 0.02
    tips = []
    for finger in range(1, 6):
        joint = character.joint(f"{finger}Prox.Left" if finger == 1 else f"{finger}Dist.Left")
        tips.append(positions[joint] + quaternion.rotate(rotations[joint], [0, 0.02, 0]))
    return np.linalg.norm(np.array(tips) - palm, axis=1)


def test_the_fist_curls_every_finger(amber):
    rest = fingertip_distances(amber, amber.rest_pose())
    pose = amber.rest_pose()
    amber.apply(pose, amber.pose("hands_fist"))
    assert np.all(fingertip_distances(amber, pose) < rest - 0.01)


def test_a_corpus_fist_retargeted_onto_the_character_curls_every_finger(amber, shared):
    fist = pose_from_bvh(read_bvh(shared / "corpus/embr/bvh/hands_fist.bvh"), amber, "fist")
    pose = amber.rest_pose()
    amber.apply(pose, fist, amber.group("lhand").joints)
    assert np.all(fingertip_distances(amber, pose) < fingertip_distances(amber, amber.rest_pose()) - 0.01)


def test_the_corpus_neutral_pose_retargets_to_hanging_arms(amber, shared):
    neutral = pose_from_bvh(read_bvh(shared / "corpus/embr/bvh/poseNeutral.bvh"), amber, "poseNeutral")
    pose = amber.rest_pose()
    amber.apply(pose, neutral, [amber.joint(n) for n in ("lclavicle", "lhumerus", "lradius", "lhand")])
    positions, _ = world(amber, pose)
    assert positions[amber.joint("lhand")][2] < positions[amber.joint("lhumerus")][2] - 0.35


def test_pointing_the_character_at_a_bvh_folder(shared, tmp_path):
    (tmp_path / "embr.toml").write_text(f'[characters.default]\nposes = ["{shared / "corpus/embr/bvh"}"]\n')
    result = run_embr("character", "info", "Amber", "--json", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    import json

    poses = json.loads(result.stdout)["poses"]
    assert "hands_ASL_A" in poses and "hands_DGS_SCH" in poses and "neutral" in poses


def test_embr_frames_follow_the_original_convention(amber):
    _, rotations = world(amber)

    def axes(name):
        j = amber.joint(name)
        return quaternion.to_matrix(quaternion.multiply(rotations[j], amber.embr_frame(j)))

    spine = axes("spine4")
    assert spine[:, 0] @ [1, 0, 0] > 0.95 and spine[:, 1] @ [0, 0, 1] > 0.95 and spine[:, 2] @ [0, -1, 0] > 0.95
    for side, lateral in (("l", 1), ("r", -1)):
        hand = axes(f"{side}hand")
        assert hand[:, 1] @ [0, 0, -1] > 0.8  # +Y down the hanging hand
        assert hand[:, 2] @ [lateral, 0, 0] > 0.7  # +Z the back of the hand, outward; -Z the palm, toward the thigh
    eye = axes("leye")
    assert eye[:, 1] @ [0, -1, 0] > 0.95 and eye[:, 2] @ [0, 0, 1] > 0.95


def test_embr_demos_work_is_a_plain_function(monkeypatch, tmp_path):
    import embr_character_default

    import embr_kernel.cli

    performed = []
    monkeypatch.setattr(embr_kernel.cli, "perform_to_file", lambda *a, **k: performed.append(("file", a, k)))
    monkeypatch.setattr(embr_kernel.cli, "perform_live", lambda *a, **k: performed.append(("live", a, k)))
    monkeypatch.setattr(embr_kernel.cli, "current_kernel", Kernel)  # (the running command's, as embr demo has)
    embr_character_default.demo(tmp_path / "demo.gif")
    embr_character_default.demo(live=True)
    demo = embr_character_default.DEMO
    speaking = [embr_character_default.GREETING] if importlib.util.find_spec("embr_speech_espeak") else []
    assert performed == [
        ("file", (demo, tmp_path / "demo.gif"), {"character": "default", "also": speaking}),
        ("live", (demo,), {"character": "default", "also": speaking}),
    ]
