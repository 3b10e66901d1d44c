"""A plan's mouth as key poses: played as the engine plays key poses (each morph a key pose names
ramps from the key pose before, whichever morphs that one named), every morph stays within the
tolerance of its curve; the sequence is strictly timed from 1 ms on."""

import numpy as np
import pytest

from embr_kernel.core import description as d
from embr_kernel.core.mouth import TOLERANCE, mouth_keys, mouth_sequence
from embr_kernel.core.speech import SpeechPlan, Viseme, VisemeCurves


def _curves(seed: int) -> VisemeCurves:
    rng = np.random.default_rng(seed)
    times = np.arange(0, 2.0, 0.01)
    morphs = ("PhonB,M,P", "Phonaah", "PhonF,V", "Phoneh")
    weights = np.zeros((len(times), len(morphs)))
    for v in range(len(morphs)):  # bumps of random height, width and place
        for _ in range(4):
            c, w, h = rng.uniform(0.1, 1.9), rng.uniform(0.03, 0.2), rng.uniform(0.1, 1.0)
            weights[:, v] += h * np.exp(-(((times - c) / w) ** 2))
    return VisemeCurves(times, morphs, np.clip(weights, 0, 1))


def _played(keys, morph: str, times: np.ndarray) -> np.ndarray:
    """What the engine's key-pose ramps give ``morph`` at ``times``."""
    value, last, points = 0.0, 0.0, [(0.0, 0.0)]
    for t, morphs in keys:
        if morph in morphs:
            points.append((last, value))  # held until the key pose before, then ramps to this one
            value = morphs[morph]
        last = t
        points.append((t, value))
    ts, vs = np.array(points).T
    return np.interp(times, ts, vs)


@pytest.mark.parametrize("seed", range(5))
def test_every_morph_follows_its_curve_within_the_tolerance(seed):
    curves = _curves(seed)
    keys = mouth_keys(curves, also=(0.5, 1.234))
    assert [t for t, _ in keys] == sorted({t for t, _ in keys}) and {0.5, 1.234} <= {t for t, _ in keys}
    for v, morph in enumerate(curves.morphs):
        played = _played(keys, morph, curves.times)
        assert np.abs(played - curves.weights[:, v]).max() <= TOLERANCE + 1e-3, morph


def test_the_sequence_is_strictly_timed_and_an_estimate_opens_and_closes():
    plan = SpeechPlan(1.0, (), visemes=(Viseme("Phonaah", 0.0), Viseme("PhonB,M,P", 0.0005), Viseme("Phoni", 0.5)))
    sequence = mouth_sequence(plan, "Amber", d.Start("relative", 200.0))
    times = [k.time_point.value for k in sequence.elements]
    assert sequence.start == d.Start("relative", 200.0) and sequence.character == "Amber"
    assert times[0] == 1.0 and all(a < b for a, b in zip(times, times[1:], strict=False))
    assert all(k.time_point.relative for k in sequence.elements)
    last = {c.morph: c.value for c in sequence.elements[-1].constraints}
    assert last == {"Phonaah": 0.0, "PhonB,M,P": 0.0, "Phoni": 0.0} and times[-1] == 1000.0
