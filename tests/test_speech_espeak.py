"""The espeak-ng voice: phoneme timing, word spans, marks and audio from the library, voices by
name, language and variant, and errors naming the closest ones."""

import threading

import numpy as np
import pytest

from embr_kernel.contracts.speech import PAUSE, SpeechError, SpeechPlanner, SpeechRequest

espeak = pytest.importorskip("embr_speech_espeak", reason="embr-speech-espeak is not installed")

GUIDE = "Hello, I am your virtual guide."


@pytest.fixture(scope="module")
def planner():
    return espeak.EspeakPlanner()


def test_the_guide_sentence_is_22050_hz_mono_and_timed_by_its_phonemes(planner):
    assert isinstance(planner, SpeechPlanner)
    plan = planner.plan(SpeechRequest(GUIDE, voice="en-us"))
    assert plan.sample_rate == 22_050 and plan.audio.ndim == 1 and plan.audio.dtype == np.int16
    assert 1.7 <= len(plan.audio) / plan.sample_rate <= 1.9 and plan.duration == len(plan.audio) / 22_050
    assert [p.symbol for p in plan.phonemes[:4]] == ["h", "ə", "l", "oʊ"]
    starts = [p.start for p in plan.phonemes]
    assert all(a < b for a, b in zip(starts, starts[1:], strict=False)) and starts[0] >= 0
    assert all(p.end == q.start for p, q in zip(plan.phonemes, plan.phonemes[1:], strict=False))
    assert abs(plan.phonemes[-1].end - plan.duration) <= 0.001
    assert plan.planner == "espeak" and plan.phone_set == "ipa" and np.abs(plan.audio).max() > 1000
    said = [GUIDE[a:b] for a, b in (w.span for w in plan.words)]
    assert said[0] == "Hello" and "virtual" in said and "guide" in said
    # every word of the text is in one span: espeak speaks "I am" as one word, which takes both
    assert "I am" in said and all(any(w in s for s in said) for w in ("Hello", "I", "am", "your", "virtual", "guide"))
    for word in plan.words:  # each word's phonemes lie inside it
        inside = [p for p in plan.phonemes if p.word == plan.words.index(word)]
        assert inside and word.start <= inside[0].start and word.end == inside[-1].end
    assert all(p.word is None for p in plan.phonemes if p.symbol == PAUSE)


def test_marks_are_at_espeaks_mark_times_and_spans_skip_the_markup(planner):
    text = "Hello, I am Amber & <your> guide."
    request = SpeechRequest(text, marks=(("wave", text.index("I am")), ("last", len(text))), voice="en-us")
    plan = planner.plan(request)
    from embr_speech_espeak.library import MARK
    from embr_speech_espeak.ssml import markup

    ssml = markup(request)
    assert '<mark name="m0"/>I am Amber &amp; &lt;your&gt;' in ssml.text
    _, events = planner.espeak.synthesize(ssml.text, "gmw/en-US", 175, 50, 100)
    at = {e.value: e.ms / 1000 for e in events if e.kind == MARK}
    assert dict(plan.marks) == {"wave": at["m0"], "last": at["m1"]}
    i_word = next(w for w in plan.words if text[w.span[0] : w.span[1]] in ("I", "I am"))
    assert dict(plan.marks)["wave"] == i_word.start
    said = [text[a:b] for a, b in (w.span for w in plan.words)]
    assert "Amber" in said and "guide" in said


def test_breaks_rate_pitch_and_volume_change_the_audio(planner):
    plain = planner.plan(SpeechRequest("One two three.", voice="en-us"))
    paused = planner.plan(SpeechRequest("One two three.", voice="en-us", breaks=((4, 0.5),)))
    assert paused.duration - plain.duration == pytest.approx(0.5, abs=0.1)
    fast = planner.plan(SpeechRequest("One two three.", voice="en-us", rate=350))
    assert fast.duration < 0.7 * plain.duration
    quiet = planner.plan(SpeechRequest("One two three.", voice="en-us", volume=0.3))
    assert np.abs(quiet.audio).max() < 0.6 * np.abs(plain.audio).max()
    high = planner.plan(SpeechRequest("One two three.", voice="en-us", pitch=1.8))
    assert not np.array_equal(high.audio[: len(plain.audio)], plain.audio[: len(high.audio)])


def test_voices_languages_and_variants(planner):
    voices = {v.id: v for v in planner.voices()}
    assert len(voices) > 100 and "en-us" in voices["en-us"].languages and "f3" in voices["en-us"].variants
    assert planner.resolve(SpeechRequest("x", language="en-gb")) == "gmw/en"
    assert planner.resolve(SpeechRequest("x", language="de")) == "gmw/de"
    assert planner.resolve(SpeechRequest("x", voice="en-us+f3")) == "gmw/en-US+f3"
    assert planner.resolve(SpeechRequest("x", voice="de", variant="klatt")) == "gmw/de+klatt"
    female = planner.plan(SpeechRequest("Hello.", voice="en-us", variant="f3"))
    assert not np.array_equal(female.audio, planner.plan(SpeechRequest("Hello.", voice="en-us")).audio)


@pytest.mark.parametrize(
    "request_, closest",
    [
        (SpeechRequest("x", voice="xx-nope"), "no voice 'xx-nope' (closest: "),
        (SpeechRequest("x", voice="en-us+nope"), "no voice variant 'nope' (closest: norbert"),
        (SpeechRequest("x", language="tlh"), "no language 'tlh' (closest: "),
        (SpeechRequest("x", voice="en-uss"), "(closest: en-us"),
    ],
)
def test_unknown_voices_languages_and_variants_name_the_closest(planner, request_, closest):
    with pytest.raises(SpeechError, match="espeak-ng has") as raised:
        planner.plan(request_)
    assert closest in str(raised.value) and "`embr voices` lists them" in str(raised.value)


def test_plans_are_deterministic_and_safe_from_many_threads():
    text = "Deterministic speech, from four threads at once."
    first = espeak.EspeakPlanner().plan(SpeechRequest(text, voice="en-us"))
    found: list = []

    def speak():
        found.append(espeak.EspeakPlanner().plan(SpeechRequest(text, voice="en-us")))  # new planners: no cache

    threads = [threading.Thread(target=speak) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(found) == 4
    for plan in found:
        assert plan == first and np.array_equal(plan.audio, first.audio) and plan.wav() == first.wav()


def test_the_kernel_finds_the_voice_and_plans_through_it():
    from embr_kernel import Kernel

    kernel = Kernel()
    assert "espeak" in kernel.speech_planners.names()
    voiced = kernel.speech_planner()
    plan = voiced(SpeechRequest(GUIDE, language="en-us"))
    assert plan.planner == "espeak" and plan.phonemes


def test_embr_voices_lists_them_by_language():
    from click.testing import CliRunner

    from embr_kernel.cli.main import cli

    german = CliRunner().invoke(cli, ["voices", "--language", "de"])
    assert german.exit_code == 0 and german.output.startswith("de  ") and "[espeak]" in german.output
    assert "variants (VOICE+VARIANT, e.g. de+" in german.output and " f3 " in german.output
    import json

    listed = json.loads(CliRunner().invoke(cli, ["voices", "--json", "--language", "en-us"]).output)
    assert [v["id"] for v in listed] == ["en-us", "en-us-nyc"] and listed[0]["planner"] == "espeak"
    none = CliRunner().invoke(cli, ["voices", "--language", "tlh"])
    assert none.exit_code == 0 and "no installed voice speaks 'tlh'" in none.output


def test_without_the_voice_speech_is_the_estimate_and_embr_voices_says_so():
    from embr_kernel import Config, Kernel
    from embr_kernel.cli.speech_commands import NO_VOICE, voice_lines
    from embr_kernel.contracts.speech import estimate

    kernel = Kernel(Config.load(use_working_directory=False, environ={"EMBR_DISABLE_PLUGINS": "embr-speech-espeak"}))
    assert voice_lines(kernel) == [NO_VOICE] and kernel.speech_planner().planner is estimate
    plan = kernel.speech_planner()(SpeechRequest(GUIDE))
    assert plan.planner == "estimate" and plan.audio is None and plan.curves is None and plan.visemes
