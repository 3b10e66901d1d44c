"""BML compiled for the body that performs it: the same block, on the default character and on a
skeleton-only one of other proportions (1.3 times its size, its arms 1.2 times longer still), looks
and points at its target from that body; its facts (eyes, shoulders, arm length, morph ranges) are
read off the character."""

import attrs
import numpy as np
import pytest

from embr_kernel.core import quaternion

bml = pytest.importorskip("embr_frontend_bml", reason="embr-frontend-bml is not installed")
pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")
pytest.importorskip("embr_kinematics", reason="embr-kinematics is not installed")

from embr_frontend_bml.behaviours.pointing import REACH
from embr_frontend_bml.body import REFERENCE, Body
from embr_frontend_bml.compile import compile_block
from embr_frontend_bml.context import CompileContext

NS = 'xmlns="http://www.bml-initiative.org/bml/bml-1.0"'
LAMP = (-0.45, -1.3, 1.05)  # agent space: ahead, to the character's right, above its shoulders
BLOCK = (
    f'<bml {NS} id="b1">'
    '<gaze id="g1" target="lamp" influence="HEAD" start="0" ready="0.6" relax="2.4" end="2.8"/>'
    '<pointing id="p1" target="lamp" start="0.2" ready="0.7" strokeStart="0.9" stroke="1.2" strokeEnd="1.8" '
    'relax="2.0" end="2.6"/></bml>'
)
STROKE = 1.2  # seconds: the head on the lamp (since ready), the eyes and the index finger reach it
FPS = 60
SIZE, ARMS = 1.3, 1.2


@pytest.fixture(scope="module")
def kernel():
    from embr_kernel import Config, Kernel

    still = [(f"behaviours.{n}.enabled", False, "test") for n in ("breathing", "idle", "saccades", "gaze", "blinking")]
    return Kernel(Config.load(use_working_directory=False, environ={}, overrides=still))


@pytest.fixture(scope="module")
def default(kernel):
    return kernel.character("default")


@pytest.fixture(scope="module")
def tall(default):
    """The default skeleton with every bone :data:`SIZE` times as long, and the arms' below the
    shoulder :data:`ARMS` times longer again; no mesh."""
    skeleton = default.skeleton
    shoulders = {default.joint("rhumerus"), default.joint("lhumerus")}

    def in_arm(j: int) -> bool:  # strictly below a shoulder
        parent = skeleton.parents[j]
        return parent >= 0 and (parent in shoulders or in_arm(parent))

    factor = np.array([SIZE * (ARMS if in_arm(j) else 1.0) for j in range(len(skeleton))])
    scaled = attrs.evolve(skeleton, rest_translation=skeleton.rest_translation * factor[:, None])
    return attrs.evolve(default, name="tall", skeleton=scaled, mesh=None)


def at_stroke(kernel, character, compiled_for: Body | None = None):
    """The character's pose (agent-space positions and rotations) at the pointing's stroke, the
    block submitted through a BMLRealizer (or, with ``compiled_for``, compiled for that body)."""
    from embr_kernel.engine import Engine
    from embr_kernel.engine.scene import InstanceSpec

    engine = Engine(kernel, scene=[InstanceSpec("Performer", character.name)], characters={character.name: character})
    if compiled_for is None:
        assert bml.BMLRealizer(engine, targets={"lamp": LAMP}).submit(BLOCK, "bodies.xml") == []
    else:
        (solved,), _ = bml.solve_text(BLOCK, "bodies.xml")
        engine.submit_description(
            compile_block(CompileContext(solved, bml.default_lexicon(), "Performer", compiled_for, {"lamp": LAMP}))[0]
        )
    for frame in range(round(STROKE * FPS) + 1):
        engine.advance(frame / FPS)
    pose = engine.instances["Performer"].pose
    return character.skeleton.world(pose.rotation, pose.translation)


def degrees(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.degrees(np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1.0, 1.0))))


def misses(character, posed, joint: str) -> float:
    """Degrees between where ``joint``'s EMBR +Y points (a look-at lever, the hand's index finger)
    and the lamp, from that joint."""
    position, rotation = posed
    j = character.joint(joint)
    along = quaternion.rotate(quaternion.multiply(rotation[j], character.embr_frame(j)), [0.0, 1.0, 0.0])
    return degrees(along, np.subtract(LAMP, position[j]))


def test_the_body_is_measured_on_the_character(default, tall):
    body, other = Body.of(default), Body.of(tall)
    rest = default.rest_pose()
    world = default.skeleton.world(rest.rotation, rest.translation)[0]
    assert body.shoulders[0] == pytest.approx(tuple(world[default.joint("rhumerus")]))
    assert body.eyes == pytest.approx(
        tuple((world[default.joint("leye")] + world[default.joint("reye")]) / 2), abs=1e-6
    )
    assert other.eyes == pytest.approx(tuple(np.multiply(body.eyes, SIZE)), abs=1e-5)
    assert other.shoulders[1] == pytest.approx(tuple(np.multiply(body.shoulders[1], SIZE)))
    assert other.arm == pytest.approx(body.arm * SIZE * ARMS)
    assert (body.rest_pose, body.viseme) == (default.rest_pose_name, "Phonaah")


@pytest.mark.parametrize("which", ["default", "tall"])
def test_gaze_and_pointing_aim_at_the_target_from_the_body_that_performs_them(kernel, default, tall, which):
    character = {"default": default, "tall": tall}[which]
    posed = at_stroke(kernel, character)
    position = posed[0]
    shoulder, wrist = position[character.joint("rhumerus")], position[character.joint("rhand")]
    assert misses(character, posed, "headEnd") < 2.0  # the gaze (HEAD: headNeck)
    assert max(misses(character, posed, eye) for eye in ("leyeEnd", "reyeEnd")) < 2.0  # the pointing's eyes
    assert degrees(wrist - shoulder, np.subtract(LAMP, shoulder)) < 2.0  # the hand on the line from its shoulder
    assert misses(character, posed, "rhand") < 2.0  # the index finger along it
    assert np.linalg.norm(wrist - shoulder) == pytest.approx(REACH * Body.of(character).ratio, abs=0.01)  # reached


def test_compiled_for_another_body_the_hand_points_from_the_wrong_shoulder(kernel, tall):
    position = at_stroke(kernel, tall, compiled_for=REFERENCE)[0]
    shoulder, wrist = position[tall.joint("rhumerus")], position[tall.joint("rhand")]
    assert degrees(wrist - shoulder, np.subtract(LAMP, shoulder)) > 5.0  # what reading the body prevents


def test_face_weights_stay_in_the_characters_morph_ranges(default):
    narrow = attrs.evolve(
        default, morphs=tuple(attrs.evolve(m, maximum=0.5) if m.name == "ExpSmileOpen" else m for m in default.morphs)
    )
    (solved,), _ = bml.solve_text(f'<bml {NS} id="b1"><faceLexeme id="f1" lexeme="happy" amount="1"/></bml>', "f.xml")
    for character, smile in ((default, 0.8), (narrow, 0.5)):  # the lexicon gives 0.8
        script, _ = compile_block(CompileContext(solved, bml.default_lexicon(), "Performer", Body.of(character)))
        peak = script.sequences[0].elements[0]  # attackPeak
        assert {c.morph: c.value for c in peak.constraints} == {
            "ExpSmileOpen": smile,
            "cheekSquintLeft": 0.3,
            "cheekSquintRight": 0.3,
        }
