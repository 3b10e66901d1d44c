"""SPEECH in EMBRScript: read (TEXT verbatim, its markup, speech-relative times checked against the
text), written back canonically, planned on the voice when scheduled — its sound, mouth and
feedback marks at the voice's times, times from its marks, overlaps refused unless interrupting —
and refused whole, changing nothing, where it cannot be said."""

import subprocess
from types import SimpleNamespace

import numpy as np
import pytest

from embr_kernel import Config, Kernel
from embr_kernel.contracts.speech import SpeechRequest
from embr_kernel.core import description as d
from embr_kernel.core.errors import ScriptError
from embr_kernel.core.mouth import mouth_sequence, speech_mouth
from embr_kernel.core.pose import PoseLayout
from embr_kernel.core.speech import SpeechPlan, VisemeCurves
from embr_kernel.core.visemes import OPENING
from embr_kernel.engine import Engine, EventLog

from .conftest import embr_env, run_embr

es = pytest.importorskip("embr_frontend_embrscript", reason="embr-frontend-embrscript is not installed")
FRAME = 1 / 60 + 1e-9
QUIET = [(f"behaviours.{n}.enabled", False, "test") for n in ("breathing", "idle", "saccades", "gaze", "blinking")]
GREET = """BEGIN SPEECH
  SPEECH_ID:greet CHARACTER:Amber START:+1000 VOICE:en-us FEEDBACK_ID:greet
  TEXT:Hello, <mark name="wave"/>I am Amber,   # a comment
  TEXT:your guide \\# one <break time="250ms"/>today.
END
"""
SMILE = """BEGIN K_POSE_SEQUENCE
  CHARACTER:Amber
  START:greet:wave-300
  BEGIN K_POSE
    TIME_POINT:greet:end+200
    BEGIN MORPH_TARGET
      MORPH_KEY:ExpSmileOpen
      MORPH_VALUE:1
      FEEDBACK_ID:smile
    END
  END
END
"""


def _engine() -> Engine:
    return Engine(Kernel(Config.load(use_working_directory=False, environ={}, overrides=QUIET)))


def test_speech_is_read_with_its_markup_and_written_back_canonically():
    script = es.parse(GREET + SMILE, "s.embr")
    speech, smile = script.items
    assert isinstance(speech, d.Speech) and speech.id == "greet" and speech.voice == "en-us"
    assert speech.text == "Hello, I am Amber, your guide # one today."
    assert speech.marks == (("wave", 7),) and speech.breaks == ((speech.text.index("today"), 0.25),)
    assert speech.start == d.Start("relative", 1000.0) and speech.feedback_id == "greet"
    assert smile.start == d.Start("mark", -300.0, ("greet", "wave"))
    assert smile.elements[0].time_point == d.TimePoint(200.0, False, ("greet", "end"))
    text = es.format_script(script)
    assert 'TEXT:Hello, <mark name="wave"/>I am Amber, your guide \\# one <break time="250ms"/>today.' in text
    assert es.parse(text) == script


def test_the_mouth_as_keys_stays_within_0_05_of_the_sampled_curves(voice):
    # route 6b (what embr speech writes: MORPH_TARGET keys where the curves bend) against 6a
    sampled = _engine()
    sampled.submit(GREET, "s.embr")
    a = sampled.bake(None, 60)["Amber"]
    plan = _plan(voice, es.parse(GREET).items[0])
    keyed = _engine()
    keyed.submit_description(d.Script((mouth_sequence(plan, "Amber", d.Start("absolute", 1000.0)),)))
    b = keyed.bake(a.time[-1], 60)["Amber"]
    assert len(a.time) == len(b.time) and plan.curves.morphs
    columns = [a.morph_names.index(m) for m in plan.curves.morphs]
    assert np.abs(a.morph_weights[:, columns] - b.morph_weights[:, columns]).max() <= 0.05


@pytest.mark.parametrize(
    "change, message",
    [
        (("  TEXT:", "  XTEXT:"), "s.embr:3:3: error: unknown keyword 'XTEXT' in SPEECH"),
        (("VOICE:en-us", "VOICE:en-us RATE:5"), "RATE: expected 80 to 450 (words a minute), got 5"),
        (("VOICE:en-us", "VOICE:en-us AUDIO:a.wav"), "AUDIO: a.wav: cannot read: No such file or directory"),
        (("VOICE:en-us", "VOICE:en-us LIPSYNC:lips"), "LIPSYNC: expected visemes or jaw or off, got 'lips'"),
        (('<mark name="wave"/>', '<mark name="end"/>'), 'TEXT: <mark name="end"/>: a mark is a name'),
        (('<mark name="wave"/>', "<b>"), "TEXT: '<b>': the only markup is"),
        (('<break time="250ms"/>', '<break time="a lot"/>'), 'TEXT: <break time="a lot"/>: expected milliseconds'),
        (
            ("START:greet:wave-300", "START:greet:wav-300"),
            "s.embr:8:9: error: START: SPEECH 'greet' has no mark 'wav' (closest: wave)",
        ),
        (("TIME_POINT:greet:end+200", "TIME_POINT:greet:word9"), "TIME_POINT: SPEECH 'greet' has no mark 'word9'"),
        (("START:greet:wave-300", "START:greet:wave-x"), "START: expected ±N milliseconds after greet:wave"),
    ],
)
def test_what_speech_cannot_be_is_a_located_error(change, message):
    text = (GREET + SMILE).replace(*change, 1)
    with pytest.raises(ScriptError) as raised:
        es.parse(text, "s.embr")
    assert any(message in str(x) for x in raised.value.diagnostics), [str(x) for x in raised.value.diagnostics]


def test_a_speech_is_atomic_at_its_end_in_the_incremental_parser():
    parser = es.IncrementalParser("live")
    events = [e for chunk in (GREET[:70], GREET[70:140], GREET[140:-4]) for e in parser.feed(chunk)]
    assert events == []  # nothing takes effect before END
    (accepted,) = parser.feed(GREET[-4:]) + parser.finish()
    assert isinstance(accepted, es.Accepted) and isinstance(accepted.item, d.Speech)


@pytest.fixture(scope="module")
def voice():
    pytest.importorskip("embr_speech_espeak", reason="embr-speech-espeak is not installed")
    return Kernel().speech_planner()


def _plan(voice, speech: d.Speech):
    return voice(SpeechRequest(speech.text, speech.marks, voice=speech.voice, character="Amber", breaks=speech.breaks))


def test_a_speech_sounds_moves_the_mouth_and_marks_its_times(voice):
    engine, log = _engine(), EventLog()
    engine.subscribe(log)
    engine.submit(GREET + SMILE, "s.embr")
    track = engine.bake(None, 60)["Amber"]
    plan = _plan(voice, es.parse(GREET).items[0])
    start = 1.0
    reached = {f: e for e in log.events if e.kind in ("mark", "key") for f in e.feedback_ids}
    for name, at in (("start", 0.0), *plan.marks, ("end", plan.duration)):
        event = reached[f"greet:{name}"]
        assert event.scheduled == pytest.approx(start + at, abs=1e-6) and 0 <= event.actual - event.scheduled <= FRAME
    wave = start + dict(plan.marks)["wave"]
    smile = next(e for e in log.events if e.kind == "sequence-start" and e.location == "s.embr:6:1")
    assert smile.scheduled == pytest.approx(wave - 0.3, abs=1e-3)
    assert reached["smile"].scheduled == pytest.approx(start + plan.duration + 0.2, abs=1e-3)
    first = int(round(start * plan.sample_rate))
    assert track.audio_rate == plan.sample_rate and not track.audio[:first].any()
    assert np.array_equal(track.audio[first : first + len(plan.audio)], plan.audio)
    expected = plan.curves.at(track.time - start)
    during = (track.time > start) & (track.time <= start + plan.curves.times[-1])
    for v, morph in enumerate(plan.curves.morphs):  # the curves sampled every frame (LIPSYNC)
        got = track.morph_weights[:, track.morph_names.index(morph)]
        assert np.abs(got[during] - expected[during, v]).max() <= 1e-6, morph
    for p in plan.phonemes:  # each phoneme's viseme leads at its centre (long, not weak ones)
        if p.end - p.start >= 0.06 and p.symbol in ("m", "b", "p", "f", "v"):
            frame = track.frame_at(start + (p.start + p.end) / 2)
            weights = {m: track.morph_weights[frame, track.morph_names.index(m)] for m in plan.curves.morphs}
            assert max(weights, key=weights.get) in ("PhonB,M,P", "PhonF,V"), (p, weights)


@pytest.mark.parametrize(
    "change, message",
    [
        (("VOICE:en-us", "VOICE:xx-nope"), "s.embr:1:1: error: espeak-ng has no voice 'xx-nope' (closest:"),
        (("VOICE:en-us", "VOICE:en-us+nope"), "espeak-ng has no voice variant 'nope'"),
        (("VOICE:en-us", "LANGUAGE:tlh"), "espeak-ng has no language 'tlh'"),
        (("CHARACTER:Amber", "CHARACTER:Nobody"), "Nobody"),
        (
            ("VOICE:en-us", "VOICE:en-us PLANNER:mary"),
            "s.embr:1:1: error: unknown speech planner 'mary'; available: espeak",
        ),
    ],
)
def test_a_speech_that_cannot_be_said_changes_nothing(voice, change, message):
    engine, untouched = _engine(), _engine()
    engine.bake(0.5, 60)
    untouched.bake(0.5, 60)
    with pytest.raises(ScriptError) as raised:
        engine.submit((GREET + SMILE).replace(*change, 1), "s.embr")
    assert message in str(raised.value.diagnostics[0]) and len(raised.value.diagnostics) == 1  # no cascade
    a, b = engine.bake(1.0, 60)["Amber"], untouched.bake(1.0, 60)["Amber"]
    assert np.array_equal(a.morph_weights, b.morph_weights) and len(a.audio) == len(b.audio) == 0
    assert engine.sounds() == () and engine.scheduled() == []


def test_speeches_of_one_character_do_not_overlap_unless_one_interrupts(voice):
    first = GREET.replace("START:+1000 ", "")
    later = "BEGIN SPEECH\n  SPEECH_ID:next CHARACTER:Amber START:greet:start+500\n  TEXT:Wait.\nEND\n"
    engine = _engine()
    engine.submit(first, "a.embr")
    with pytest.raises(ScriptError) as raised:
        engine.submit(later, "b.embr")
    assert "SPEECH 'next' (0.500–" in str(raised.value) and "overlaps SPEECH 'greet' of Amber (0.000–" in str(
        raised.value
    )
    assert "give it INTERRUPT:true" in str(raised.value)
    engine.submit(later.replace("START:greet:start+500", "START:greet:start+500 INTERRUPT:true"), "b.embr")
    (cut,) = [s for s in engine.sounds() if s.name == "greet"]
    assert cut.cut == pytest.approx(0.5) and cut.end == pytest.approx(0.53)
    log = EventLog()
    engine.subscribe(log)
    engine.bake(None, 60)
    marks = [f for e in log.events if e.kind == "mark" for f in e.feedback_ids]
    assert "greet:start" in marks and "greet:end" not in marks and "greet:wave" not in marks  # after the cut
    assert any(e.kind == "interrupted" and abs(e.actual - 0.5) <= FRAME for e in log.events)


def test_embr_run_gives_an_mp4_whose_sound_starts_with_the_speech(voice, tmp_path):
    import imageio_ffmpeg

    (tmp_path / "s.embr").write_text(GREET)
    result = run_embr("run", str(tmp_path / "s.embr"), "-o", str(tmp_path / "s.mp4"), "--size", "64x48")
    assert result.returncode == 0, result.stderr
    ffmpeg = imageio_ffmpeg.get_ffmpeg_exe()
    plan = _plan(voice, es.parse(GREET).items[0])
    decode = [ffmpeg, "-v", "error", "-i", str(tmp_path / "s.mp4"), "-f", "s16le", "-ac", "1"]
    decoded = np.frombuffer(
        subprocess.run([*decode, "-ar", str(plan.sample_rate), "-"], capture_output=True, check=True).stdout, np.int16
    )
    frames = int(
        subprocess.run([ffmpeg, "-i", str(tmp_path / "s.mp4"), "-f", "null", "-"], capture_output=True, text=True)
        .stderr.rsplit("frame=", 1)[1]
        .split()[0]
    )
    assert abs(len(decoded) / plan.sample_rate - frames / 30) <= 1 / 30  # sound and picture end together
    onset = np.argmax(np.abs(decoded) > 32767 * 10 ** (-40 / 20)) / plan.sample_rate
    first_sound = next(p.start for p in plan.phonemes if p.symbol != "_")
    assert abs(onset - (1.0 + first_sound)) <= 1 / 30


def test_without_a_voice_a_speech_is_refused_naming_the_plugin(tmp_path):
    (tmp_path / "s.embr").write_text(GREET + SMILE)
    result = run_embr(
        "bake",
        str(tmp_path / "s.embr"),
        "-o",
        str(tmp_path / "t.npz"),
        env=embr_env(EMBR_DISABLE_PLUGINS="embr-speech-espeak"),
    )
    assert result.returncode == 1 and "pip install embr-speech-espeak" in result.stderr
    assert len(result.stderr.splitlines()) == 1  # the speech's error, not the smile's that waits on it
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.embr"]  # nothing is written


def test_a_script_s_own_key_on_a_viseme_overrides_lip_sync_while_it_runs(voice):
    closed = (
        "BEGIN K_POSE_SEQUENCE\n  CHARACTER:Amber\n  START:+0\n  BEGIN K_POSE\n    TIME_POINT:+200\n    HOLD:4000\n"
        "    BEGIN MORPH_TARGET\n      MORPH_KEY:Phonaah\n      MORPH_VALUE:0.1\n    END\n  END\nEND\n"
    )
    engine = _engine()
    engine.submit(closed + GREET, "s.embr")  # the key before the speech: still it wins on its morph
    track = engine.bake(None, 60)["Amber"]
    plan = _plan(voice, es.parse(GREET).items[0])
    during = (track.time > 1.0) & (track.time < 1.0 + plan.duration)
    aah = track.morph_weights[during, track.morph_names.index("Phonaah")]
    assert np.allclose(aah, 0.1)  # held by the script's key
    other = track.morph_weights[during, track.morph_names.index("PhonB,M,P")]
    assert other.max() >= 0.5  # the rest of the mouth still speaks


def test_a_face_without_visemes_speaks_without_lip_sync_and_says_so():
    curves = VisemeCurves(np.array([0.0, 0.1, 0.2]), ("Phonaah",), np.array([[0.0], [0.8], [0.0]]))
    plan = SpeechPlan(0.2, (), curves=curves)
    speech = d.Speech("s", "Bo", "Ah.")

    def face(*morphs):
        return SimpleNamespace(layout=PoseLayout(["root"], morph_names=list(morphs)), visemes={})

    mouth, warned = speech_mouth(speech, plan, d.Start("absolute", 0.0), face("ExpSmileOpen"))
    assert mouth is None and warned == [
        "Bo's face has no morphs to say visemes with (Phon*, ARKit or VRM names): SPEECH 's' is said without lip-sync"
    ]
    mouth, warned = speech_mouth(speech, plan, d.Start("absolute", 0.0), face("jawOpen", "eyeBlinkLeft"))
    assert isinstance(mouth.elements[0].constraints[0], d.Lipsync)
    assert warned == ["Bo's face has only jawOpen of a mouth: SPEECH 's' moves its jaw"]
    mouth, warned = speech_mouth(speech, plan, d.Start("absolute", 0.0), face("Phonaah"))
    assert mouth is not None and warned == []


def test_lipsync_jaw_opens_one_shape_as_far_as_the_visemes_would_and_planner_names_the_voice(voice):
    text = GREET.replace("VOICE:en-us", "VOICE:en-us LIPSYNC:jaw PLANNER:espeak")
    script = es.parse(text, "s.embr")
    assert script.items[0].lipsync == "jaw" and script.items[0].planner == "espeak"
    assert es.parse(es.format_script(script), "s.embr") == script
    engine = _engine()
    engine.submit(text, "s.embr")
    track = engine.bake(None, 60)["Amber"]
    plan = _plan(voice, script.items[0])
    moved = [m for m in plan.curves.morphs if track.morph_weights[:, track.morph_names.index(m)].max() > 0]
    assert moved == ["Phonaah"]
    opening = plan.curves.at(track.time - 1.0) @ np.array([OPENING[m] for m in plan.curves.morphs])
    during = (track.time > 1.0) & (track.time <= 1.0 + plan.curves.times[-1])
    got = track.morph_weights[during, track.morph_names.index("Phonaah")]
    assert np.abs(got - np.clip(opening[during], 0, 1)).max() <= 1e-6


def test_two_bakes_of_a_speech_give_identical_arrays_and_wav_bytes(voice, tmp_path):
    (tmp_path / "s.embr").write_text(GREET + SMILE)
    for name in ("a", "b"):
        result = run_embr("bake", str(tmp_path / "s.embr"), "-o", str(tmp_path / f"{name}.npz"))
        assert result.returncode == 0, result.stderr
    a, b = np.load(tmp_path / "a.npz"), np.load(tmp_path / "b.npz")
    assert sorted(a.files) == sorted(b.files) and all(np.array_equal(a[k], b[k]) for k in a.files)
    assert (tmp_path / "a.wav").read_bytes() == (tmp_path / "b.wav").read_bytes() and len(a["audio"])
