"""Segments' timing and fades, and the scalar actuator plugins driving a pose."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from embr_kernel import Channel, Kernel, Parameter, Pose, PoseLayout, Segment, UnknownNameError, blend_pose
from embr_kernel.contracts.actuator import ActuatorRequest, KeyTarget
from embr_kernel.core import description as d
from embr_kernel.core.speech import VisemeCurves

morph_plugin = pytest.importorskip("embr_actuator_morph", reason="embr-actuator-morph is not installed")

LAYOUT = PoseLayout(
    ["root"],
    morph_names=["ExpSmileOpen", "ModBlinkLeft"],
    shader_names=["blushing"],
    autonomous_names=["breathingFrequency"],
)


def test_segment_progress_hold_and_fades():
    s = Segment([], start=1.0, reach=2.0, hold=0.5, fade_in=0.2, fade_out=0.1)
    assert s.end == 2.5
    assert [s.progress(t) for t in (0.5, 1.0, 1.5, 2.0, 2.4)] == [0.0, 0.0, 0.5, 1.0, 1.0]
    assert s.weight(0.9) == 0.0 and s.weight(2.6) == 0.0
    assert math.isclose(s.weight(1.1), 0.5) and s.weight(1.5) == 1.0 and math.isclose(s.weight(2.45), 0.5)


def test_segment_rejects_impossible_times():
    with pytest.raises(ValueError, match="before its start"):
        Segment([], start=2.0, reach=1.0)
    with pytest.raises(ValueError, match="hold must be >= 0"):
        Segment([], start=0.0, reach=1.0, hold=-0.1)


def test_morph_segment_ramps_from_the_current_pose_and_holds():
    kernel = Kernel()
    actuator = morph_plugin.ramp(LAYOUT, {"ExpSmileOpen": 0.8})
    segment = Segment([actuator], start=0.0, reach=1.0, hold=1.0)
    pose = Pose.rest(LAYOUT)
    pose.morph[0] = 0.2  # the smile already there when the segment starts
    segment.begin(pose)
    policies = kernel.blend_policy_for()
    weights = [blend_pose(pose, segment.contributions(t, pose), policies).morph[0] for t in (0.0, 0.5, 1.0, 1.7)]
    assert np.allclose(weights, [0.2, 0.5, 0.8, 0.8])


def _sampler(morph_names, curves):
    layout = PoseLayout(["root"], morph_names=morph_names)
    request = ActuatorRequest(SimpleNamespace(layout=layout), (KeyTarget(1.0, (d.Lipsync(curves),)),))
    made = Kernel().actuators.get("lipsync").create(request)
    return layout, made


CURVES = VisemeCurves(
    np.array([0.0, 0.1, 0.2, 0.3]),
    ("PhonB,M,P", "Phonoh", "Phonaah"),
    np.array([[0, 0, 0], [1, 0.5, 0], [0, 0, 0.8], [0, 0, 0.0]]),
)


def test_lipsync_samples_its_curves_on_the_morphs_the_character_has():
    layout, (sampler,) = _sampler(["ExpSmileOpen", "Phonaah", "PhonB,M,P"], CURVES)
    assert sampler.channel is Channel.MORPH and list(sampler.indices) == [1, 2]  # no Phonoh on this face
    pose = Pose.rest(layout)
    pose.morph[2] = 0.4  # lips already closing when the mouth begins: it opens from there
    sampler.begin(pose)
    at = [sampler.sample(t / 0.3, pose) for t in (0.0, 0.05, 0.1, 0.15, 0.3)]
    assert np.allclose(at, [[0, 0.4], [0, 0.7], [0, 1], [0.4, 0.5], [0, 0]])


def test_lipsync_says_visemes_with_arkit_and_vrm_shapes_or_the_jaw_alone():
    arkit = ["jawOpen", "mouthClose", "mouthFunnel", "mouthPressLeft", "mouthPressRight", "mouthSmileLeft"]
    layout, (sampler,) = _sampler(arkit, CURVES)
    assert [layout.morph_names[i] for i in sampler.indices] == arkit[:5]  # the smile is not a viseme's
    sampler.begin(Pose.rest(layout))
    at_b, at_ah = sampler.sample(0.1 / 0.3, None), sampler.sample(0.2 / 0.3, None)
    assert np.allclose(at_b, [0.4 * 0.5, 0.4, 0.6 * 0.5, 0.4, 0.4])  # PhonB,M,P 1 and Phonoh 0.5
    assert np.allclose(at_ah, [0.8 * 0.6, 0, 0, 0, 0])  # Phonaah 0.8: the jaw
    layout, (sampler,) = _sampler(["aa", "ih", "ou", "ee", "oh"], CURVES)  # VRM's presets
    sampler.begin(Pose.rest(layout))
    assert np.allclose(sampler.sample(0.2 / 0.3, None), [0.8 * 0.8, 0.0]) and list(sampler.indices) == [0, 4]
    layout, (sampler,) = _sampler(["jawOpen"], CURVES)
    assert list(sampler.indices) == [0]
    assert _sampler(["ExpSmileOpen"], CURVES)[1] == []  # nothing to say it with


def test_morph_weights_are_clamped_to_ranges():
    actuator = morph_plugin.ramp(LAYOUT, {"ExpSmileOpen": 3.0, "ModBlinkLeft": -1.0})
    assert np.allclose(actuator.targets, [1.51, 0.0])  # the original's default range
    actuator = morph_plugin.ramp(LAYOUT, {"ExpSmileOpen": 3.0}, ranges={"ExpSmileOpen": (0.0, 1.0)})
    assert np.allclose(actuator.targets, [1.0])


def test_unknown_morph_names_the_closest():
    with pytest.raises(UnknownNameError, match="unknown morph 'ExpSmileOpn' \\(did you mean 'ExpSmileOpen'"):
        morph_plugin.ramp(LAYOUT, {"ExpSmileOpn": 1.0})


def test_sampling_before_begin_is_an_error():
    with pytest.raises(RuntimeError, match="before begin"):
        morph_plugin.ramp(LAYOUT, {"ExpSmileOpen": 1.0}).sample(0.5, Pose.rest(LAYOUT))


def test_shader_actuator_is_unclamped_unless_declared():
    shader = pytest.importorskip("embr_actuator_shader", reason="embr-actuator-shader is not installed")
    assert np.allclose(shader.ramp(LAYOUT, {"blushing": 2.0}).targets, [2.0])
    assert np.allclose(shader.ramp(LAYOUT, {"blushing": 2.0}, {"blushing": (0.0, 1.0)}).targets, [1.0])


def test_autonomous_parameter_actuator_clamps_to_the_declared_range():
    plugin = pytest.importorskip(
        "embr_actuator_autonomous_parameter", reason="embr-actuator-autonomous-parameter is not installed"
    )
    declared = [Parameter("breathingFrequency", 0.35, 0.0, 3.0, unit="Hz")]
    actuator = plugin.ramp(LAYOUT, {"breathingFrequency": 5.0}, declared)
    assert actuator.channel is Channel.AUTONOMOUS and np.allclose(actuator.targets, [3.0])


@pytest.mark.parametrize(
    "name, module, kinds",
    [
        ("morph", "embr_actuator_morph", ("MORPH_TARGET",)),
        ("lipsync", "embr_actuator_morph", ("LIPSYNC",)),
        ("shader", "embr_actuator_shader", ("SHADER",)),
        ("autonomous-parameter", "embr_actuator_autonomous_parameter", ("AUTONOMOUS_BEHAVIOR",)),
    ],
)
def test_actuator_types_name_the_constraint_kinds_they_realise(name, module, kinds):
    pytest.importorskip(module, reason=f"{module} is not installed")
    assert Kernel().actuators.get(name).constraint_kinds == kinds
