"""Pre-recorded speech: a WAV and its phoneme timings (the project's JSON, a MARY label file, a
Praat TextGrid) give the voice's own times and mouth; malformed files are file:line errors; a WAV
alone opens the jaw with its loudness; SPEECH's AUDIO and PHONEMES, and ``embr lipsync``."""

import tomllib
import wave

import numpy as np
import pytest

from embr_kernel import Config, Kernel
from embr_kernel.assets.recorded_speech import read_timings, read_wav, recorded_plan
from embr_kernel.contracts.speech import PAUSE, SpeechRequest
from embr_kernel.core.audio import wav_bytes
from embr_kernel.core.errors import AssetError, FileError, ScriptError
from embr_kernel.core.speech import Recording
from embr_kernel.core.visemes import OPENING  # the phoneme-driven jaw the amplitude one is compared with
from embr_kernel.engine import Engine
from embr_kernel.output.track import PoseTrack

from .conftest import embr_env, run_embr

lipsync = pytest.importorskip("embr_lipsync", reason="embr-lipsync is not installed")
es = pytest.importorskip("embr_frontend_embrscript", reason="embr-frontend-embrscript is not installed")
FRAME = 1 / 60
GUIDE = "Hello, I am your virtual guide."
QUIET = [(f"behaviours.{n}.enabled", False, "test") for n in ("breathing", "idle", "saccades", "gaze", "blinking")]


@pytest.fixture(scope="module")
def voice():
    pytest.importorskip("embr_speech_espeak", reason="embr-speech-espeak is not installed")
    return Kernel().speech_planner()


def _textgrid(plan, short: bool = False) -> str:
    """The plan as an aligner would write it: a words and a phones tier, pauses as empty intervals."""
    tiers = [
        ("words", [(w.start, w.end, GUIDE[w.span[0] : w.span[1]]) for w in plan.words]),
        ("phones", [(p.start, p.end, "" if p.symbol == PAUSE else p.symbol) for p in plan.phonemes]),
    ]
    if short:
        lines = ['File type = "ooTextFile"', 'Object class = "TextGrid"', "", "0", repr(plan.duration), "<exists>", "2"]
        for name, items in tiers:
            lines += ['"IntervalTier"', f'"{name}"', "0", repr(plan.duration), str(len(items))]
            lines += [x for a, b, t in items for x in (repr(a), repr(b), f'"{t}"')]
        return "\n".join(lines) + "\n"
    lines = ['File type = "ooTextFile"', 'Object class = "TextGrid"', "", "xmin = 0 ", f"xmax = {plan.duration!r} "]
    lines += ["tiers? <exists> ", f"size = {len(tiers)} ", "item []: "]
    for n, (name, items) in enumerate(tiers, 1):
        lines += [f"    item [{n}]:", '        class = "IntervalTier" ', f'        name = "{name}" ']
        lines += ["        xmin = 0 ", f"        xmax = {plan.duration!r} ", f"        intervals: size = {len(items)} "]
        for k, (a, b, text) in enumerate(items, 1):
            lines += [f"        intervals [{k}]:", f"            xmin = {a!r} ", f"            xmax = {b!r} "]
            lines.append(f'            text = "{text}" ')
    return "\n".join(lines) + "\n"


def _mary(plan) -> str:
    """The plan as MARY's REALISED_DURATIONS, in X-SAMPA (each IPA phone by the x-sampa table)."""
    aliases = tomllib.loads((lipsync.tables.TABLES / "x-sampa.toml").read_text(encoding="utf-8"))["aliases"]
    to_sampa = {ipa: sampa for sampa, ipa in aliases.items()}

    def sampa(symbol: str) -> str:
        if symbol in to_sampa:
            return to_sampa[symbol]
        if symbol.endswith("ː") and symbol[:-1] in to_sampa:
            return to_sampa[symbol[:-1]] + ":"
        return symbol.replace("ː", ":")

    lines = ["#", f"{plan.phonemes[0].start:.6f} 125 _"]  # MARY's first label starts at 0: a pause before
    lines += [f"{p.end:.6f} 125 {sampa(p.symbol)}" for p in plan.phonemes]
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def guide(voice, tmp_path_factory):
    folder = tmp_path_factory.mktemp("recorded")
    plan = voice(SpeechRequest(GUIDE, voice="en-us"))
    (folder / "guide.wav").write_bytes(plan.wav())
    (folder / "guide.TextGrid").write_text(_textgrid(plan), encoding="utf-8")
    (folder / "short.TextGrid").write_bytes(_textgrid(plan, short=True).encode("utf-16"))  # as Praat writes it
    (folder / "guide.lab").write_text(_mary(plan), encoding="utf-8")
    return folder, plan


@pytest.mark.parametrize(
    "timings, phone_set", [("guide.TextGrid", "ipa"), ("short.TextGrid", "ipa"), ("guide.lab", "x-sampa")]
)
def test_timings_from_an_aligner_or_another_tts_give_the_voice_s_times_and_mouth(guide, timings, phone_set):
    folder, direct = guide
    recorded = recorded_plan(folder / "guide.wav", folder / timings)
    assert recorded.phone_set == phone_set and recorded.planner == "recorded"
    assert np.array_equal(recorded.audio, direct.audio) and recorded.sample_rate == direct.sample_rate
    spoken = [p for p in direct.phonemes if p.symbol != PAUSE]
    got = [p for p in recorded.phonemes if p.symbol != PAUSE]
    assert len(got) == len(spoken)
    assert max(max(abs(a.start - b.start), abs(a.end - b.end)) for a, b in zip(got, spoken, strict=True)) <= 0.001
    if timings.endswith("TextGrid"):
        assert [w.start for w in recorded.words] == pytest.approx([w.start for w in direct.words], abs=1e-6)
    plan, warnings = Kernel().recorded(Recording("guide.wav", timings, None, recorded), "en-us")
    assert warnings == [] and plan.curves.morphs == direct.curves.morphs
    frames = np.arange(0.0, direct.curves.times[-1], FRAME)
    assert np.abs(plan.curves.at(frames) - direct.curves.at(frames)).max() <= 0.05


def test_the_project_s_phoneme_json_is_read_back(guide, tmp_path):
    folder, direct = guide
    result = run_embr("speech", GUIDE, "--voice", "en-us", "-o", str(tmp_path / "g"))
    assert result.returncode == 0, result.stderr
    read = read_timings(tmp_path / "g.phonemes.json")
    assert read.phone_set == "ipa" and [p.symbol for p in read.phonemes] == [p.symbol for p in direct.phonemes]
    assert read.words[0][0] == "Hello"


def _one_line_error(path, *more) -> str:
    with pytest.raises((AssetError, FileError)) as raised:
        recorded_plan(*more) if more else read_timings(path)
    assert "\n" not in str(raised.value)
    return str(raised.value)


def test_malformed_timings_are_file_line_errors(tmp_path):
    (tmp_path / "a.wav").write_bytes(wav_bytes(np.zeros(16_000, np.int16), 16_000))  # 1 s
    mary = tmp_path / "m.lab"
    mary.write_text("#\n0.1 125 h\n0.05 125 @\n")
    assert _one_line_error(mary) == f"{mary}:3: phoneme '@' ends (0.050 s) before it starts (0.100 s)"
    mary.write_text("#\n0.1 125 h\nabc 125 @\n")
    assert _one_line_error(mary) == f"{mary}:3: end time 'abc': a number of seconds is expected"
    mary.write_text("#\n0.1 125 h\n0.2\n")
    assert _one_line_error(mary) == f"{mary}:3: '0.2': 'end_time colour phone' is expected"
    mary.write_text("#\n0.5 125 h\n1.06 125 @\n")
    assert _one_line_error(None, tmp_path / "a.wav", mary) == (
        f"{mary}:3: phoneme '@' ends at 1.060 s, more than 50 ms past the end of the audio "
        f"(1.000 s, {tmp_path / 'a.wav'})"
    )
    grid = tmp_path / "g.TextGrid"
    grid.write_text(
        'File type = "ooTextFile"\nObject class = "TextGrid"\n0\n1\n<exists>\n1\n"IntervalTier"\n"phones"\n0\n1\n2\n'
        '0\n0.6\n"a"\n0.5\n1\n"b"\n'
    )
    assert (
        _one_line_error(grid)
        == f"{grid}:17: phoneme 'b' starts at 0.500 s, before the one before it ('a') ends at 0.600 s"
    )
    grid.write_text(grid.read_text().replace('"phones"', '"speaker"'))
    assert _one_line_error(grid) == f"{grid}: no phone tier (named phones, phone or segments; found: speaker)"
    grid.write_text(
        'File type = "ooTextFile"\nObject class = "TextGrid"\n0\n1\n<exists>\n1\n"IntervalTier"\n"phones"\n'
    )
    assert _one_line_error(grid).startswith(f"{grid}:8: the TextGrid ends where xmin is expected")
    data = tmp_path / "p.json"
    data.write_text(
        '{"phonemes": [\n  {"symbol": "h", "start": 0, "end": 0.1},\n  {"symbol": "a", "start": 0.05, "end": 0.2}\n]}'
    )
    assert (
        _one_line_error(data)
        == f"{data}:3: phoneme 'a' starts at 0.050 s, before the one before it ('h') ends at 0.100 s"
    )
    data.write_text('{"phonemes": [\n  {"symbol": "h", "start": 0, \n')
    assert _one_line_error(data).startswith(f"{data}:3: not JSON")
    (tmp_path / "x.txt").write_text("hello\n")
    assert _one_line_error(tmp_path / "x.txt").endswith(
        "x.txt:1: not a phoneme file: expected the project's JSON, a MARY label file or a TextGrid"
    )
    assert _one_line_error(None, tmp_path / "x.txt", None).endswith("x.txt: not a PCM WAV file (it ends too soon)")


def test_wavs_of_any_width_and_channels_are_read_as_mono_int16(tmp_path):
    t = np.arange(8000) / 8000
    tone = np.sin(2 * np.pi * 220 * t) * 0.5
    for width in (1, 2, 3, 4):
        path = tmp_path / f"w{width}.wav"
        with wave.open(str(path), "wb") as file:
            file.setnchannels(2)
            file.setsampwidth(width)
            file.setframerate(8000)
            scale = 2 ** (8 * width - 1) - 1
            left, right = np.round(tone * scale).astype(np.int64), np.zeros_like(t, dtype=np.int64)
            frames = np.stack([left, right], axis=1).ravel()
            if width == 1:
                data = (frames + 128).astype(np.uint8).tobytes()
            elif width == 3:
                data = b"".join(int(v).to_bytes(3, "little", signed=True) for v in frames)
            else:
                data = frames.astype(f"<i{width}").tobytes()
            file.writeframes(data)
        samples, rate = read_wav(path)
        assert rate == 8000 and samples.dtype == np.int16 and len(samples) == 8000
        assert np.abs(samples / 32768 - tone / 2).max() <= (0.01 if width == 1 else 1e-4), width  # the mean of both


def test_a_wav_alone_opens_the_jaw_with_its_loudness(voice):
    for text in (GUIDE, "Please follow me. And mind the step on your left."):
        plan = voice(SpeechRequest(text, voice="en-us"))
        jaw = lipsync.amplitude(plan)
        assert jaw.morphs == ("Phonaah",)
        frames = np.arange(0.0, plan.duration, FRAME)
        driven = plan.curves.at(frames) @ np.array([OPENING[m] for m in plan.curves.morphs])
        loud = jaw.at(frames)[:, 0]
        assert np.corrcoef(driven, loud)[0, 1] >= 0.6, text
        for p in plan.phonemes:  # every pause of 150 ms or more, from the release (100 ms) on
            if p.symbol == PAUSE and p.end - p.start >= 0.15 and p.end < plan.duration - 0.05:
                assert loud[(frames >= p.start + 0.1) & (frames <= p.end)].max() <= 0.05, p
        assert np.abs(np.diff(loud)).max() <= 0.25


def _engine() -> Engine:
    return Engine(Kernel(Config.load(use_working_directory=False, environ={}, overrides=QUIET)))


SPEECH = """BEGIN SPEECH
  SPEECH_ID:rec CHARACTER:Amber START:+500 AUDIO:guide.wav PHONEMES:guide.TextGrid FEEDBACK_ID:rec
  TEXT:Hello, I am your virtual guide.
END
BEGIN K_POSE_SEQUENCE
  CHARACTER:Amber
  START:rec:word4
  BEGIN K_POSE
    TIME_POINT:+300
    BEGIN MORPH_TARGET
      MORPH_KEY:ExpSmileOpen
      MORPH_VALUE:1
    END
  END
END
"""


def test_a_speech_said_by_a_recording_plays_it_and_moves_the_mouth(guide):
    folder, direct = guide
    source = str(folder / "s.embr")
    script = es.parse(SPEECH, source)
    assert script.items[0].recording.audio == "guide.wav" and es.parse(es.format_script(script), source) == script
    engine = _engine()
    engine.submit(SPEECH, source)
    track = engine.bake(None, 60)["Amber"]
    first = int(round(0.5 * direct.sample_rate))
    assert np.array_equal(track.audio[first : first + len(direct.audio)], direct.audio)
    during = (track.time > 0.5) & (track.time <= 0.5 + direct.curves.times[-1])
    expected = direct.curves.at(track.time - 0.5)
    for v, morph in enumerate(direct.curves.morphs):
        got = track.morph_weights[:, track.morph_names.index(morph)]
        assert np.abs(got[during] - expected[during, v]).max() <= 0.05, morph
    smile = next(e for e in engine_events(SPEECH, source) if e.kind == "sequence-start" and e.location.endswith(":5:1"))
    assert smile.scheduled == pytest.approx(0.5 + direct.words[3].start, abs=1e-3)  # START:rec:word4 ("your")


def engine_events(text, source):
    from embr_kernel.engine import EventLog

    engine, log = _engine(), EventLog()
    engine.subscribe(log)
    engine.submit(text, source)
    engine.bake(None, 60)
    return log.events


@pytest.mark.parametrize(
    "change, message",
    [
        (("AUDIO:guide.wav", "AUDIO:../guide.wav"), "AUDIO: '../guide.wav' is not beside the script or below it"),
        (("AUDIO:guide.wav", "AUDIO:nope.wav"), "AUDIO: "),
        (("PHONEMES:guide.TextGrid", "PHONEMES:guide.wav"), "PHONEMES: "),
        (("START:rec:word4", "START:rec:word40"), "SPEECH 'rec' has no mark 'word40'"),
        (("TEXT:Hello,", 'TEXT:<mark name="m"/>Hello,'), "a recording's times are its own"),
        (
            ("PHONEMES:guide.TextGrid", "PHONEMES:guide.TextGrid PHONE_SET:arpabet"),
            "phonemes have no viseme in phone set 'arpabet'",
        ),
    ],
)
def test_a_recording_that_cannot_be_read_changes_nothing(guide, change, message):
    folder, _ = guide
    engine = _engine()
    with pytest.raises(ScriptError) as raised:
        engine.submit(SPEECH.replace(*change, 1), str(folder / "s.embr"))
    assert message in str(raised.value), str(raised.value)
    assert engine.sounds() == () and engine.scheduled() == []


def test_without_timings_a_speech_s_jaw_follows_its_sound_with_a_warning(guide):
    folder, direct = guide
    text = SPEECH.replace(" PHONEMES:guide.TextGrid", "").replace("START:rec:word4", "START:rec:end")
    warnings = [e for e in engine_events(text, str(folder / "s.embr")) if e.kind == "warning"]
    assert [w.message for w in warnings] == [
        "guide.wav has no phoneme timings: the jaw follows its loudness (PHONEMES gives it its shapes)"
    ]


def test_embr_lipsync_writes_the_mouth_or_a_video_with_the_sound(guide, tmp_path):
    folder, direct = guide
    result = run_embr(
        "lipsync",
        str(folder / "guide.wav"),
        "--phonemes",
        str(folder / "guide.TextGrid"),
        "-o",
        str(tmp_path / "m.embr"),
    )
    assert result.returncode == 0, result.stderr
    text = (tmp_path / "m.embr").read_text()
    assert text.splitlines()[0] == "# says: " + " ".join(GUIDE[w.span[0] : w.span[1]] for w in direct.words)
    assert "# made by embr lipsync" in text and es.parse(text).items
    result = run_embr("lipsync", str(folder / "guide.wav"), "-o", str(tmp_path / "m.mp4"), "--size", "64x48")
    assert result.returncode == 0 and "with sound" in result.stdout, result.stderr
    assert "jaw follows its loudness" in result.stderr
    result = run_embr("lipsync", str(tmp_path / "nope.wav"), "-o", str(tmp_path / "n.mp4"))
    assert (
        result.returncode == 1 and result.stderr.strip().count("\n") == 0 and "nope.wav: cannot read" in result.stderr
    )


def test_a_recording_needs_no_voice(tmp_path):
    # two "syllables" of tone and their MARY labels: said without any voice installed
    rate = 16_000
    t = np.arange(int(0.9 * rate)) / rate
    tone = np.where((t > 0.1) & (t < 0.35) | (t > 0.5) & (t < 0.8), np.sin(2 * np.pi * 600 * t) * 0.5, 0.0)
    (tmp_path / "two.wav").write_bytes(wav_bytes(tone, rate))
    (tmp_path / "two.lab").write_text(
        "#\n0.1 125 _\n0.2 125 b\n0.35 125 a\n0.5 125 _\n0.6 125 m\n0.8 125 a\n0.9 125 _\n"
    )
    (tmp_path / "s.embr").write_text(
        "BEGIN SPEECH\n  SPEECH_ID:two CHARACTER:Amber START:+200 AUDIO:two.wav PHONEMES:two.lab\nEND\n"
    )
    result = run_embr(
        "bake",
        str(tmp_path / "s.embr"),
        "-o",
        str(tmp_path / "t.npz"),
        env=embr_env(EMBR_DISABLE_PLUGINS="embr-speech-espeak"),
    )
    assert result.returncode == 0, result.stderr
    track = PoseTrack.load(tmp_path / "t.npz")
    visemes = [track.morph_names.index(m) for m in lipsync.VISEMES]

    def heaviest(at: float) -> str:
        return lipsync.VISEMES[int(np.argmax(track.morph_weights[track.frame_at(0.2 + at), visemes]))]

    assert [heaviest(at) for at in (0.15, 0.275, 0.55, 0.7)] == ["PhonB,M,P", "Phonaah", "PhonB,M,P", "Phonaah"]
    assert len(track.audio) >= int(1.1 * rate * track.audio_rate / rate) - 1
