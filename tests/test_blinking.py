"""The blinking behaviour: timing statistics, intensity, determinism."""

import math

import numpy as np
import pytest

from embr_kernel import Channel, Kernel, Pose, PoseLayout, UnknownNameError, parameter_defaults
from embr_kernel.contracts.behaviour import BehaviourFrame

from .behaviours import LayoutOnly, run_alone

blinking = pytest.importorskip("embr_autonomous_blinking", reason="embr-autonomous-blinking is not installed")

LAYOUT = PoseLayout(["root"], morph_names=["ModBlinkLeft", "ModBlinkRight", "ExpSmileOpen"])
FPS = 60


def bake(seconds=60.0, seed=7, **parameters):
    frames = run_alone(Kernel().behaviours.get("blinking"), LayoutOnly(LAYOUT), seconds, FPS, seed, **parameters)
    layers = [layer for frame in frames for layer in frame]
    assert all(layer.channel is Channel.MORPH and list(layer.indices) == [0, 1] and layer.yields for layer in layers)
    return np.array([frame[0].values[0] if frame else 0.0 for frame in frames])


def blink_count(closure):
    closed = closure > 0.5
    return int(np.sum(closed[1:] & ~closed[:-1]))


def test_blink_count_over_a_minute_matches_the_original_timing_model():
    # Each cycle is a 0.2 s blink plus a gap uniform in [0, 4] s: a renewal process
    # with mean μ = 2.2 s and variance σ² = 4²/12, so the count over T seconds is about
    # T/μ with standard deviation sqrt(T σ² / μ³). Allow four of them.
    mean_cycle, variance, seconds = 0.2 + 2.0, 16 / 12, 60.0
    expected, sd = seconds / mean_cycle, math.sqrt(seconds * variance / mean_cycle**3)
    for seed in (1, 2, 3):
        assert abs(blink_count(bake(seconds, seed)) - expected) < 4 * sd


def test_a_blink_closes_fully_for_about_200_ms():
    closure = bake(10.0, blinkProbability=1000.0)
    assert math.isclose(closure.max(), 1.0, abs_tol=0.02)
    start = np.argmax(closure > 0)
    length = np.argmax(closure[start:] == 0)
    assert 10 <= length <= 13  # 200 ms at 60 fps


def test_intensity_scales_the_closure():
    assert math.isclose(bake(10.0, blinkIntensity=0.5).max(), 0.5, abs_tol=0.01)
    assert bake(10.0, blinkIntensity=0.0).max() == 0.0


def test_zero_gap_blinks_continuously():
    assert blink_count(bake(2.0, blinkProbability=0.0)) == 10


def test_same_seed_same_blinks_different_seed_different_blinks():
    assert np.array_equal(bake(20.0, seed=5), bake(20.0, seed=5))
    assert not np.array_equal(bake(20.0, seed=5), bake(20.0, seed=6))


def test_a_clock_reset_restarts_the_schedule():
    running = blinking.Blinking().create(LayoutOnly(LAYOUT), np.random.default_rng(0), {})
    params = parameter_defaults(blinking.Blinking())
    pose = Pose.rest(LAYOUT)
    for i in range(600):
        running.update(BehaviourFrame(i / FPS, 1 / FPS, params, pose, pose, LayoutOnly(LAYOUT)))
    running.update(BehaviourFrame(0.0, 0.0, params, pose, pose, LayoutOnly(LAYOUT)))
    assert running.next_start <= 4.0


def test_a_character_without_eyelid_morphs_is_told_what_is_missing():
    with pytest.raises(UnknownNameError, match="unknown morph 'ModBlinkLeft'"):
        blinking.Blinking().create(LayoutOnly(PoseLayout(["root"])), np.random.default_rng(0), {})


def test_lid_closure_shape():
    assert blinking.lid_closure(0.0) == 0.0 and blinking.lid_closure(0.2) == 0.0
    assert math.isclose(blinking.lid_closure(0.08), 1.0)
    assert 0 < blinking.lid_closure(0.04) < 1 and 0 < blinking.lid_closure(0.15) < 1
