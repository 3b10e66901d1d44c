"""Inline EMBRScript in BML: ``<embr:script>`` behaviours whose FEEDBACK_ID key poses are their
syncs, and core behaviours realized by an inline EMBRScript ``<description>``."""

import pytest
from lxml import etree

from embr_kernel.core import description as d
from embr_kernel.core.errors import ScriptError

bml = pytest.importorskip("embr_frontend_bml", reason="embr-frontend-bml is not installed")
pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")

FPS = 60
HEAD = (
    '<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:embr="urn:embr-python:bml:1" id="b1">\n'
    '  <speech id="sp1"><text>Look <sync id="w"/>over there.</text></speech>\n'
)
SCRIPT = """  <embr:script id="s1" peak="sp1:w">
    BEGIN K_POSE_SEQUENCE
      CHARACTER:Amber
      START:+0
      BEGIN K_POSE
        TIME_POINT:+400
        BEGIN POSITION_CONSTRAINT
          BODY_GROUP:rarm
          JOINT:rhand
          TARGET:-0.25;-0.38;0.4
          FEEDBACK_ID:peak
        END
      END
      BEGIN K_POSE
        TIME_POINT:+1200
        BEGIN POSE_TARGET
          BODY_GROUP:rarm
          POSE_KEY:neutral
          FEEDBACK_ID:back
        END
      END
    END
  </embr:script>
"""

#: A core gesture's inline EMBRScript description (the left hand at its stroke), of priority {script}.
DESCRIPTION = """    <description priority="{script}" type="application/x-embrscript">
      BEGIN K_POSE_SEQUENCE
        CHARACTER:Amber
        START:+0
        BEGIN K_POSE
          TIME_POINT:+300
          BEGIN POSITION_CONSTRAINT
            BODY_GROUP:larm
            JOINT:lhand
            TARGET:0.2;-0.35;0.3
            FEEDBACK_ID:stroke
          END
        END
      END
    </description>
"""


def text(*parts: str) -> str:
    return HEAD + "".join(parts) + "</bml>\n"


def test_an_inline_script_is_a_behaviour_whose_feedback_ids_are_its_syncs():
    (schedule,), diagnostics = bml.solve_text(
        text(SCRIPT, '  <head id="h1" lexeme="NOD" stroke="s1:back"/>\n'), "inline.xml"
    )
    assert not [x for x in diagnostics if x.severity == "error"]
    (script_behaviour,) = [b for b in schedule.realized if b.id == "s1"]
    assert script_behaviour.syncs == ("start", "peak", "back", "end")
    assert schedule.time("s1", "peak") == pytest.approx(schedule.time("sp1", "w"), abs=1e-6)
    assert schedule.time("h1", "stroke") == pytest.approx(schedule.time("s1", "back"), abs=1e-6)
    assert schedule.time("s1", "back") - schedule.time("s1", "peak") == pytest.approx(0.8, abs=0.05)  # as written


def test_an_inline_script_runs_and_reports_its_syncs_when_its_key_poses_are_reached():
    from embr_kernel import Config, Kernel
    from embr_kernel.engine import Engine

    off = [(f"behaviours.{n}.enabled", False, "test") for n in ("breathing", "idle", "saccades", "gaze", "blinking")]
    engine = Engine(Kernel(Config.load(use_working_directory=False, environ={}, overrides=off)))
    realizer, messages = bml.BMLRealizer(engine), []
    realizer.on_feedback(lambda m: messages.append(etree.fromstring(m)))
    realizer.submit(text(SCRIPT), "inline.xml")
    (schedule,), _ = bml.solve_text(text(SCRIPT), "inline.xml")
    peak = schedule.time("s1", "peak")
    hand = engine.instances["Amber"].character.joint("rhand")
    frame, at_peak = 0, None
    while frame / FPS <= schedule.time("s1", "end") + 0.2:
        engine.advance(frame / FPS)
        if at_peak is None and frame / FPS >= peak - 1e-9:
            pose = engine.pose("Amber")
            at_peak = engine.instances["Amber"].character.skeleton.world(pose.rotation, pose.translation)[0][hand]
        frame += 1
    reported = {m.get("id"): float(m.get("time")) for m in messages if etree.QName(m).localname == "syncPointProgress"}
    assert {f"b1:s1:{s}" for s in ("start", "peak", "back", "end")} <= set(reported)
    assert reported["b1:s1:peak"] == pytest.approx(peak, abs=1.0 / FPS)
    assert at_peak == pytest.approx([-0.25, -0.38, 0.4], abs=0.02)


def test_a_broken_inline_script_is_a_located_error_and_the_rest_still_runs():
    broken = SCRIPT.replace("TARGET:-0.25;-0.38;0.4", "TARGET:-0.25;oops;0.4")
    script = bml.parse(text(broken, '  <head id="h1" lexeme="NOD"/>\n'), "broken.xml")
    (error,) = [w for w in script.warnings if w.severity == "error"]
    line = text(broken).splitlines().index("          TARGET:-0.25;oops;0.4") + 1
    assert error.location.line == line and "inline EMBRScript" in error.message and "TARGET" in error.message
    assert any(getattr(c, "body_group", "") == "headNeck" for _, _, c in script.constraints())  # the nod still runs
    assert not any(getattr(c, "body_group", "") == "rarm" for _, _, c in script.constraints())


def test_what_an_inline_script_may_not_hold_and_stray_attributes_are_reported():
    nucleus = SCRIPT.replace(
        "    BEGIN K_POSE_SEQUENCE", "    BEGIN NUCLEUS\n      NUCLEUS_ID:1\n    END\n    BEGIN K_POSE_SEQUENCE", 1
    )
    script = bml.parse(text(nucleus), "n.xml")
    assert any("K_POSE_SEQUENCEs of K_POSEs only (found Nucleus)" in w.message for w in script.warnings)
    script = bml.parse(text(SCRIPT.replace('peak="sp1:w"', 'peak="sp1:w" lexeme="X"')), "a.xml")
    assert any("'lexeme' of <embr:script> is not one of its syncs" in w.message for w in script.warnings)


def test_a_core_behaviour_with_an_inline_description_is_realized_by_it():
    gesture = '  <gesture id="g1" lexeme="BEAT" stroke="sp1:w">\n' + DESCRIPTION.format(script=2) + "  </gesture>\n"
    script = bml.parse(text(gesture), "g.xml")
    hands = [
        (k, c)
        for s in script.sequences
        for k in s.elements
        for c in k.constraints
        if isinstance(c, d.PositionConstraint)
    ]
    assert [c.body_group for _, c in hands] == ["larm"]  # the description's, not the lexicon's BEAT
    assert hands[0][1].feedback_id == "b1:g1:stroke"
    (schedule,), _ = bml.solve_text(text(gesture), "g.xml")
    assert schedule.time("g1", "stroke") == pytest.approx(schedule.time("sp1", "w"), abs=1e-6)


def test_bml_with_inline_embrscript_is_claimed_by_the_bml_front_end_only(tmp_path):
    from embr_kernel import Config, Kernel
    from embr_kernel.contracts.frontend import choose_frontend

    kernel = Kernel(Config.load(use_working_directory=False, environ={}))
    assert choose_frontend(kernel.frontends, "inline.xml", text(SCRIPT)).name == "bml"
    with pytest.raises(ScriptError):
        bml.parse(text(SCRIPT).replace("</embr:script>", ""), "unclosed.xml")


def test_the_highest_priority_description_understood_is_the_one_used():
    for script_priority, greta_priority, arm, nucleus in ((2, 1, "larm", False), (1, 2, "rarm", True)):
        described = (
            '  <gesture id="g1" lexeme="BEAT">\n'
            + DESCRIPTION.format(script=script_priority)
            + f'    <description priority="{greta_priority}" type="gretabml"><SPC.value>0.5</SPC.value>'
            "</description>\n  </gesture>\n"
        )
        script = bml.parse(text(described), "p.xml")
        arms = {c.body_group for _, _, c in script.constraints() if isinstance(c, d.PositionConstraint)}
        assert arms == {arm} and any(isinstance(i, d.Nucleus) for i in script.items) is nucleus


def test_empty_inline_scripts_are_reported():
    script = bml.parse(text('  <embr:script id="e1"></embr:script>\n'), "empty.xml")
    assert any("<embr:script> has no K_POSE_SEQUENCE" in w.message for w in script.warnings)
    empty = (
        '  <gesture id="g1" lexeme="BEAT">\n    <description type="application/x-embrscript"> </description>\n'
        "  </gesture>\n"
    )
    script = bml.parse(text(empty), "empty.xml")
    assert any("core form is used" in w.message for w in script.warnings)
    assert any(c.body_group == "rarm" for _, _, c in script.constraints() if isinstance(c, d.PositionConstraint))
