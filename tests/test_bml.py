"""The BML 1.0 front-end: located diagnostics, the solver against the corpus fixtures' oracles,
compilation to EMBRScript, and baking on the default character."""

from itertools import pairwise

import numpy as np
import pytest

from embr_kernel.core import description as d
from embr_kernel.core.errors import EmbrError, ScriptError

from .conftest import run_embr

bml = pytest.importorskip("embr_frontend_bml", reason="embr-frontend-bml is not installed")
from embr_frontend_bml.solver import ORIGIN, Difference, Infeasible, Phase, equal, negative_cycle, solve

FIXTURES = "corpus/bml/saiba-OpenBMLParser/bmltest"


def solved(shared, name):
    path = shared / FIXTURES / name
    schedules, diagnostics = bml.solve_text(path.read_text(), str(path))
    (schedule,) = schedules
    return schedule, diagnostics


def t(schedule, ref):
    behaviour, sync = ref.split(":")
    return schedule.time(behaviour, sync)


# -- diagnostics ------------------------------------------------------------------------------------


def test_not_well_formed_xml_is_a_parsing_failure_and_nothing_runs(shared):
    path = shared / FIXTURES / "testinvalidxml.xml"
    with pytest.raises(ScriptError) as error:
        bml.parse(path.read_text(), str(path))
    (diagnostic,) = error.value.diagnostics
    assert (diagnostic.location.line, diagnostic.location.column) == (26, 10)
    assert diagnostic.message.startswith("[PARSING_FAILURE]") and diagnostic.severity == "error"


def test_an_undeclared_prefix_is_a_located_warning_and_the_nod_still_runs(shared):
    schedule, diagnostics = solved(shared, "testnod_unknownattributes.xml")
    (warning,) = diagnostics
    assert warning.severity == "warning" and (warning.location.line, warning.location.column) == (12, 62)
    assert "unknownns:unknownattr" in warning.message
    assert t(schedule, "nod1:start") == 0.0


def test_an_unknown_sync_drops_the_behaviour_and_the_speech_plays(shared):
    schedule, diagnostics = solved(shared, "testspeech_unknownsync.xml")
    (error,) = diagnostics
    assert error.severity == "error" and error.location.line == 15 and "speech1:unknown" in error.message
    assert [b.id for b in schedule.realized] == ["speech1"] and "nod1" in schedule.dropped


def test_an_unknown_behaviour_is_named(shared):
    _, diagnostics = solved(shared, "testspeech_unknownbehavior.xml")
    (error,) = diagnostics
    assert error.location.line == 10 and "unknownbeh" in error.message


def test_refused_inputs_fail_in_bounded_time(tmp_path):
    entities = (
        '<?xml version="1.0"?><!DOCTYPE bml [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;">]>'
        '<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="b">&b;</bml>'
    )
    external = (
        '<?xml version="1.0"?><!DOCTYPE bml [<!ENTITY x SYSTEM "file:///etc/passwd">]>'
        '<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="b">&x;</bml>'
    )
    deep = (
        '<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="b">' + "<a>" * 10_000 + "</a>" * 10_000 + "</bml>"
    )
    huge = '<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="b">' + " " * (100 * 1024 * 1024) + "</bml>"
    for text in (entities, external, deep, huge):
        with pytest.raises(ScriptError, match="PARSING_FAILURE"):
            bml.parse(text, "attack.xml")


# -- the fixtures' oracles -------------------------------------------------------------------------


def test_required_chain_of_offsets(shared):
    schedule, _ = solved(shared, "testrequiredbeh.xml")
    assert [t(schedule, f"h{i}:start") for i in range(1, 5)] == pytest.approx([4, 6, 8, 10])


def test_two_speeches_timed_by_their_sync_marks(shared):
    schedule, _ = solved(shared, "testspeech_synctimed2x_required.xml")
    assert t(schedule, "speech1:s1") == pytest.approx(10) and t(schedule, "speech2:s1") == pytest.approx(20)
    assert t(schedule, "speech1:start") < 10 and t(schedule, "speech2:start") < 20


def test_speech_relative_offsets(shared):
    schedule, _ = solved(shared, "testspeechrel_offsets.xml")
    assert t(schedule, "speech1:start") == pytest.approx(4) and t(schedule, "nod2:start") == pytest.approx(2)
    assert t(schedule, "speech2:start") == pytest.approx(t(schedule, "speech1:end") + 5)
    assert t(schedule, "nod2:end") == pytest.approx(t(schedule, "speech2:end") + 3)


def test_offset_chain_after_a_speech_mark(shared):
    schedule, _ = solved(shared, "testoffsetchainneg.xml")
    assert t(schedule, "speech1:start") == 0.0
    assert t(schedule, "h1:start") == pytest.approx(t(schedule, "speech1:s1")) and t(schedule, "h1:start") > 0
    for a, b in (("h2:start", "h1:end"), ("h3:start", "h2:end"), ("h4:start", "h3:end")):
        assert t(schedule, a) == pytest.approx(t(schedule, b))


def test_time_shift_speech_after_the_nod(shared):
    schedule, _ = solved(shared, "testtimeshift.xml")
    assert t(schedule, "nod1:start") == 0.0 and t(schedule, "speech1:start") == pytest.approx(t(schedule, "nod1:end"))


def test_wait_between_two_speeches(shared):
    schedule, _ = solved(shared, "waitdoublesync.xml")
    assert t(schedule, "w1:start") == pytest.approx(0) and t(schedule, "speech1:start") == pytest.approx(0)
    assert (
        t(schedule, "w1:end")
        == pytest.approx(t(schedule, "speech1:end"))
        == pytest.approx(t(schedule, "speech2:start"))
    )


def test_posture_shift_times(shared):
    schedule, _ = solved(shared, "testpostureshift.xml")
    assert (t(schedule, "shift1:start"), t(schedule, "shift1:end")) == pytest.approx((0, 3))


def test_before_and_after_read_as_the_standard_says(shared):
    # <before ref="R"><sync ref="S"/></before>: S happens before R (the fixture's comment says the
    # reverse; the standard wins: "the syncs … occur before the ref").
    schedule, _ = solved(shared, "before.xml")
    assert t(schedule, "beat1:stroke") + 2 <= t(schedule, "speech1:sync4") + 1e-9
    assert t(schedule, "nod1:stroke") <= t(schedule, "speech1:sync4") + 1e-9
    schedule, _ = solved(shared, "after.xml")
    assert t(schedule, "beat1:stroke") + 2 >= t(schedule, "speech1:sync4") - 1e-9
    assert t(schedule, "nod1:stroke") >= t(schedule, "speech1:sync4") - 1e-9
    schedule, _ = solved(shared, "afterunify_offset.xml")
    assert t(schedule, "beat1:end") >= t(schedule, "speech1:sync4") + 5 - 1e-9
    assert t(schedule, "nod1:end") + 1 >= t(schedule, "speech1:sync4") + 5 - 1e-9


# -- the solver ------------------------------------------------------------------------------------


def test_the_solver_finds_the_negative_cycle_and_names_its_constraints():
    variables = [ORIGIN, "a", "b", "c"]
    system = [
        *equal("a", "b", 1.0, why="b = a + 1", location="x.xml:3:1"),
        Difference("c", "a", -2.0, "a ≤ c − 2", "x.xml:4:1"),
        Difference("b", "c", 0.0, "c ≤ b", "x.xml:5:1"),
    ]
    cycle = negative_cycle(variables, system)
    assert {c.why for c in cycle} == {"b = a + 1", "a ≤ c − 2", "c ≤ b"}
    with pytest.raises(Infeasible, match="x.xml:4:1: a ≤ c − 2"):
        solve(variables, system, [])


def test_the_solver_meets_every_constraint_and_prefers_nominal_phases_on_random_systems():
    from scipy.optimize import linprog

    rng = np.random.default_rng(0)
    for size in (10, 200, 2000):
        variables = [ORIGIN] + [f"v{i}" for i in range(size)]
        order = rng.permutation(size)
        system, phases = [], []
        for position, (i, j) in enumerate(pairwise(order)):  # a chain with nominal gaps, some pinned
            a, b = f"v{i}", f"v{j}"
            phases.append(Phase(a, b, float(rng.uniform(0.1, 1.0)), 1.0))
            system.append(Difference(b, a, 0.0, f"{a} ≤ {b}"))
            if rng.random() < 0.05:  # pinned in chain order, so the system stays feasible
                system += equal(ORIGIN, b, 0.4 * (position + 1), why=f"{b} pinned")
        times = solve(variables, system, phases)
        for c in system:
            assert times[c.later] - times[c.earlier] <= c.bound + 1e-6
        if size == 10:  # against a plain LP of the same problem
            index = {v: k for k, v in enumerate(variables)}
            n, p = len(variables), len(phases)
            a_ub = np.zeros((len(system), n + 2 * p))
            for r, c in enumerate(system):
                a_ub[r, index[c.later]] += 1
                a_ub[r, index[c.earlier]] -= 1
            a_eq = np.zeros((p, n + 2 * p))
            for r, ph in enumerate(phases):
                a_eq[r, [index[ph.end], index[ph.begin], n + 2 * r, n + 2 * r + 1]] = [1, -1, -1, 1]
            cost = np.r_[np.zeros(n), np.ones(2 * p)]
            plain = linprog(
                cost,
                a_ub,
                [c.bound for c in system],
                a_eq,
                [ph.nominal for ph in phases],
                [(0, 0)] + [(0, None)] * (n - 1 + 2 * p),
            )
            ours = sum(abs(times[ph.end] - times[ph.begin] - ph.nominal) for ph in phases)
            assert ours == pytest.approx(plain.fun, abs=1e-6)


def test_a_conflict_outside_required_drops_only_the_culprit():
    text = (
        '<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="b1">\n'
        '  <head id="h1" lexeme="NOD" start="2"/>\n'
        '  <head id="h2" lexeme="NOD" start="h1:end" end="h1:start"/>\n'
        '  <gesture id="g1" lexeme="BEAT" stroke="h1:stroke"/>\n</bml>'
    )
    schedules, diagnostics = bml.solve_text(text, "conflict.xml")
    (schedule,) = schedules
    assert sorted(b.id for b in schedule.realized) == ["g1", "h1"] and "h2" in schedule.dropped
    assert any("IMPOSSIBLE_TO_SCHEDULE" in x.message and x.location.line == 3 for x in diagnostics)
    required = text.replace('  <head id="h2"', '  <required><head id="h2"').replace(
        'end="h1:start"/>', 'end="h1:start"/></required>'
    )
    with pytest.raises(ScriptError, match="required"):
        bml.solve_text(required, "conflict.xml")


# -- compilation and baking ------------------------------------------------------------------------


def corpus_bml_files(shared):
    return sorted(p for p in (shared / "corpus/bml").rglob("*.xml") if "pre-1.0" not in p.parts)


def test_the_compiled_embrscript_checks_and_parses_back_to_the_same_description(shared):
    from embr_frontend_embrscript import format_script, parse

    for path in corpus_bml_files(shared):
        if path.name == "testinvalidxml.xml":
            continue
        script = bml.parse(path.read_text(), str(path))
        text = format_script(script)
        again = parse(text, "compiled.embr")
        assert again.items == script.items, path.name


def test_a_block_bakes_and_its_syncs_are_reached_within_a_frame_of_the_solver(shared):
    pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")
    from embr_kernel.engine import Engine, EventLog

    path = shared / FIXTURES / "testrequiredbeh.xml"
    schedule, _ = solved(shared, "testrequiredbeh.xml")
    engine = Engine()
    log = EventLog()
    engine.subscribe(log)
    engine.submit(path.read_text(), str(path))
    track = engine.bake(None, 60)["Amber"]
    reached = {fid: e.actual for e in log.events if e.kind == "key" for fid in e.feedback_ids}
    for h in ("h1", "h2", "h3", "h4"):
        assert abs(reached[f"bml1:{h}:stroke"] - t(schedule, f"{h}:stroke")) <= 1 / 60 + 1e-9
    head = track.local_rotation[:, track.joint_names.index("head")]
    stroke = track.frame_at(t(schedule, "h2:stroke"))
    pitch = np.degrees(2 * np.arccos(np.clip(np.abs(head @ head[0]), 0, 1)))
    assert pitch[stroke] == pytest.approx(pitch[stroke - 10 : stroke + 10].max(), abs=1.0)  # the nod's extreme


def test_embr_check_reads_the_bml_corpus_without_a_traceback(shared):
    result = run_embr("check", str(shared / "corpus/bml"))
    assert "Traceback" not in result.stderr and "internal error" not in result.stderr
    assert "testinvalidxml.xml:26:10: error: [PARSING_FAILURE]" in result.stderr


def test_embr_bml_solve_and_compile(shared):
    path = shared / FIXTURES / "testrequiredbeh.xml"
    solved_ = run_embr("bml", "solve", str(path), "--json")
    assert solved_.returncode == 0, solved_.stderr
    import json

    (block,) = json.loads(solved_.stdout)
    assert block["syncs"]["h1:start"] == 4.0 and "h1:start = h2:start-2" in block["binding"]
    compiled = run_embr("bml", "compile", str(path))
    assert compiled.returncode == 0 and "FEEDBACK_ID:bml1:h1:stroke" in compiled.stdout


def test_the_bml_commands_work_is_plain_functions():
    """What ``embr bml solve`` and ``embr bml lexicon show`` print, without click or a subprocess."""
    from embr_frontend_bml import commands

    text = (
        '<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="b1">'
        '<head id="h1" lexeme="NOD" start="h2:start-2"/><head id="h2" lexeme="SHAKE" start="6"/></bml>'
    )
    (block,), diagnostics = commands.solve_report(text, "plain.xml")
    assert diagnostics == [] and block["syncs"]["h1:start"] == 4.0 and "h1:start = h2:start-2" in block["binding"]
    lines = commands.solve_lines([block])
    assert lines[0] == "block b1:" and any(line.split() == ["h1:start", "4.000", "s"] for line in lines)
    shown = commands.entry_lines(bml.default_lexicon(), "greta_beat4")
    assert shown[0] == "gesture BEAT" and any("POSE_KEY:hands_open-relaxed" in line for line in shown)
    with pytest.raises(EmbrError, match="no lexicon entry 'no such lexeme'"):
        commands.entry_lines(bml.default_lexicon(), "no such lexeme")


def test_the_lexicon_has_the_gestures_heads_faces_and_units_it_promises():
    lexicon = bml.Lexicon()
    assert len(lexicon.gestures) >= 25 and "BEAT" in lexicon.gestures
    assert {"NOD", "SHAKE", "TILT_LEFT", "TILT_RIGHT", "TOSS"} <= set(lexicon.heads)
    core = {
        "OBLIQUE_BROWS",
        "RAISE_BROWS",
        "RAISE_LEFT_BROW",
        "RAISE_RIGHT_BROW",
        "LOWER_BROWS",
        "LOWER_LEFT_BROW",
        "LOWER_RIGHT_BROW",
        "LOWER_MOUTH_CORNERS",
        "LOWER_LEFT_MOUTH_CORNER",
        "LOWER_RIGHT_MOUTH_CORNER",
        "RAISE_MOUTH_CORNERS",
        "RAISE_RIGHT_MOUTH_CORNER",
        "RAISE_LEFT_MOUTH_CORNER",
        "OPEN_MOUTH",
        "OPEN_LIPS",
        "WIDEN_EYES",
        "CLOSE_EYES",
    }
    assert core <= set(lexicon.faces)
    assert {str(u) for u in (1, 2, 4, 5, 6, 7, 9, 10, 12, 14, 15, 17, 20, 23, 24, 25, 26, 27, 28, 43, 45, 46)} <= set(
        lexicon.units
    )
    assert (
        lexicon.find("gesture", "greta_beat4").name == "BEAT" and lexicon.find("gesture", "conduit").name == "CONDUIT"
    )
    with pytest.raises(LookupError, match="did you mean"):
        lexicon.find("gesture", "BEET")
    left = lexicon.find("gesture", "DEICTIC_YOU").for_hands("LEFT_HAND")
    right = lexicon.find("gesture", "DEICTIC_YOU").for_hands("RIGHT_HAND")
    (l_target,) = [c.target for c in left[-1].constraints if isinstance(c, d.PositionConstraint)]
    (r_target,) = [c.target for c in right[-1].constraints if isinstance(c, d.PositionConstraint)]
    assert l_target == (-r_target[0], r_target[1], r_target[2])


def test_the_readme_bml_example_runs_and_the_stroke_meets_the_word():
    pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")
    from .test_docs import code_block

    namespace: dict = {}
    exec(compile(code_block("# bml_hello.py", "python"), "bml_hello.py", "exec"), namespace)
    reached = {fid: e for e in namespace["log"].events if e.kind == "key" for fid in e.feedback_ids}
    you = reached["bml1:s1:you"].actual
    assert abs(reached["bml1:g1:stroke"].actual - you) <= 1 / 30 + 1e-9
    assert abs(reached["bml1:h1:stroke"].actual - you) <= 1 / 30 + 1e-9
    assert namespace["track"].frames > 30


def test_bake_feedback_validates_and_comes_in_the_standards_order(shared, tmp_path, embr):
    pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")
    from importlib import resources

    from lxml import etree

    schema = etree.XMLSchema(etree.parse(str(resources.files("embr_frontend_bml") / "feedback.xsd")))
    for name in ("testrequiredbeh.xml", "testspeech_unknownsync.xml", "before.xml"):
        output = tmp_path / (name + ".npz")
        result = embr("bake", str(shared / FIXTURES / name), "-o", str(output), "--fps", "60")
        assert result.returncode == 0, result.stderr
        root = etree.parse(str(output.with_suffix(".bmlfeedback.xml"))).getroot()
        messages = list(root)
        for message in messages:
            assert schema.validate(message), (name, schema.error_log)
        kinds = [etree.QName(m).localname for m in messages if etree.QName(m).localname != "warningFeedback"]
        assert kinds[0] == "predictionFeedback" and kinds[1] == "blockProgress" and kinds[-1] == "blockProgress"
        syncs = [m for m in messages if etree.QName(m).localname == "syncPointProgress"]
        times = [float(m.get("globalTime")) for m in syncs]
        assert times == sorted(times) and len({m.get("id") for m in syncs}) == len(syncs)  # each once
        if name == "testrequiredbeh.xml":
            stroke = next(m for m in syncs if m.get("id") == "bml1:h2:stroke")
            assert abs(float(stroke.get("time")) - 6.3) <= 1 / 60 + 1e-9
        if name == "testspeech_unknownsync.xml":
            assert any(m.get("type") == "IMPOSSIBLE_TO_SCHEDULE" for m in messages)


def test_a_synced_gesture_keeps_its_stroke_time_under_expressivity():
    pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")
    from embr_kernel.engine import Engine, EventLog

    def stroke_time(qualities: str):
        text = (
            '<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:embr="urn:embr-python:bml:1" id="b">'
            '<speech id="s1"><text>Now, everybody, please take a good look at <sync id="this"/>this one here.'
            "</text></speech>"
            f'<gesture id="g1" lexeme="DEICTIC_YOU" stroke="s1:this" {qualities}/></bml>'
        )
        engine, log = Engine(), EventLog()
        engine.subscribe(log)
        script = engine.submit(text, "synced.xml")
        engine.bake(None, 60)
        reached = {fid: e.actual for e in log.events if e.kind == "key" for fid in e.feedback_ids}
        return reached["b:g1:stroke"], reached["b:s1:this"], script

    plain, mark, _ = stroke_time("")
    assert abs(plain - mark) <= 1 / 60 + 1e-9
    for qualities in ('embr:pwr="1"', 'embr:tmp="1"', 'embr:tmp="-1"', 'embr:pwr="1" embr:spc="0.5"'):
        stroke, mark, script = stroke_time(qualities)
        assert abs(stroke - mark) <= 1 / 60 + 1e-9, qualities
        assert any(isinstance(item, d.Nucleus) for item in script.items)


def test_expressivity_is_planned_with_and_every_sync_lands_on_its_solved_time():
    pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")
    from embr_kernel.engine import Engine, EventLog

    def gesture(qualities: str) -> str:
        return (
            '<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:embr="urn:embr-python:bml:1" id="b">'
            '<speech id="s1"><text>Please take a good look at <sync id="this"/>this one here.</text></speech>'
            f'<gesture id="g1" lexeme="DEICTIC_YOU" stroke="s1:this" {qualities}/>'
            f'<gesture id="g2" lexeme="BEAT" start="3" {qualities}/></bml>'
        )

    plain = bml.solve_text(gesture(""), "plain.xml")[0][0]
    for qualities, longer in (('embr:pwr="1"', True), ('embr:tmp="-1"', False), ('embr:fld="-1"', True)):
        (schedule,), _ = bml.solve_text(gesture(qualities), "expressive.xml")
        span = schedule.time("g2", "end") - schedule.time("g2", "start")
        assert (span > plain.time("g2", "end") - plain.time("g2", "start") + 0.1) is longer, qualities  # planned with
        engine, log = Engine(), EventLog()
        engine.subscribe(log)
        engine.submit(gesture(qualities), "expressive.xml")
        engine.bake(None, 60)
        reached = {fid: e.actual for e in log.events if e.kind == "key" for fid in e.feedback_ids}
        for (behaviour, sync), at in schedule.times.items():
            if behaviour in ("g1", "g2") and f"b:{behaviour}:{sync}" in reached:
                assert abs(reached[f"b:{behaviour}:{sync}"] - at) <= 1 / 60 + 1e-9, (qualities, behaviour, sync)


def test_greta_descriptions_reach_the_nucleus():
    text = (
        '<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="b"><gesture id="g1" lexeme="BEAT" start="1">'
        '<description priority="1" type="gretabml"><SPC.value>0.4</SPC.value><TMP.value>-0.7</TMP.value>'
        "<FLD.value>0</FLD.value><PWR.value>-0.5</PWR.value></description></gesture></bml>"
    )
    script = bml.parse(text, "greta.xml")
    (nucleus,) = [item for item in script.items if isinstance(item, d.Nucleus)]
    assert (nucleus.spatial, nucleus.temporal, nucleus.power, nucleus.fluidity) == (0.4, -0.7, -0.5, 0.0)


# -- composition on a running engine ---------------------------------------------------------------


def block(block_id: str, composition: str = "MERGE", lexeme: str = "BEAT") -> str:
    return (
        f'<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="{block_id}" composition="{composition}">'
        f'<gesture id="g" lexeme="{lexeme}"/><head id="h" lexeme="NOD" start="g:stroke"/></bml>'
    )


def realizer():
    pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")
    from embr_kernel import Config, Kernel
    from embr_kernel.engine import Engine

    off = [(f"behaviours.{n}.enabled", False, "test") for n in ("breathing", "idle", "saccades", "gaze")]
    engine = Engine(Kernel(Config.load(use_working_directory=False, environ={}, overrides=off)))
    messages: list[str] = []
    bml_realizer = bml.BMLRealizer(engine)
    bml_realizer.on_feedback(messages.append)
    return engine, bml_realizer, messages


def progress(messages, what):
    from lxml import etree

    for text in messages:
        element = etree.fromstring(text)
        if etree.QName(element).localname == "blockProgress" and element.get("id") == what:
            return float(element.get("globalTime")), element.get("{http://www.asap-project.org/bmla}status")
    return None


def test_append_starts_when_the_previous_block_ends():
    engine, realizer_, messages = realizer()
    realizer_.submit(block("b1"), "b1.xml")
    realizer_.submit(block("b2", "APPEND", "CONDUIT"), "b2.xml")
    engine.bake(None, 60)
    end, status = progress(messages, "b1:end")
    start, _ = progress(messages, "b2:start")
    assert status == "DONE" and abs(start - end) <= 1 / 60 + 1e-9
    assert progress(messages, "b2:end")[1] == "DONE"


def test_an_interrupted_block_fades_out_gracefully_and_ends_interrupted():
    from lxml import etree

    engine, realizer_, messages = realizer()
    realizer_.submit(block("b1", lexeme="WAVE"), "b1.xml")
    frames = [engine.advance(i / 60)["Amber"].rotation.copy() for i in range(40)]
    before = len(messages)
    realizer_.interrupt("b1")
    at_once = [etree.fromstring(m) for m in messages[before:]]
    frames += [engine.advance(i / 60)["Amber"].rotation.copy() for i in range(40, 120)]
    assert len(messages) == before + len(at_once)  # nothing after the interruption: the fade delays nothing
    q = np.array(frames)
    step = np.degrees(2 * np.arccos(np.clip(np.abs(np.sum(q[1:] * q[:-1], axis=-1)), 0, 1))).max(axis=1)
    assert step[40:].max() < 8  # no jump: it fades out over 0.3 s
    rest = engine.instance("Amber").character.rest_pose().rotation
    assert np.abs(np.abs(np.sum(q[-1] * rest, axis=-1)) - 1).max() < 1e-6  # back to rest
    now = 39 / 60
    earlier = [etree.fromstring(m) for m in messages[:before] if "syncPointProgress" in m]
    begun = {e.get("id").rsplit(":", 1)[0] for e in earlier}
    syncs_of = {
        "g": ("start", "ready", "strokeStart", "stroke", "strokeEnd", "relax", "end"),
        "h": ("start", "ready", "strokeStart", "stroke", "strokeEnd", "relax", "end"),
    }
    remaining = [
        f"{b}:{s}"
        for b in sorted(begun)
        for s in syncs_of[b.split(":")[1]]
        if f"{b}:{s}" not in {e.get("id") for e in earlier}
    ]
    # what had begun reports its remaining syncs now, each once, in order; then the block ends
    assert sorted(e.get("id") for e in at_once[:-1]) == sorted(remaining) and remaining
    assert all(float(e.get("globalTime")) == pytest.approx(now, abs=1e-4) for e in at_once)
    assert (
        at_once[-1].get("id") == "b1:end"
        and at_once[-1].get("{http://www.asap-project.org/bmla}status") == "INTERRUPTED"
    )


def test_replace_interrupts_the_running_block():
    engine, realizer_, messages = realizer()
    realizer_.submit(block("b1", lexeme="WAVE"), "b1.xml")
    for i in range(30):
        engine.advance(i / 60)
    realizer_.submit(block("b2", "REPLACE"), "b2.xml")
    engine.bake(None, 60)
    assert progress(messages, "b1:end")[1] == "INTERRUPTED" and progress(messages, "b2:end")[1] == "DONE"


def test_a_refused_block_changes_nothing():
    engine, realizer_, messages = realizer()
    bad = (
        block("b1")
        .replace('start="g:stroke"', 'start="g:stroke" end="g:start"')
        .replace("<head", "<required><head")
        .replace("</bml>", "</required></bml>")
    )
    with pytest.raises(ScriptError):
        realizer_.submit(bad, "bad.xml")
    assert engine.sequences() == 0 and messages and all("<warningFeedback" in m for m in messages)


def test_pointing_reaches_toward_the_target_with_the_index_finger():
    pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")
    from embr_kernel.engine import Engine, EventLog

    text = (
        '<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="b">'
        '<pointing id="p1" target="camera" mode="RIGHT_HAND"/></bml>'
    )
    engine, log = Engine(), EventLog()
    engine.subscribe(log)
    engine.submit(text, "point.xml")
    track = engine.bake(None, 60)["Amber"]
    at = next(e.actual for e in log.events if e.kind == "key" and "b:p1:stroke" in e.feedback_ids)
    character = engine.instance("Amber").character
    hand = track.world_position[track.frame_at(at), character.joint("rhand")]
    shoulder = np.array([-0.168, 0.044, 0.491])  # the default character's right humerus
    toward = (np.array([0.0, -2.5, 0.7]) - shoulder) / np.linalg.norm(np.array([0.0, -2.5, 0.7]) - shoulder)
    assert np.linalg.norm(hand - (shoulder + toward * 0.45)) < 0.02
    knuckle, tip = (
        track.world_position[track.frame_at(at), character.joint(n)] for n in ("finger2-1.R", "finger2-3.R")
    )
    finger = (tip - knuckle) / np.linalg.norm(tip - knuckle)
    assert np.degrees(np.arccos(np.clip(finger @ toward, -1, 1))) < 25  # the index finger points along the line


def test_asap_examples_interrupt_and_append_after_in_block_progress(shared):
    engine, realizer_, messages = realizer()
    folder = shared / "corpus/bml/AsapExamples/bmlscripts"
    realizer_.submit((folder / "bml1.xml").read_text(), "bml1.xml")
    for i in range(1, 181):
        engine.advance(i / 60)
    realizer_.submit((folder / "bml2.xml").read_text(), "bml2.xml")  # at 3 s: interrupts bml1
    realizer_.submit((folder / "bml4.xml").read_text(), "bml4.xml")
    diagnostics = realizer_.submit((folder / "bml5.xml").read_text(), "bml5.xml")
    engine.bake(None, 60)
    end, status = progress(messages, "bml1:end")  # at the interruption (its fade-out delays no feedback)
    assert status == "INTERRUPTED" and end == pytest.approx(3.0, abs=1 / 60 + 1e-4)
    wink_end, status = progress(messages, "bml4:end")
    assert status == "DONE"
    start, _ = progress(messages, "bml5:start")
    assert start == pytest.approx(wink_end, abs=1 / 60 + 1e-9)  # after bml1 (interrupted), bml2, bml4
    assert any("no block 'bml3'" in x.message and x.severity == "warning" for x in diagnostics)
    assert progress(messages, "bml5:end")[1] == "DONE"


def test_the_readme_support_matrix_is_embr_bml_support():
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    result = run_embr("bml", "support", "--markdown")
    assert result.returncode == 0 and result.stdout in readme


def test_mutated_corpus_bml_raises_only_project_diagnostics(shared):
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    texts = [p.read_text() for p in corpus_bml_files(shared)]

    @settings(max_examples=150, deadline=2000, suppress_health_check=[HealthCheck.too_slow])
    @given(
        st.integers(0, len(texts) - 1),
        st.lists(
            st.tuples(st.integers(0, 10_000), st.integers(0, 3), st.sampled_from(list('<>/=": -+0123abcdsyncstart'))),
            max_size=6,
        ),
    )
    def mutate(which, edits):
        text = texts[which]
        for position, action, char in edits:
            position %= max(len(text), 1)
            if action == 0:
                text = text[:position] + text[position + 1 :]
            elif action == 1:
                text = text[:position] + char + text[position:]
            else:
                text = text[:position] + char + text[position + 1 :]
        try:
            bml.parse(text, "mutated.xml")
        except ScriptError:
            pass

    mutate()


def test_every_corpus_file_but_the_broken_one_yields_a_block(shared):
    files = sorted(p for p in (shared / "corpus/bml").rglob("*") if p.suffix in (".xml", ".bml"))
    assert len(files) > 40
    for path in files:
        if path.name == "testinvalidxml.xml":
            continue
        schedules, _ = bml.solve_text(path.read_text(errors="replace"), str(path))
        assert schedules, path


def test_older_encodings_upgrade_with_a_located_warning_per_construct(shared):
    from embr_frontend_bml.upgrade import upgrade

    path = shared / "corpus/bml/pre-1.0/embots/bml/multi-gesture-1.bml"
    text, notes = upgrade(path.read_text(), str(path))
    messages = [(x.location.line, x.message) for x in notes]
    assert any(line == 20 and "stroke_start → strokeStart" in m for line, m in messages)
    assert any('agent="Amber"' in m for _, m in messages) and any("<face> → <faceLexeme" in m for _, m in messages)
    smartbody = shared / "corpus/bml/pre-1.0/smartbody/sbm-demo-joke/bml/line4.xml"
    _, notes = upgrade(smartbody.read_text(), str(smartbody))
    assert any("sbm:animation" in x.message for x in notes) and any("<mark> → <sync" in x.message for x in notes)
    greta = shared / "corpus/bml/pre-1.0/greta/Common/Data/BML/BML-1-Welcome_490.xml"
    _, notes = upgrade(greta.read_text(errors="replace"), str(greta))
    assert any("<tm> → <sync" in x.message for x in notes) and any("composition" in x.message for x in notes)
    performs = shared / "corpus/bml/json-bml/performs/NGT/Glosses/WG-1.bml"
    schedules, diagnostics = bml.solve_text(performs.read_text(), str(performs))
    assert any("sign-language attribute 'handshape'" in x.message for x in diagnostics)


def test_bml1_syncs_meet_their_speech_marks_with_the_estimator_and_a_fixed_mark_planner(shared):
    pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")
    from embr_kernel.contracts.speech import SpeechPlan, SpeechRequest, estimate
    from embr_kernel.engine import Engine, EventLog

    path = shared / "corpus/bml/AsapExamples/bmlscripts/bml1.xml"
    text = path.read_text()

    def fixed(request: SpeechRequest) -> SpeechPlan:  # a mark every 0.7 s, whatever the words
        return SpeechPlan(
            0.7 * (len(request.marks) + 1), tuple((m, 0.7 * (k + 1)) for k, (m, _) in enumerate(request.marks))
        )

    from embr_kernel import Config, Kernel

    # the autonomous behaviours move nothing a sync waits for: off, the 35 s at 60 fps take half the time
    still = Config.load(
        use_working_directory=False,
        environ={},
        overrides=[(f"behaviours.{name}.enabled", False, "test") for name in Kernel().behaviours.names()],
    )
    for planner in (estimate, fixed):
        engine, log = Engine(Kernel(still)), EventLog()
        engine.subscribe(log)
        realizer_ = bml.BMLRealizer(engine, planner=planner)
        realizer_.submit(text, str(path))
        engine.bake(None, 60)
        reached = {fid: e.actual for e in log.events if e.kind == "key" for fid in e.feedback_ids}
        (block,) = bml.read(text, str(path))[0]
        plan = planner(
            SpeechRequest(
                block.behaviour("s1").text, tuple((s.id, s.offset) for s in block.behaviour("s1").speech_syncs)
            )
        )
        marks = dict(plan.marks) | {"start": 0.0, "end": plan.duration}
        start = reached["bml1:s1:start"]
        checked = 0
        for b in block.behaviours:
            for sync, ref in b.refs.items():
                if ref.behaviour == "s1" and f"bml1:{b.id}:{sync}" in reached:
                    expected = start + marks[ref.sync] + ref.offset
                    assert abs(reached[f"bml1:{b.id}:{sync}"] - expected) <= 1 / 60 + 1e-6, (planner, b.id, sync)
                    checked += 1
        assert checked >= 15, checked


def test_embr_bake_of_several_blocks_shows_interrupt_and_append_after(shared, tmp_path):
    folder = shared / "corpus/bml/AsapExamples/bmlscripts"
    output = tmp_path / "asap.npz"
    result = run_embr(
        "bake",
        str(folder / "bml1.xml"),
        f"{folder / 'bml2.xml'}@3",
        str(folder / "bml4.xml"),
        str(folder / "bml5.xml"),
        "-o",
        str(output),
        "--fps",
        "60",
    )
    assert result.returncode == 0, result.stderr
    from lxml import etree

    progress_ = {
        m.get("id"): (float(m.get("globalTime")), m.get("{http://www.asap-project.org/bmla}status"))
        for m in etree.parse(str(output.with_suffix(".bmlfeedback.xml"))).getroot()
        if etree.QName(m).localname == "blockProgress"
    }
    assert progress_["bml1:end"][1] == "INTERRUPTED" and abs(progress_["bml1:end"][0] - 3.0) <= 1 / 60 + 1e-4
    assert progress_["bml5:start"][0] == pytest.approx(progress_["bml4:end"][0], abs=1 / 60 + 1e-4)
    assert progress_["bml2:start"] and progress_["bml5:end"][1] == "DONE"


def test_lexicon_commands_and_overrides_from_embr_toml(tmp_path, shared):
    pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")
    checked = run_embr("bml", "lexicon", "check")
    assert checked.returncode == 0 and "0 problems" in checked.stdout
    shown = run_embr("bml", "lexicon", "show", "greta_beat4")
    assert (
        shown.returncode == 0
        and shown.stdout.startswith("gesture BEAT")
        and "POSE_KEY:hands_open-relaxed" in shown.stdout
    )
    mine = tmp_path / "mine.toml"
    mine.write_text('[face.GRIN]\naliases = ["big_smile"]\nmorphs = { ExpSmileOpen = 1.0 }\n')
    config = tmp_path / "embr.toml"
    config.write_text(f'[frontends.bml]\nlexicons = ["{mine}"]\n')
    listed = run_embr("--config", str(config), "bml", "lexicon", "list")
    assert "GRIN  (big_smile)" in listed.stdout and str(mine) in listed.stdout
    block = tmp_path / "grin.xml"
    block.write_text(
        '<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="b">'
        '<faceLexeme id="f" lexeme="big_smile" amount="0.5"/></bml>'
    )
    baked = run_embr("--config", str(config), "bake", str(block), "-o", str(tmp_path / "grin.npz"))
    assert baked.returncode == 0, baked.stderr
    from embr_kernel.output.track import PoseTrack

    track = PoseTrack.load(tmp_path / "grin.npz")
    assert track.morph_weights[:, track.morph_names.index("ExpSmileOpen")].max() == pytest.approx(0.5, abs=0.01)


def test_a_repeated_gesture_strokes_again_and_stroke_n_refers_to_the_nth():
    pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")
    from embr_kernel import Config, Kernel
    from embr_kernel.engine import Engine

    text = (
        '<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="b">'
        '<gesture id="g1" lexeme="BEAT" repetition="3" start="1"/>'
        '<head id="h1" lexeme="NOD" stroke="g1:stroke:2"/></bml>'
    )
    (schedule,), _ = bml.solve_text(text, "rep.xml")
    every = 2 * (0.6 - 0.4)
    assert t(schedule, "h1:stroke") == pytest.approx(t(schedule, "g1:stroke") + every)
    off = [(f"behaviours.{n}.enabled", False, "test") for n in ("breathing", "idle", "saccades", "gaze")]
    engine = Engine(Kernel(Config.load(use_working_directory=False, environ={}, overrides=off)))
    engine.submit(text, "rep.xml")
    track = engine.bake(None, 60)["Amber"]
    wrist = track.world_position[:, engine.instance("Amber").character.joint("rhand")]
    stroke_pose = wrist[track.frame_at(t(schedule, "g1:stroke"))]
    for k in range(3):
        assert np.linalg.norm(wrist[track.frame_at(t(schedule, "g1:stroke") + k * every)] - stroke_pose) < 0.01, k
    between = wrist[track.frame_at(t(schedule, "g1:stroke") + 0.5 * every)]
    assert np.linalg.norm(between - stroke_pose) > 0.03  # back up between the strokes
    with pytest.raises(ScriptError):  # a 4th stroke does not exist: an error, and nothing else is in it
        bml.parse(
            text.replace("g1:stroke:2", "g1:stroke:4")
            .replace('<head id="h1"', '<required><head id="h1"')
            .replace("</bml>", "</required></bml>"),
            "rep.xml",
        )


def test_greta_repetition_and_unrealizable_qualities():
    text = (
        '<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="b"><gesture id="g1" lexeme="BEAT" start="1">'
        '<description priority="1" type="gretabml"><REP.value>2</REP.value><OPN.value>0.5</OPN.value>'
        "</description></gesture></bml>"
    )
    (schedule,), _ = bml.solve_text(text, "greta.xml")
    assert t(schedule, "g1:strokeEnd") - t(schedule, "g1:stroke") >= 2 * 0.4 - 1e-6  # two extra strokes
    script = bml.parse(text, "greta.xml")
    assert any("OPN.value (openness)" in x.message for x in script.warnings)


def test_behaviours_on_one_channel_the_later_wins_and_close_ones_skip_the_rest_pose():
    ns = 'xmlns="http://www.bml-initiative.org/bml/bml-1.0"'
    script = bml.parse(
        f'<bml {ns} id="b"><gesture id="g1" lexeme="BEAT" start="0"/>'
        '<gesture id="g2" lexeme="CONDUIT" start="0.5"/><head id="h1" lexeme="NOD" start="0"/>'
        '<head id="h2" lexeme="SHAKE" start="0.3"/><gesture id="g3" lexeme="BEAT" mode="LEFT_HAND" '
        'start="0.2"/></bml>',
        "same.xml",
    )
    messages = [w.message for w in script.warnings]
    assert any("'g2' takes the right arm from gesture 'g1' at 0.500 s" in m for m in messages)
    assert any("'h2' takes the head from head 'h1' at 0.300 s" in m for m in messages)
    assert not any("'g3'" in m for m in messages)  # the other arm: no conflict
    first = script.sequences[0]  # g1: nothing after g2's start
    assert first.start.value / 1000 + max(k.time_point.value for k in first.elements) / 1000 <= 0.5 + 1e-6
    close = bml.parse(
        f'<bml {ns} id="b"><gesture id="g1" lexeme="BEAT" start="0"/>'
        '<gesture id="g2" lexeme="BEAT" start="g1:end+0.2"/></bml>',
        "close.xml",
    )
    ends = [c for k in close.sequences[0].elements for c in k.constraints if c.feedback_id == "b:g1:end"]
    assert ends and isinstance(ends[0], d.PositionConstraint)  # held at its relax pose, not back to rest
    apart = bml.parse(
        f'<bml {ns} id="b"><gesture id="g1" lexeme="BEAT" start="0"/>'
        '<gesture id="g2" lexeme="BEAT" start="g1:end+2"/></bml>',
        "apart.xml",
    )
    ends = [c for k in apart.sequences[0].elements for c in k.constraints if c.feedback_id == "b:g1:end"]
    assert ends and isinstance(ends[0], d.PoseTarget)  # time enough: to rest in between


def test_a_gaze_returns_to_the_gaze_shift_default_and_heads_move_about_the_head_direction():
    ns = 'xmlns="http://www.bml-initiative.org/bml/bml-1.0"'
    script = bml.parse(
        f'<bml {ns} id="b"><gazeShift id="s1" target="user" start="0" end="0.5"/>'
        '<gaze id="g1" target="camera" start="1"/></bml>',
        "shift.xml",
    )
    back = [c.target for _, _, c in script.constraints() if c.feedback_id == "b:g1:end"]
    assert back == [(0.0, -1.5, 0.7)]  # the shift's target, not straight ahead
    plain = bml.parse(f'<bml {ns} id="b"><gaze id="g1" target="camera"/></bml>', "plain.xml")
    assert [c.target for _, _, c in plain.constraints() if c.feedback_id == "b:g1:end"] == [(0.0, -2.0, 0.73)]
    script = bml.parse(
        f'<bml {ns} id="b"><headDirectionShift id="d1" target="user" start="0"/>'
        '<head id="h1" lexeme="NOD" start="1"/></bml>',
        "head.xml",
    )
    nod = [c.target for _, _, c in script.constraints() if c.feedback_id and c.feedback_id.startswith("b:h1:")]
    assert all(abs(t[1] + 1.5) < 1e-6 for t in nod)  # about the user 1.5 m ahead, not at 2 m
    assert min(t[2] for t in nod) < 0.7 - 0.2  # and down: a nod


def hand_key(entry: str, field: str, group: str, joint: str, target: str) -> str:
    """A lexicon key pose (TOML) reaching ``target`` at the stroke."""
    return (
        f'\n[[gesture.{entry}.{field}]]\nsync = "stroke"\nembr = """\nBEGIN POSITION_CONSTRAINT\n'
        f'  BODY_GROUP:{group}\n  JOINT:{joint}\n  TARGET:{target}\nEND\n"""\n'
    )


def test_lexicon_entries_bound_their_phases_and_may_give_the_left_hand_its_own_keys(tmp_path):
    mine = tmp_path / "mine.toml"
    mine.write_text(
        """
[gesture.SLOW_STROKE]
hands = "RH"
syncs = { ready = 0.3, strokeStart = 0.35, stroke = 0.85, strokeEnd = 0.95, relax = 1.0, end = 1.4 }
min = { stroke = 0.4 }
max = { stroke = 0.45 }

"""
        + hand_key("SLOW_STROKE", "key", "rarm", "rhand", "-0.2;-0.3;0.25")
        + hand_key("SLOW_STROKE", "left", "larm", "lhand", "0.1;-0.35;0.4")
    )
    lexicon = bml.Lexicon([mine])
    ns = 'xmlns="http://www.bml-initiative.org/bml/bml-1.0"'

    def solved(constraint: str):
        text = (
            f'<bml {ns} id="b"><speech id="s1"><text>One <sync id="a"/>two three four <sync id="b"/>five.</text>'
            f'</speech><gesture id="g1" lexeme="SLOW_STROKE" {constraint}/></bml>'
        )
        (schedule,), diagnostics = bml.solve_text(text, "mine.xml", lexicon)
        return schedule, [x.message for x in diagnostics]

    schedule, _ = solved('stroke="s1:b"')  # its nominal stroke (0.5 s) is longer than its max
    assert schedule.time("g1", "stroke") - schedule.time("g1", "strokeStart") == pytest.approx(0.45, abs=1e-6)
    schedule, messages = solved('strokeStart="s1:a" stroke="s1:a+0.1"')  # far shorter than its min
    assert "g1" not in {b.id for b in schedule.realized}
    assert any("g1: strokeStart → stroke ≥ 0.4 s" in m or "'g1' is dropped" in m for m in messages)
    left = bml.parse(
        f'<bml {ns} id="b"><gesture id="g1" lexeme="SLOW_STROKE" mode="LEFT_HAND"/></bml>', "l.xml", lexicon
    )
    targets = [c.target for _, _, c in left.constraints() if isinstance(c, d.PositionConstraint)]
    assert targets[0] == (0.1, -0.35, 0.4)  # its own, not the right hand's mirrored


def test_lexicon_phase_bounds_are_checked_when_read(tmp_path):
    from embr_kernel.core.errors import EmbrError

    base = (
        "[gesture.X]\nsyncs = { ready = 0.3, strokeStart = 0.35, stroke = 0.6, strokeEnd = 0.7, relax = 0.8, "
        "end = 1.2 }\n"
    )
    for bounds, wanted in (
        ("min = { strok = 0.1 }", "did you mean"),
        ("max = { stroke = nan }", "0 or more"),
        ("min = { stroke = 0.5 }\nmax = { stroke = 0.2 }", "more than max"),
    ):
        path = tmp_path / "bad.toml"
        path.write_text(base + bounds + "\n")
        with pytest.raises(EmbrError, match=wanted):
            bml.Lexicon([path])
