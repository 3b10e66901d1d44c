"""BML on a running engine: markers for syncs that move nothing, preplanned blocks, the BMLA and
BMLT extensions, references across blocks, the scene's targets, plugins' extensions."""

import numpy as np
import pytest
from lxml import etree

from embr_kernel.core import description as d

bml = pytest.importorskip("embr_frontend_bml", reason="embr-frontend-bml is not installed")
pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")

NS = (
    'xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:bmla="http://www.asap-project.org/bmla" '
    'xmlns:bmlt="http://hmi.ewi.utwente.nl/bmlt"'
)
FPS = 60


def realizer(**targets):
    from embr_kernel import Config, Kernel
    from embr_kernel.engine import Engine

    off = [(f"behaviours.{n}.enabled", False, "test") for n in ("breathing", "idle", "saccades", "gaze", "blinking")]
    engine = Engine(Kernel(Config.load(use_working_directory=False, environ={}, overrides=off)))
    messages: list = []
    made = bml.BMLRealizer(engine, targets=targets or None)
    made.on_feedback(lambda text: messages.append(etree.fromstring(text)))
    return engine, made, messages


def run(engine, until: float) -> None:
    frame = round(engine.time * FPS)
    while frame / FPS <= until + 1e-9:
        engine.advance(frame / FPS)
        frame += 1


def run_out(engine) -> None:
    """Frames until nothing is scheduled any more (blocks started by others included)."""
    frame, idle = round(engine.time * FPS), 0
    while idle < 0.2 * FPS:
        engine.advance(frame / FPS)
        idle = idle + 1 if engine.busy_until() <= engine.time + 1e-9 else 0
        frame += 1


def syncs(messages) -> dict[str, float]:
    found = {}
    for m in messages:
        if etree.QName(m).localname == "syncPointProgress":
            assert m.get("id") not in found, f"{m.get('id')} reported twice"
            found[m.get("id")] = float(m.get("globalTime"))
    return found


def progress(messages, what):
    for m in messages:
        if etree.QName(m).localname == "blockProgress" and m.get("id") == what:
            return float(m.get("globalTime")), m.get("{http://www.asap-project.org/bmla}status")
    return None


def test_a_wait_reports_its_syncs_and_holds_its_block_open():
    engine, realizer_, messages = realizer()
    realizer_.submit(f'<bml {NS} id="b1"><head id="h1" lexeme="NOD"/><wait id="w1" start="0.5" end="2"/></bml>')
    run_out(engine)
    reached = syncs(messages)
    assert reached["b1:w1:start"] == pytest.approx(0.5, abs=1 / FPS) and reached["b1:w1:end"] == pytest.approx(2.0)
    assert progress(messages, "b1:end") == (pytest.approx(2.0), "DONE")  # after the wait, not the nod


def test_a_preplanned_block_stays_still_until_activated_then_meets_its_prediction():
    engine, realizer_, messages = realizer()
    realizer_.submit(f'<bml {NS} id="pre" bmla:preplan="true"><head id="h1" lexeme="NOD"/></bml>')
    rest = engine.pose().rotation.copy()
    run(engine, 1.0)
    assert engine.sequences() == 0 and np.allclose(engine.pose().rotation, rest)
    assert progress(messages, "pre:start") is None
    realizer_.submit(f'<bml {NS} id="go"><bmla:activate id="a1" target="pre" start="0.5"/></bml>')
    run_out(engine)
    predictions = [m for m in messages if etree.QName(m).localname == "predictionFeedback" and m[0].get("id") == "pre"]
    predicted = {f"pre:h1:{sync}": float(value) for sync, value in predictions[-1][1].attrib.items() if sync != "id"}
    reached = syncs(messages)
    assert progress(messages, "pre:start")[0] == pytest.approx(1.5, abs=1 / FPS)  # activated at go's 0.5 s
    for fid, at in predicted.items():
        assert abs(reached[fid] - at) <= 1 / FPS + 1e-4, fid
    assert progress(messages, "pre:end")[1] == "DONE"


def test_the_bmla_interrupt_behaviour_interrupts_at_its_start():
    engine, realizer_, messages = realizer()
    realizer_.submit(f'<bml {NS} id="long"><gesture id="g1" lexeme="WAVE" repetition="4"/></bml>')
    realizer_.submit(f'<bml {NS} id="stopper"><bmla:interrupt id="i1" target="long" start="0.5"/></bml>')
    run_out(engine)
    end, status = progress(messages, "long:end")  # at the interruption: the fade-out delays no feedback
    assert status == "INTERRUPTED" and end == pytest.approx(0.5, abs=1 / FPS + 1e-4)
    reached = syncs(messages)
    assert reached["long:g1:end"] == pytest.approx(end) and reached["stopper:i1:start"] == pytest.approx(0.5)


def test_emitters_set_the_autonomous_behaviours_parameters(shared):
    engine, realizer_, messages = realizer()
    path = shared / "corpus/bml/AsapExamples/bmlscripts/blink_and_breathe.xml"
    diagnostics = realizer_.submit(path.read_text(), str(path))
    assert not [x for x in diagnostics if "NOT_SUPPORTED" in x.message]
    run(engine, 0.2)
    names = engine.instance("Amber").character.layout.autonomous_names
    values = engine.pose().autonomous
    assert values[names.index("blinkProbability")] == pytest.approx(10_000.0)
    assert values[names.index("breathingFrequency")] == pytest.approx(0.1)


def test_a_parameter_value_change_ramps_a_declared_parameter_without_a_jump():
    engine, realizer_, messages = realizer()
    realizer_.submit(
        f'<bml {NS} id="b1"><bmla:parametervaluechange id="p1" paramId="breathingAmplitude" '
        'start="0" end="1"><bmla:trajectory type="linear" targetValue="1.1"/>'
        "</bmla:parametervaluechange></bml>"
    )
    index = engine.instance("Amber").character.layout.autonomous_names.index("breathingAmplitude")
    values = []
    for frame in range(0, 80):
        engine.advance(frame / FPS)
        values.append(engine.pose().autonomous[index])
    assert values[0] == pytest.approx(0.1, abs=0.02) and values[-1] == pytest.approx(1.1)
    assert np.abs(np.diff(values)).max() < 0.05  # a ramp over a second, no jump


def change_amount(realizer_, target: str, end: float) -> None:
    """A parametervaluechange of ``target``'s amount to 1 from now, linear over ``end`` seconds."""
    realizer_.submit(
        f'<bml {NS} id="more"><bmla:parametervaluechange id="p1" target="{target}" paramId="amount" '
        f'start="0" end="{end}"><bmla:trajectory type="linear" targetValue="1"/>'
        "</bmla:parametervaluechange></bml>"
    )


def sampled(engine, until: float, read) -> list:
    """``read()`` after each frame from the next one to ``until``."""
    values = []
    for frame in range(round(engine.time * FPS) + 1, round(until * FPS)):
        engine.advance(frame / FPS)
        values.append(read())
    return values


def test_a_parameter_value_change_changes_a_running_faces_amount():
    engine, realizer_, messages = realizer()
    realizer_.submit(
        f'<bml {NS} id="face"><faceLexeme id="f1" lexeme="RAISE_BROWS" amount="0.4" '
        'start="0" attackPeak="0.3" relax="3" end="3.5"/></bml>'
    )
    run(engine, 0.3)  # attackPeak
    layout = engine.instance("Amber").character.layout
    entry = realizer_.lexicon.find("face", "RAISE_BROWS")
    morph, weight = next(iter(entry.morphs.items()))
    index = layout.morph_names.index(morph)
    assert engine.pose().morph[index] == pytest.approx(0.4 * weight, abs=1e-3)
    change_amount(realizer_, "face:f1", 0.5)
    weights = sampled(engine, 3.8, lambda: engine.pose().morph[index])
    assert max(weights) == pytest.approx(weight, abs=1e-3)  # amount 1 by 1.5 s
    assert np.abs(np.diff(weights)).max() < 0.1 * weight  # no jump, in or out
    assert weights[-1] == pytest.approx(0.0, abs=1e-3)  # its own retraction took it away
    assert progress(messages, "face:end")[1] == "DONE"


def test_a_parameter_value_change_changes_a_running_head_movements_amount():
    from embr_kernel.core import quaternion
    from embr_kernel.core.conventions import FORWARD

    engine, realizer_, messages = realizer()
    character = engine.instance("Amber").character
    head = character.joint("head")
    rest = character.rest_pose()
    rest_world = character.skeleton.world(rest.rotation, rest.translation)[1][head]

    def sideways() -> float:  # how far the face is turned to one side
        pose = engine.pose()
        world = character.skeleton.world(pose.rotation, pose.translation)[1][head]
        return float(quaternion.rotate(quaternion.multiply(world, quaternion.conjugate(rest_world)), FORWARD)[0])

    realizer_.submit(
        f'<bml {NS} id="shake"><head id="h1" lexeme="SHAKE" repetition="4" amount="0.3" start="0" '
        'stroke="0.5" strokeEnd="4.5" end="5"/></bml>'
    )
    turns = []
    for frame in range(0, round(2.0 * FPS)):
        engine.advance(frame / FPS)
        turns.append(sideways())
    small = max(np.abs(turns))
    change_amount(realizer_, "shake:h1", 0.3)
    later = sampled(engine, 5.3, sideways)
    assert max(np.abs(later)) > 2.5 * small  # the shakes still to come are wider
    assert np.abs(np.diff(turns[-1:] + later)).max() < 0.05  # no jump when it changes
    assert abs(later[-1]) < 0.02  # back to straight ahead at its end
    assert list(syncs(messages)).count("shake:h1:end") == 1 and progress(messages, "shake:end")[1] == "DONE"


def test_a_reference_to_another_block_uses_its_times():
    engine, realizer_, messages = realizer()
    realizer_.submit(f'<bml {NS} id="b1"><gesture id="g1" lexeme="BEAT" start="1"/></bml>')
    run(engine, 0.5)
    realizer_.submit(f'<bml {NS} id="b2"><head id="h1" lexeme="NOD" stroke="b1:g1:stroke"/></bml>')
    run_out(engine)
    reached = syncs(messages)
    assert abs(reached["b2:h1:stroke"] - reached["b1:g1:stroke"]) <= 1 / FPS + 1e-4
    # a reference to a sync already passed is that block's actual time: too early for a new block
    diagnostics = realizer_.submit(f'<bml {NS} id="b3"><head id="h1" lexeme="NOD" stroke="b1:g1:stroke"/></bml>')
    assert any("IMPOSSIBLE_TO_SCHEDULE" in x.message for x in diagnostics)


def test_gaze_at_registered_targets_and_at_joints_of_instances():
    engine, realizer_, messages = realizer(lamp=(0.8, -1.5, 1.4))
    from embr_frontend_bml.targets import SceneTargets

    table = SceneTargets(engine, {"lamp": (0.8, -1.5, 1.4)}).table("Amber")
    assert table["lamp"] == pytest.approx((0.8, -1.5, 1.4))
    character = engine.instance("Amber").character
    pose = character.rest_pose()
    hand = character.skeleton.world(pose.rotation, pose.translation)[0][character.joint("rhand")]
    assert table["Amber:rhand"] == pytest.approx(tuple(hand))
    realizer_.set_target("plant", (-0.6, -1.2, 0.2))
    realizer_.submit(
        f'<bml {NS} id="b1"><gaze id="g1" target="plant" influence="EYES"/><pointing id="p1" target="lamp"/></bml>'
    )
    run(engine, engine.busy_until())
    looks = {
        c.target
        for s in engine_scripts(realizer_)
        for _, _, c in s.constraints()
        if isinstance(c, d.LookAtConstraint) and c.body_group == "eyes"
    }
    assert (-0.6, -1.2, 0.2) in looks and table["lamp"] in looks  # the gaze, and the eyes of the pointing
    diagnostics = realizer_.submit(f'<bml {NS} id="b2"><gaze id="g1" target="moon"/></bml>')
    (unknown,) = [x for x in diagnostics if "NO_SUCH_TARGET" in x.message]
    assert "plant" in unknown.message and "lamp" in unknown.message


def engine_scripts(realizer_):
    """The descriptions the realizer compiled, for what they aim at."""
    return [compiled for compiled in realizer_.compiled.values()]


def test_lexicon_targets_scale_with_arm_length_and_look_ats_move_with_the_eyes():
    import attrs
    from embr_frontend_bml.body import REFERENCE

    longer = attrs.evolve(REFERENCE, arm=REFERENCE.arm * 1.2, eyes=(0.0, -0.05, 0.9))
    constraint = d.PositionConstraint("rarm", "rhand", (-0.2, -0.32, 0.3))
    look = d.LookAtConstraint("headNeck", (0.0, -2.0, 1.0))
    fitted, looked = longer.fit((constraint, look))
    shoulder = np.array(REFERENCE.shoulder(1.0))
    assert np.allclose(np.array(fitted.target) - shoulder, (np.array(constraint.target) - shoulder) * 1.2)
    assert np.allclose(np.array(looked.target) - longer.eyes, np.array(look.target) - REFERENCE.eyes)
    assert REFERENCE.fit((constraint, look)) == (constraint, look)


EXTENSION_PLUGIN = """
    from pathlib import Path
    import embr_kernel as embr
    from embr_kernel.core import description as d

    LEXICON = Path(__file__).with_name("robot_lexicon.toml")


    class Glow:
        name = "robot-glow"
        frontend = "bml"
        element = "{urn:example:robot}glow"
        syncs = ("start", "end")
        nominal = {"end": 0.5}
        lexicons = (LEXICON,)

        def keys(self, behaviour, times):
            return [(times["end"], "end", (d.MorphTarget("mouthSmileLeft", float(behaviour.attributes["level"])),))]


    @embr.hookimpl
    def register_frontend_extensions(register):
        register(Glow())
"""

ROBOT_LEXICON = '''
[gesture.ROBOT_SALUTE]
description = "a test gesture from a plugin"
hands = "RH"
syncs = { ready = 0.3, strokeStart = 0.35, stroke = 0.5, strokeEnd = 0.6, relax = 0.7, end = 1.0 }

[[gesture.ROBOT_SALUTE.key]]
sync = "stroke"
embr = """
BEGIN POSITION_CONSTRAINT
  BODY_GROUP:rarm
  JOINT:rhand
  TARGET:-0.2;-0.1;0.7
END
"""
'''


def test_a_plugin_adds_an_element_handler_and_a_lexicon(fake_site):
    fake_site.add("robot-bml", EXTENSION_PLUGIN)
    (fake_site.root / "robot_lexicon.toml").write_text(ROBOT_LEXICON)
    engine, realizer_, messages = realizer()
    diagnostics = realizer_.submit(
        f'<bml {NS} xmlns:robot="urn:example:robot" id="b1">'
        '<robot:glow id="r1" level="0.7"/><gesture id="g1" lexeme="robot_salute"/></bml>'
    )
    assert not [x for x in diagnostics if "NOT_SUPPORTED" in x.message or "CANNOT" in x.message], diagnostics
    run_out(engine)
    reached = syncs(messages)
    assert {"b1:r1:end", "b1:g1:stroke"} <= set(reached)
    index = engine.instance("Amber").character.layout.morph_names.index("mouthSmileLeft")
    assert engine.pose().morph[index] == pytest.approx(0.7)


def test_embr_check_summarises_by_front_end_and_element(shared):
    from .conftest import run_embr

    result = run_embr("check", "--json", str(shared / "corpus/bml/AsapExamples"))
    import json

    report = json.loads(result.stdout)
    assert report["frontends"] == {"bml": len(report["files"])}
    assert report["by_type"]["<gesture>"] > 0 and report["by_type"]["<bmlt:blinkemitter>"] == 1
    plain = run_embr("check", str(shared / "corpus/bml/AsapExamples"))
    assert "source elements: " in plain.stdout and "<speech>" in plain.stdout


def test_embr_run_prints_the_bml_feedback(tmp_path):
    from .conftest import run_embr

    script = tmp_path / "nod.xml"
    script.write_text(f'<bml {NS} id="b1"><head id="h1" lexeme="NOD"/><wait id="w1" start="0.5" end="1.5"/></bml>')
    result = run_embr("run", str(script), "-o", str(tmp_path / "frames"), "--feedback", "-", "--size", "64x48")
    assert result.returncode == 0, result.stderr
    messages = [etree.fromstring(line) for line in result.stdout.splitlines() if line.startswith("<")]
    ids = [m.get("id") for m in messages if etree.QName(m).localname in ("syncPointProgress", "blockProgress")]
    assert ids[0] == "b1:start" and ids[-1] == "b1:end" and "b1:w1:end" in ids and "b1:h1:stroke" in ids


def test_a_dynamic_gaze_follows_its_target_as_it_moves_and_a_static_one_does_not():
    from embr_kernel.core import quaternion
    from embr_kernel.core.conventions import FORWARD

    def facing(engine) -> float:  # the head's turn to its left, degrees
        character = engine.instance("Amber").character
        head = character.joint("head")
        rest = character.rest_pose()
        rest_world = character.skeleton.world(rest.rotation, rest.translation)[1][head]
        pose = engine.pose()
        world = character.skeleton.world(pose.rotation, pose.translation)[1][head]
        f = quaternion.rotate(quaternion.multiply(world, quaternion.conjugate(rest_world)), FORWARD)
        return float(np.degrees(np.arctan2(f[0], -f[1])))

    turned = {}
    for dynamic in ("true", "false"):
        engine, realizer_, messages = realizer(fly=(-1.0, -2.0, 0.7))
        realizer_.submit(
            f'<bml {NS} id="b1"><gaze id="g1" target="fly" bmlt:dynamic="{dynamic}" start="0" ready="0.4" '
            'relax="3" end="3.5"/></bml>'
        )
        run(engine, 1.0)
        before = facing(engine)
        realizer_.set_target("fly", (1.0, -2.0, 0.7))  # it flies over to the left
        run(engine, 2.5)
        turned[dynamic] = (before, facing(engine))
        run_out(engine)
        reached = syncs(messages)
        assert {f"b1:g1:{s}" for s in ("start", "ready", "relax", "end")} <= set(reached)
        assert abs(facing(engine)) < 3.0  # straight ahead again at its end
        assert progress(messages, "b1:end")[1] == "DONE"
    assert turned["true"][0] < -10 and turned["true"][1] > 10  # followed it from the right to the left
    assert turned["false"][1] == pytest.approx(turned["false"][0], abs=1.0)  # kept looking where it was


def test_a_pre_1_0_agent_per_behaviour_is_performed_by_that_character():
    from embr_kernel import Config, Kernel
    from embr_kernel.core.errors import ScriptError
    from embr_kernel.core.placement import Placement
    from embr_kernel.engine import Engine, InstanceSpec

    off = [(f"behaviours.{n}.enabled", False, "test") for n in ("breathing", "idle", "saccades", "gaze", "blinking")]
    scene = [InstanceSpec("Amber", "default"), InstanceSpec("Bea", "default", (), Placement((1.0, 0.0, 0.0), 0.0))]
    engine = Engine(Kernel(Config.load(use_working_directory=False, environ={}, overrides=off)), scene)
    realizer_ = bml.BMLRealizer(engine)
    embots = (
        '<bml><gesture id="g1" type="lexicalized" lexeme="BEAT" agent="Bea"/>'
        '<head id="h1" type="lexicalized" lexeme="NOD"/></bml>'
    )
    realizer_.submit(embots, "embots.xml")
    characters = {s.character for s in realizer_.compiled[next(iter(realizer_.compiled))].sequences}
    assert characters == {"Amber", "Bea"}
    with pytest.raises(ScriptError) as error:
        realizer_.submit(embots.replace("Bea", "Nobody"), "nobody.xml")
    assert "Nobody" in str(error.value) and "Bea" in str(error.value)


def test_a_gaze_shift_stays_the_default_for_later_blocks():
    engine, realizer_, _ = realizer()
    realizer_.submit(f'<bml {NS} id="b1"><gazeShift id="s1" target="user"/></bml>')
    run(engine, 1.0)
    realizer_.submit(f'<bml {NS} id="b2"><gaze id="g1" target="camera"/></bml>')
    back = [c.target for _, _, c in realizer_.compiled["b2"].constraints() if c.feedback_id == "b2:g1:end"]
    assert back == [(0.0, -1.5, 0.7)]


def test_speech_timed_by_the_text_estimate_is_said_once_and_plans_are_asked_for_once():
    from embr_kernel.contracts.speech import estimate

    engine, _, _ = realizer()
    messages: list = []
    realizer_ = bml.BMLRealizer(engine, planner=estimate)  # as without a voice installed
    realizer_.on_feedback(lambda text: messages.append(etree.fromstring(text)))
    text = f'<bml {NS} id="b1"><speech id="s1"><text>Hello there.</text></speech></bml>'
    realizer_.submit(text)
    realizer_.submit(text.replace("b1", "b2"))
    said = [
        m for m in messages if etree.QName(m).localname == "warningFeedback" and m.get("type") == "SPEECH_ESTIMATED"
    ]
    assert len(said) == 1
    asked = []

    def planner(request):
        asked.append(request)
        return estimate(request)

    two = (
        f'<bml {NS} id="b3"><speech id="s1"><text>One two.</text></speech>'
        '<speech id="s2" start="s1:end"><text>Three four.</text></speech></bml>'
    )
    (schedule,), _ = bml.solve_text(two, "two.xml", planner=planner)
    bml.solve_text(two, "two.xml", planner=planner)
    assert len(asked) == 2 and {r.text for r in asked} == {"One two.", "Three four."}  # each once, not per solve
    assert schedule.time("s2", "start") == pytest.approx(schedule.time("s1", "end"))


def test_speech_audio_from_a_planner_is_kept_with_its_start_for_the_bake(tmp_path):
    import json

    import attrs

    from embr_kernel.cli.performing import write_feedback
    from embr_kernel.contracts.speech import SpeechRequest, estimate
    from embr_kernel.engine import EventLog

    samples = np.sin(np.arange(2205) / 5.0)  # what a voice would give: 0.1 s at 22,050 Hz, as floats
    voiced = attrs.evolve(estimate(SpeechRequest("Hello there.")), audio=samples, sample_rate=22050)
    wav = voiced.wav()
    assert wav[:4] == b"RIFF" and len(wav) == 44 + 2 * 2205 and voiced.audio.dtype == np.int16
    engine, _, _ = realizer()
    realizer_ = bml.BMLRealizer(
        engine, planner=lambda request: attrs.evolve(estimate(request), audio=samples, sample_rate=22050)
    )
    realizer_.submit(f'<bml {NS} id="b1"><speech id="s1" start="0.5"><text>Hello there.</text></speech></bml>')
    run_out(engine)
    (said,) = realizer_.audio
    assert (said.block, said.speech, said.audio) == ("b1", "s1", wav) and said.start == pytest.approx(
        0.5, abs=1 / FPS + 1e-6
    )
    output = tmp_path / "out.npz"
    written = write_feedback(EventLog(), [realizer_.feedback(), *realizer_.outputs()], output)
    assert (tmp_path / "out.speech-b1-s1.wav").read_bytes() == wav and "out.speech.json" in written
    (entry,) = json.loads((tmp_path / "out.speech.json").read_text())
    assert entry["file"] == ".speech-b1-s1.wav" and entry["start"] == pytest.approx(0.5, abs=1 / FPS + 1e-6)


def test_what_the_review_found_stays_fixed():
    """Co-articulation keeps to the arm the later gesture takes; a behaviour whose channel is taken
    before its first key pose still reports its syncs; a dynamic gaze stops following when another
    gaze takes over; duplicate ids are refused."""
    engine, realizer_, messages = realizer()
    character = engine.instance("Amber").character
    realizer_.submit(
        f'<bml {NS} id="b1"><gesture id="g1" lexeme="BEAT" mode="BOTH_HANDS" start="0"/>'
        '<gesture id="g2" lexeme="BEAT" mode="RIGHT_HAND" start="g1:end+0.1"/></bml>'
    )
    run_out(engine)
    pose = engine.pose()
    lhand = character.skeleton.world(pose.rotation, pose.translation)[0][character.joint("lhand")]
    rest = character.rest_pose()
    assert lhand == pytest.approx(
        character.skeleton.world(rest.rotation, rest.translation)[0][character.joint("lhand")], abs=0.02
    )  # the left hand went back to rest
    realizer_.submit(
        f'<bml {NS} id="b2"><gesture id="g1" lexeme="BEAT" start="0"/><gesture id="g2" lexeme="BEAT" start="0"/></bml>'
    )
    run_out(engine)
    assert {f"b2:g1:{s}" for s in ("start", "ready", "stroke", "end")} <= set(syncs(messages))
    realizer_.set_target("fly", (-1.0, -2.0, 0.7))
    realizer_.submit(
        f'<bml {NS} id="b3"><gaze id="g1" target="fly" bmlt:dynamic="true" start="0" ready="0.3" '
        'relax="3" end="3.3"/><gaze id="g2" target="camera" start="1" ready="1.3" relax="2.5" '
        'end="2.8"/></bml>'
    )
    run_out(engine)
    assert not realizer_.blocks["b3"].tracks  # nothing left pending
    diagnostics = bml.parse(
        f'<bml {NS} id="b4"><head id="h1" lexeme="NOD"/><head id="h1" lexeme="SHAKE"/></bml>', "dup.xml"
    ).warnings
    assert any("'h1' is used twice" in x.message and x.severity == "error" for x in diagnostics)


def test_a_block_id_sent_again_ends_the_subsiding_one_at_once():
    engine, realizer_, messages = realizer()
    text = f'<bml {NS} id="b1"><gesture id="g1" lexeme="BEAT" start="0"/></bml>'
    realizer_.submit(text)
    run(engine, 0.5)
    realizer_.submit(text)  # the first fades out; the second begins
    old_end = [m for m in messages if etree.QName(m).localname == "blockProgress" and m.get("id") == "b1:end"]
    assert len(old_end) == 1 and old_end[0].get("{http://www.asap-project.org/bmla}status") == "INTERRUPTED"
    run_out(engine)
    ends = [m for m in messages if etree.QName(m).localname == "blockProgress" and m.get("id") == "b1:end"]
    assert [m.get("{http://www.asap-project.org/bmla}status") for m in ends] == ["INTERRUPTED", "DONE"]


def test_a_long_running_realizer_forgets_old_ended_blocks(monkeypatch):
    from embr_frontend_bml import realizer as module

    monkeypatch.setattr(module, "MAX_ENDED_BLOCKS", 5)
    engine, made, messages = realizer()
    for i in range(12):
        made.submit(f'<bml {NS} id="b{i}"><wait id="w" start="0" end="0.05"/></bml>', f"b{i}.xml")
        run(engine, engine.time + 0.2)
    assert set(made.blocks) == {f"b{i}" for i in range(6, 12)}  # the five ended before b11, and b11
    ends = [m for m in messages if etree.QName(m).localname == "blockProgress" and m.get("id").endswith(":end")]
    assert set(made.compiled) == set(made.blocks) and len(ends) == 12
    made.submit(f'<bml {NS} id="late" bmla:appendAfter="b0"><wait id="w" start="0" end="0.05"/></bml>', "l.xml")
    run(engine, engine.time + 0.2)  # a forgotten block counts as ended
    assert "late" in made.blocks and made.blocks["late"].status == "DONE"
