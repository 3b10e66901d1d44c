"""BML speech on the voice: every sync inside a corpus speech timed by espeak-ng's marks, the
fixtures' oracles on the voice's timing, and a realized speech whose mouth follows the lip-sync
curves and whose audio is the voice's."""

import numpy as np
import pytest

from embr_kernel.contracts.speech import SpeechRequest
from embr_kernel.core.errors import ScriptError

bml = pytest.importorskip("embr_frontend_bml", reason="embr-frontend-bml is not installed")
pytest.importorskip("embr_speech_espeak", reason="embr-speech-espeak is not installed")
pytest.importorskip("embr_lipsync", reason="embr-lipsync is not installed")

FRAME = 1 / 60 + 1e-9  # one frame at 60 fps (and a rounding)
FIXTURES = "corpus/bml/saiba-OpenBMLParser/bmltest"
NS = 'xmlns="http://www.bml-initiative.org/bml/bml-1.0"'


@pytest.fixture(scope="module")
def voice():
    from embr_kernel import Kernel

    return Kernel().speech_planner()


def _request(block, speech) -> SpeechRequest:
    marks = tuple((s.id, s.offset) for s in speech.speech_syncs)
    return SpeechRequest(speech.text, marks, character=block.character)


def test_every_sync_in_the_corpus_speeches_is_timed_by_the_voice(shared, voice):
    files = [p for p in sorted((shared / "corpus/bml").rglob("*")) if p.suffix in (".xml", ".bml")]
    files = [p for p in files if "<speech" in p.read_text(errors="replace")]
    assert len(files) == 27
    timed = accepted = 0
    for path in files:
        try:
            schedules, _ = bml.solve_text(path.read_text(), str(path), planner=voice)
        except ScriptError:
            continue  # refused (testinvalidxml.xml is malformed, others fail for their own reasons)
        accepted += 1
        for schedule in schedules:
            for speech in (b for b in schedule.block.behaviours if b.kind == "speech"):
                if (speech.id, "start") not in schedule.times:
                    continue  # dropped, with its diagnostic (it waits on a behaviour that is not there)
                plan = voice(_request(schedule.block, speech))
                assert plan.planner == "espeak" and plan.curves is not None, path.name
                start = schedule.time(speech.id, "start")
                for mark, at in plan.marks:
                    assert schedule.time(speech.id, mark) == pytest.approx(start + at, abs=1e-6), (path.name, mark)
                    timed += 1
                assert schedule.time(speech.id, "end") == pytest.approx(start + plan.duration, abs=1e-6)
    assert accepted == 26 and timed >= 20, (accepted, timed)


def test_the_fixtures_oracles_hold_on_the_voice(shared, voice):
    def solved(name):
        path = shared / FIXTURES / name
        ((schedule,), _) = bml.solve_text(path.read_text(), str(path), planner=voice)
        return lambda ref: schedule.time(*ref.split(":"))

    t = solved("testspeech_synctimed2x_required.xml")
    assert abs(t("speech1:s1") - 10) <= FRAME and abs(t("speech2:s1") - 20) <= FRAME
    assert t("speech1:start") < 10 and t("speech2:start") < 20
    t = solved("testoffsetchainneg.xml")
    assert t("speech1:start") == 0.0 and abs(t("h1:start") - t("speech1:s1")) <= FRAME and t("h1:start") > 0
    for a, b in (("h2:start", "h1:end"), ("h3:start", "h2:end"), ("h4:start", "h3:end")):
        assert abs(t(a) - t(b)) <= FRAME


def test_a_realized_speech_moves_the_mouth_along_the_curves_and_keeps_the_voices_audio(voice, tmp_path):
    from embr_kernel import Config, Kernel
    from embr_kernel.engine import Engine, EventLog

    off = [(f"behaviours.{n}.enabled", False, "test") for n in ("breathing", "idle", "saccades", "gaze", "blinking")]
    engine = Engine(Kernel(Config.load(use_working_directory=False, environ={}, overrides=off)))
    log = EventLog()
    engine.subscribe(log)
    realizer = bml.BMLRealizer(engine)
    text = 'Hello, <sync id="wave"/>I am your virtual guide.'
    warnings = realizer.submit(f'<bml {NS} id="b1"><speech id="s1" start="0.5"><text>{text}</text></speech></bml>')
    assert not any("SPEECH_ESTIMATED" in w.message for w in warnings)
    track = engine.bake(None, 60)["Amber"]
    block = bml.read(f'<bml {NS} id="b1"><speech id="s1"><text>{text}</text></speech></bml>', "x")[0][0]
    plan = voice(_request(block, block.behaviour("s1")))
    reached = {fid: e.actual for e in log.events if e.kind == "key" for fid in e.feedback_ids}
    start = 0.5  # as scheduled (its feedback comes at the frame that reaches it)
    assert abs(reached["b1:s1:start"] - start) <= FRAME
    assert abs(reached["b1:s1:wave"] - (start + dict(plan.marks)["wave"])) <= FRAME
    expected = plan.curves.at(track.time - start)
    for v, morph in enumerate(plan.curves.morphs):
        got = track.morph_weights[:, track.morph_names.index(morph)]
        during = (track.time > start) & (track.time <= start + plan.curves.times[-1])  # from its pose at start
        assert np.abs(got[during] - expected[during, v]).max() <= 1e-6, morph  # sampled every frame
    (said,) = realizer.audio
    assert said.audio == plan.wav() and abs(said.start - start) <= FRAME


def test_embr_bml_compile_keys_the_voiced_mouth_within_0_05_of_the_sampled_one(voice):
    # route 6b (EMBRScript text: MORPH_TARGET keys where the curves bend) against 6a (LIPSYNC)
    from embr_frontend_bml.commands import compile_text

    from embr_kernel import Config, Kernel
    from embr_kernel.engine import Engine

    pytest.importorskip("embr_frontend_embrscript", reason="embr-frontend-embrscript is not installed")
    off = [(f"behaviours.{n}.enabled", False, "test") for n in ("breathing", "idle", "saccades", "gaze", "blinking")]
    said = 'Hello, <sync id="w"/>I am your guide.'
    text = f'<bml {NS} id="b1"><speech id="s1" start="0.5"><text>{said}</text></speech></bml>'
    sampled = Engine(Kernel(Config.load(use_working_directory=False, environ={}, overrides=off)))
    bml.BMLRealizer(sampled).submit(text)
    a = sampled.bake(None, 60)["Amber"]
    compiled, _ = compile_text(text, "s.xml", voice)
    assert "LIPSYNC" not in compiled and "FEEDBACK_ID:b1:s1:w" in compiled
    keyed = Engine(Kernel(Config.load(use_working_directory=False, environ={}, overrides=off)))
    keyed.submit(compiled, "s.embr")
    b = keyed.bake(a.time[-1], 60)["Amber"]
    columns = [a.morph_names.index(m) for m in a.morph_names if m.startswith("Phon")]
    assert len(a.time) == len(b.time) and a.morph_weights[:, columns].max() > 0.3
    assert np.abs(a.morph_weights[:, columns] - b.morph_weights[:, columns]).max() <= 0.05


def test_a_running_speechs_volume_follows_a_parametervaluechange(voice):
    from embr_kernel import Config, Kernel
    from embr_kernel.engine import Engine

    bmla = 'xmlns:bmla="http://www.asap-project.org/bmla"'
    engine = Engine(Kernel(Config.load(use_working_directory=False, environ={})))
    realizer = bml.BMLRealizer(engine)
    text = "Hello, I am your virtual guide, and I will show you around today."
    realizer.submit(f'<bml {NS} id="b1"><speech id="s1"><text>{text}</text></speech></bml>')
    engine.bake(0.5, 60)
    change = (
        f'<bml {NS} {bmla} id="b2" composition="MERGE"><bmla:parametervaluechange id="v" target="b1:s1" '
        'paramId="volume" start="0" end="0.5"><bmla:trajectory type="linear" targetValue="25"/>'
        "</bmla:parametervaluechange></bml>"
    )
    warnings = realizer.submit(change)
    engine.bake(0.1, 60)  # the change acts at its start
    assert not warnings and not [m for m in realizer.sent if "warningFeedback" in m], realizer.sent
    (sound,) = [s for s in engine.sounds() if s.name == "b1:s1"]
    (said,) = realizer.audio
    import io
    import wave

    with wave.open(io.BytesIO(said.audio)) as w:
        original = np.frombuffer(w.readframes(w.getnframes()), np.int16)
    rate = sound.rate
    before = slice(0, int(0.49 * rate))  # heard before the change: as it was
    after = slice(int(1.05 * rate), len(original))  # past the ramp: a quarter
    assert np.array_equal(sound.samples[before], original[before])
    loud = np.abs(original[after].astype(float)) > 2000
    assert np.allclose(sound.samples[after][loud] / original[after][loud], 0.25, atol=0.01)
    rate_change = change.replace('paramId="volume"', 'paramId="rate"').replace('id="b2"', 'id="b3"')
    realizer.submit(rate_change)
    engine.bake(0.1, 60)
    (warned,) = [m for m in realizer.sent if "warningFeedback" in m]
    assert 'paramId="rate"' in warned and "cannot re-plan" in warned
