"""Lip-sync: phone tables for every espeak language, the dominance model's curves (timing at
60 fps, coarticulation, closure at bilabials, rest after speech) and the ramps reference."""

import warnings

import numpy as np
import pytest

from embr_kernel.contracts.speech import PAUSE, Phoneme, SpeechPlan, SpeechRequest

lipsync = pytest.importorskip("embr_lipsync", reason="embr-lipsync is not installed")

FRAME = 1 / 60
SENTENCES = {
    "en-us": "Hello, I am your virtual guide.",
    "en-gb": "The quick brown fox jumps over the lazy dog.",
    "de": "Guten Morgen, schöne Grüße aus München, ich heiße Jürgen.",
    "fr": "Bonjour, je suis votre guide virtuel, enchanté.",
    "es": "¿Dónde está la estación de trenes, señor?",
    "it": "Buongiorno, come stai? Gli gnocchi sono buoni.",
    "nl": "Goedemorgen, ik ben uw virtuele gids.",
    "pt": "Bom dia, eu sou o seu guia virtual. Obrigado!",
}


def plan_of(symbols_and_times) -> SpeechPlan:
    phonemes = tuple(Phoneme(s, a, b) for s, a, b in symbols_and_times)
    return SpeechPlan(phonemes[-1].end, (), (), phonemes)


@pytest.fixture(scope="module")
def voice():
    espeak = pytest.importorskip("embr_speech_espeak", reason="embr-speech-espeak is not installed")
    return espeak.EspeakPlanner()


@pytest.mark.parametrize("language", sorted(SENTENCES))
def test_every_phoneme_of_eight_languages_has_a_viseme(voice, language):
    plan = voice.plan(SpeechRequest(SENTENCES[language], language=language))
    table = lipsync.phone_set("ipa")
    with warnings.catch_warnings():
        warnings.simplefilter("error", lipsync.LipsyncWarning)
        for p in plan.phonemes:
            assert table.targets(p.symbol, language), p.symbol


@pytest.mark.parametrize("language", ["en-us", "de", "fr"])
def test_the_dominance_curves_follow_the_voice_at_60_fps(voice, language):
    plan = voice.plan(SpeechRequest(SENTENCES[language], language=language))
    curves, table = lipsync.dominance(plan, language), lipsync.phone_set("ipa")
    frames = np.arange(0.0, curves.times[-1], FRAME)
    weights = curves.at(frames)
    assert 0.0 <= weights.min() and weights.max() <= 1.0
    assert np.abs(np.diff(weights, axis=0)).max() <= 0.25  # no jumps between frames
    spoken = [p for p in plan.phonemes if p.symbol != PAUSE]
    during = (frames >= spoken[0].start) & (frames <= spoken[-1].end)
    assert ((weights[during] > 0.05).sum(axis=1) >= 2).mean() >= 0.5  # neighbours overlap
    assert weights[frames >= spoken[-1].end + 0.15].max() <= 0.05  # back to rest
    for p in spoken:
        (target, *more) = table.targets(p.symbol, language)
        if more or p.end - p.start < 2 * FRAME or target.dominance.alpha < 0.3 or not target.viseme:
            continue  # diphthongs, short ones and the weak ones take their neighbours' shape
        v = curves.morphs.index(target.viseme)
        assert curves.morphs[int(np.argmax(curves.at((p.start + p.end) / 2)))] == target.viseme, p
        window = (frames >= p.start - FRAME) & (frames <= p.end + FRAME)
        inside = weights[window, v]
        peak = int(np.argmax(inside))
        assert 0 < peak < len(inside) - 1 or inside[peak] >= weights[:, v][window.argmax() - 1], p  # peaks inside


def test_bilabials_close_even_when_short_and_rounding_anticipates():
    short_b = plan_of([("a", 0.0, 0.2), ("b", 0.2, 0.24), ("a", 0.24, 0.44)])
    curves = lipsync.dominance(short_b)
    assert curves.at(0.218)[curves.morphs.index("PhonB,M,P")] >= 0.6  # a 40 ms /b/
    soon = lipsync.dominance(plan_of([("s", 0.0, 0.12), ("uː", 0.12, 0.3), ("n", 0.3, 0.38), (PAUSE, 0.38, 0.5)]))
    seen = lipsync.dominance(plan_of([("s", 0.0, 0.12), ("iː", 0.12, 0.3), ("n", 0.3, 0.38), (PAUSE, 0.38, 0.5)]))
    rounded = soon.at(0.06)[soon.morphs.index("Phonooh,Q")]
    assert rounded >= 0.1 and "Phonooh,Q" not in seen.morphs  # "soon" rounds during its /s/, "seen" does not
    assert soon.morphs[int(np.argmax(soon.at(0.06)))] == "PhonD,S,T"  # still an /s/
    weak = plan_of([("a", 0.0, 0.15), ("h", 0.15, 0.23), ("a", 0.23, 0.4)])
    at_h = lipsync.dominance(weak).at(0.19)
    assert at_h.max() == at_h[lipsync.dominance(weak).morphs.index("Phonaah")]  # /h/ keeps the vowel's shape


def test_a_target_reaches_only_its_neighbourhood_so_long_speeches_cost_linear_time():
    alone = [("a", 0.0, 0.2), ("b", 0.2, 0.3), ("a", 0.3, 0.5)]
    later = [(PAUSE, 0.5, 8.0), ("o", 8.0, 8.2), ("m", 8.2, 8.3)]
    first, both = lipsync.dominance(plan_of(alone)), lipsync.dominance(plan_of(alone + later))
    frames = np.arange(0.0, 0.6, FRAME)
    columns = [both.morphs.index(m) for m in first.morphs]
    assert np.abs(both.at(frames)[:, columns] - first.at(frames)).max() <= 1e-6  # what says o-m 7.5 s later
    slowest = min(min(t.dominance.before, t.dominance.after) for t in lipsync.phone_set("ipa").phones.values())
    assert lipsync.model.REACH * slowest >= 18  # beyond REACH a dominance is below e^-18 of its strength


def test_diphthongs_are_two_targets_and_unknown_symbols_warn_once():
    table = lipsync.phone_set("ipa")
    assert [t.viseme for t in table.targets("aɪ")] == ["Phonaah", "Phoni"]
    assert [t.viseme for t in table.targets("ɔ̃ː")] == ["Phonoh"]  # diacritics and length marks retried without
    assert table.targets("ʁ", "fr-be")[0].viseme == "PhonR" and table.targets("ʁ", "de")[0].viseme == "PhonK"
    with pytest.warns(lipsync.LipsyncWarning, match="no viseme for phoneme '☃'"):
        assert table.targets("☃")[0].viseme == ""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        table.targets("☃")  # said once


def test_articulation_scales_and_the_ramps_model_is_a_reference():
    plan = plan_of([("m", 0.0, 0.08), ("a", 0.08, 0.3), ("ʃ", 0.3, 0.4), (PAUSE, 0.4, 0.6)])
    full, half = lipsync.dominance(plan), lipsync.dominance(plan, articulation=0.5)
    assert np.allclose(half.weights, full.weights * 0.5)
    ramps = lipsync.ramps(plan)
    assert 0.0 <= ramps.weights.min() and ramps.weights.max() <= 1.0 and not ramps.weights[-1].any()
    a = ramps.morphs.index("Phonaah")
    assert ramps.at(0.19)[a] == pytest.approx(0.9) and ramps.at(0.55)[a] == 0.0
    assert {m.name for m in lipsync.MODELS} == {"dominance", "ramps", "amplitude"}


def test_a_table_naming_no_viseme_is_refused(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(
        '[classes]\nv = { alpha = 1.0, before = 1.0, after = 1.0, centre = 0.5 }\n[phones]\n"a" = ["Mouth", 1.0, "v"]\n'
    )
    with pytest.raises(ValueError, match="bad.toml: phone 'a': 'Mouth' is not an EMBR viseme"):
        lipsync.tables.read_table(bad)
    known = "arpabet, ipa, x-sampa"
    with pytest.raises(LookupError, match=f"no lip-sync table for phone set 'klingon' \\(known: {known}\\)"):
        lipsync.phone_set("klingon")
