"""Plugins that break their contract are isolated (issue 18, item 9): a behaviour, actuator or blend
policy that returns a wrong value or a non-finite number is stopped at the boundary, reported once
with its plugin's name, and never written into a track; a front-end whose ``claims`` raises is
skipped; ``sys.exit()`` or ``KeyboardInterrupt`` in a plugin's import fails that plugin only."""

import functools
import importlib.util
import signal
import time

import numpy as np
import pytest

from embr_kernel import Channel, Config, Kernel
from embr_kernel.contracts.blending import entries_problem
from embr_kernel.core import kernels
from embr_kernel.core.errors import PluginWarning, ScriptError
from embr_kernel.engine import Engine, EventLog
from embr_kernel.plugin_system.plugins import PluginExit, plugin_code

from .conftest import run_embr

pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")
pytest.importorskip("embr_frontend_embrscript", reason="embr-frontend-embrscript is not installed")
pytest.importorskip("embr_actuator_morph", reason="embr-actuator-morph is not installed")

FPS = 10.0
SECONDS = 1.0
#: Wall-clock seconds any one case may take (the issue's bound for hostile input).
BOUND = 10.0

SMILE = (
    "BEGIN K_POSE_SEQUENCE\n  CHARACTER:Amber\n  START:0\n  BEGIN K_POSE\n    TIME_POINT:+400\n    HOLD:200\n"
    "    BEGIN MORPH_TARGET\n      MORPH_KEY:ExpSmileOpen\n      MORPH_VALUE:0.8\n    END\n  END\nEND\n"
)


def kernel(*overrides: tuple[str, object], **environ: str) -> Kernel:
    return Kernel(
        Config.load(
            use_working_directory=False, environ=environ, overrides=[(key, value, "test") for key, value in overrides]
        )
    )


def bake(engine: Engine, *scripts: str):
    """Bake ``scripts`` for SECONDS; the tracks, the warnings, and how long it took."""
    log = EventLog()
    engine.subscribe(log)
    began = time.perf_counter()
    for text in scripts:
        engine.submit(text, "test.embr")
    tracks = engine.bake(SECONDS, FPS)
    return tracks, [e.message for e in log.events if e.kind == "warning"], time.perf_counter() - began


def assert_finite(track) -> None:
    for values in (
        track.local_rotation,
        track.local_translation,
        track.world_position,
        track.world_rotation,
        track.morph_weights,
        track.shader_values,
        track.autonomous_values,
    ):
        assert np.isfinite(values).all()
    assert (np.linalg.norm(track.local_rotation, axis=-1) > 0.5).all()


# -- behaviours -----------------------------------------------------------------------------------

BEHAVIOUR = """
    import numpy as np
    import embr_kernel as embr
    from embr_kernel import Channel, Parameter
    from embr_kernel.contracts.behaviour import Layer

    class Bad:
        def update(self, frame):
            if frame.time < 0.3:
                return []  # fine at first: it is stopped when it goes wrong, mid-bake
            return {result}

    class BadType:
        name = "bad"
        parameters = (Parameter("badness", 1.0),)
        def create(self, character, rng, options):
            return Bad()

    @embr.hookimpl
    def register_behaviours(register):
        register(BadType())
"""

#: What a broken behaviour returns, and what the warning says of it.
BAD_LAYERS = {
    "int": ("42", "update returned int 42, not a sequence of Layer"),
    "none": ("None", "update returned NoneType None, not a sequence of Layer"),
    "string": ("'abc'", "update returned str 'abc', not a sequence of Layer"),
    "item": ("[42]", "update returned int 42 as item 0, not a Layer"),
    "index": (
        "[Layer(Channel.ROTATION, [frame.pose.layout.size(Channel.ROTATION)], [[0, 0, 0, 1]])]",
        "layer 0 has rotation index {joints}, outside 0..{last}",
    ),
    "negative index": ("[Layer(Channel.MORPH, [-1], [0.5])]", "layer 0 has morph index -1, outside 0..{morphs}"),
    "nan": (
        "[Layer(Channel.MORPH, [0, 1], [0.1, float('nan')])]",
        "layer 0 has a non-finite value nan for morph entry 1",
    ),
    "inf": (
        "[Layer(Channel.TRANSLATION, [2], [[0, float('inf'), 0]])]",
        "layer 0 has a non-finite value [0.0, inf, 0.0] for translation entry 2",
    ),
    "zero quaternion": (
        "[Layer(Channel.ROTATION, [3], [[0, 0, 0, 0]])]",
        "layer 0 has a zero quaternion [0.0, 0.0, 0.0, 0.0] for rotation entry 3",
    ),
    "weight": ("[Layer(Channel.MORPH, [0], [0.1], weight=float('nan'))]", "layer 0 has weight nan, outside [0, 1]"),
}


@pytest.mark.parametrize("case", BAD_LAYERS)
def test_a_behaviour_returning_a_wrong_value_is_stopped_once_and_the_bake_completes(fake_site, case):
    result, expected = BAD_LAYERS[case]
    fake_site.add("embr-bad-behaviour", BEHAVIOUR.format(result=result), version="2.0")
    engine = Engine(kernel())
    assert "bad" in engine.behaviours()
    tracks, warnings, took = bake(engine, SMILE)
    track = tracks["Amber"]
    assert track.frames == int(SECONDS * FPS) + 1 and took < BOUND
    assert_finite(track)
    assert "bad" not in engine.behaviours()
    (warning,) = [w for w in warnings if "'bad'" in w]
    joints = len(track.joint_names)
    problem = expected.format(joints=joints, last=joints - 1, morphs=len(track.morph_names) - 1)
    assert warning == (
        f"behaviour 'bad' failed and was stopped: {problem}; from plugin 'embr-bad-behaviour' (embr-bad-behaviour 2.0)"
    )


# -- actuators ------------------------------------------------------------------------------------

ACTUATOR = """
    import numpy as np
    import embr_kernel as embr
    from embr_kernel import Channel

    class Bad:
        kinematic = False
        {depth} = 0
        def __init__(self):
            self.channel, self.indices = Channel.{channel}, np.array({indices})
        def begin(self, pose):
            pass
        def sample(self, u, pose):
            return {result}

    @embr.hookimpl
    def register_actuators(register):
        register(embr.ActuatorType(name="morph", channel=Channel.MORPH, constraint_kinds=("MORPH_TARGET",),
                                   create=lambda request: [Bad()]))
"""

#: (channel, indices, what sample returns, what the warning says of it).
BAD_SAMPLES = {
    "nan": ("MORPH", [0], "np.array([np.nan])", "a non-finite value nan for morph entry 0"),
    "inf": ("MORPH", [0, 1], "np.array([0.0, np.inf])", "a non-finite value inf for morph entry 1"),
    "zero quaternion": (
        "ROTATION",
        [2],
        "np.zeros((1, 4))",
        "a zero quaternion [0.0, 0.0, 0.0, 0.0] for rotation entry 2",
    ),
    "shape": (
        "MORPH",
        [0],
        "np.zeros(3)",
        "raised ValueError('morph contribution has values of shape (3,), expected (1,)')",
    ),
    "string": ("MORPH", [0], "'abc'", "raised ValueError(\"could not convert string to float: 'abc'\")"),
    "index": ("MORPH", [10**6], "np.zeros(1)", "morph index 1000000, outside 0..{last}"),
    "raises": ("MORPH", [0], "1 / 0", "raised ZeroDivisionError('division by zero')"),
}


@pytest.mark.parametrize("case", BAD_SAMPLES)
def test_an_actuator_handing_over_unfit_values_is_refused_once_and_nothing_reaches_the_track(fake_site, case):
    channel, indices, result, expected = BAD_SAMPLES[case]
    fake_site.add("embr-bad-actuator", ACTUATOR.format(channel=channel, indices=indices, result=result, depth="depth"))
    engine = Engine(kernel(EMBR_DISABLE_PLUGINS="embr-actuator-morph"))
    assert engine.kernel.actuators.resolve("morph").plugin == "embr-bad-actuator"
    tracks, warnings, took = bake(engine, SMILE, SMILE)  # two segments of the broken actuator: one warning
    track = tracks["Amber"]
    assert track.frames == int(SECONDS * FPS) + 1 and took < BOUND
    assert_finite(track)
    (warning,) = [w for w in warnings if "actuator" in w]
    assert warning == (
        f"{channel.lower()} actuator Bad failed: {expected.format(last=len(track.morph_names) - 1)}; "
        "its segments are dropped; from plugin 'embr-bad-actuator' (embr-bad-actuator 1.0)"
    )


def test_an_actuator_missing_a_declared_attribute_is_refused_when_the_script_is_planned(fake_site):
    fake_site.add(
        "embr-bad-actuator", ACTUATOR.format(channel="MORPH", indices=[0], result="np.zeros(1)", depth="deepness")
    )  # a misspelled attribute
    engine = Engine(kernel(EMBR_DISABLE_PLUGINS="embr-actuator-morph"))
    with pytest.raises(ScriptError) as caught:
        engine.submit(SMILE, "smile.embr")
    assert str(caught.value).splitlines()[0] == (
        "smile.embr:7:5: error: actuator 'morph' made a Bad that is not an Actuator: it declares no integer depth (0 "
        "for one that is not kinematic); from plugin 'embr-bad-actuator' (embr-bad-actuator 1.0)"
    )
    assert engine.sequences() == 0


# -- blend policies -------------------------------------------------------------------------------

POLICY = """
    import numpy as np
    import embr_kernel as embr

    class Bad:
        name = "bad"
        description = "a broken third-party policy"
        def blend(self, base, contributions, channel):
            return {result}

    @embr.hookimpl
    def register_blend_policies(register):
        register(Bad())
"""

REACH = (
    "BEGIN K_POSE_SEQUENCE\n  CHARACTER:Amber\n  START:0\n  BEGIN K_POSE\n    TIME_POINT:+400\n    HOLD:200\n"
    "    BEGIN POSITION_CONSTRAINT\n      BODY_GROUP:rarm\n      JOINT:rhand\n      TARGET:-0.2;-0.3;0.35\n"
    "    END\n  END\nEND\n"
)

#: (channel, what blend returns, what the warning says of it).
BAD_BLENDS = {
    "nan": ("morph", "np.full_like(base, np.nan)", "returned a non-finite value nan for morph entry 0"),
    "shape": ("morph", "base[:1]", "returned shape (1,), expected ({size},)"),
    "string": ("morph", "'abc'", "returned str 'abc', not an array of numbers"),
    "raises": ("morph", "1 / 0", "raised ZeroDivisionError('division by zero')"),
    "zero quaternion": (
        "rotation",
        "np.zeros_like(base)",
        "returned a zero quaternion [0.0, 0.0, 0.0, 0.0] for rotation entry 0",
    ),
}


@functools.lru_cache
def priority_baseline(script: str):
    """The track of ``script`` with the built-in policies all along."""
    return bake(Engine(kernel()), script)[0]["Amber"]


@pytest.mark.parametrize("case", BAD_BLENDS)
def test_a_blend_policy_returning_unfit_values_is_replaced_by_priority_for_the_run(fake_site, case):
    channel, result, expected = BAD_BLENDS[case]
    fake_site.add("embr-bad-policy", POLICY.format(result=result))
    script = SMILE if channel == "morph" else REACH
    tracks, warnings, took = bake(Engine(kernel((f"blending.{channel}", "bad"))), script)
    track = tracks["Amber"]
    assert took < BOUND
    assert_finite(track)
    (warning,) = [w for w in warnings if "blend policy" in w]
    size = len(track.morph_names)
    assert warning == (
        f"blend policy 'bad' failed on channel {channel} and was replaced by 'priority' for this "
        f"run: {expected.format(size=size)}; from plugin 'embr-bad-policy' (embr-bad-policy 1.0)"
    )
    for name in ("local_rotation", "morph_weights"):
        assert np.array_equal(getattr(track, name), getattr(priority_baseline(script), name))


# -- front-ends -----------------------------------------------------------------------------------

FRONTEND = """
    import embr_kernel as embr

    class Grumpy:
        name = "grumpy"
        extensions = (".embr",)
        def claims(self, text):
            {claims}
        def parse(self, text, source):
            raise AssertionError("never chosen")

    @embr.hookimpl
    def register_frontends(register):
        register(Grumpy())
"""

BAD_CLAIMS = {
    "raises": ("raise RuntimeError('moody')", "its claims() raised RuntimeError('moody')"),
    "not a bool": ("return 'yes'", "its claims() returned str 'yes', not True or False"),
}


@pytest.mark.parametrize("case", BAD_CLAIMS)
def test_a_front_end_whose_claims_fails_is_skipped_with_a_warning_and_submits_work(fake_site, case):
    claims, expected = BAD_CLAIMS[case]
    fake_site.add("embr-grumpy-frontend", FRONTEND.format(claims=claims))
    engine = Engine(kernel())
    assert "grumpy" in engine.kernel.frontends
    for _ in range(2):  # not once only: every submit reads its script
        with pytest.warns(PluginWarning) as caught:
            engine.submit(SMILE, "smile.embr")
        (warning,) = [str(w.message) for w in caught]
        assert warning == (
            f"front-end 'grumpy' was skipped: {expected}; from plugin 'embr-grumpy-frontend' (embr-grumpy-frontend)"
        )
    assert engine.sequences() == 2


def test_embr_check_reads_a_script_beside_a_front_end_whose_claims_raises(fake_site, tmp_path):
    fake_site.add("embr-grumpy-frontend", FRONTEND.format(claims="raise RuntimeError('moody')"))
    (tmp_path / "smile.embr").write_text(SMILE)
    began = time.perf_counter()
    result = run_embr("check", str(tmp_path / "smile.embr"), env=fake_site.env())
    assert time.perf_counter() - began < 3 * BOUND  # a new process: its start-up included
    assert result.returncode == 0, result.stderr
    assert "1 files, 1 sequences, 1 key poses" in result.stdout
    assert "front-end 'grumpy' was skipped: its claims() raised RuntimeError('moody')" in result.stderr
    assert "Traceback" not in result.stderr
    warned = [x for x in result.stderr.splitlines() if "grumpy" in x]
    assert len(warned) == 1 and warned[0].startswith("embr: warning: front-end 'grumpy'")  # one line, ours


# -- exits and interrupts while a plugin loads ----------------------------------------------------

FINE = """
    import embr_kernel as embr
    from embr_kernel.contracts.blending import PriorityOverride
    import attrs

    @embr.hookimpl
    def register_blend_policies(register):
        register(attrs.evolve(PriorityOverride(), name="fine"))
"""

EXITS_REGISTERING = """
    import sys
    import embr_kernel as embr

    @embr.hookimpl
    def register_behaviours(register):
        sys.exit("no behaviours today")
"""


def add_exiting_plugins(fake_site) -> None:
    fake_site.add("embr-exits", "import sys\nsys.exit(3)\n")
    fake_site.add("embr-interrupts", "raise KeyboardInterrupt\n")
    fake_site.add("embr-exits-registering", EXITS_REGISTERING)
    fake_site.add("embr-fine", FINE)


def test_sys_exit_and_keyboard_interrupt_in_a_plugin_fail_that_plugin_only(fake_site):
    add_exiting_plugins(fake_site)
    handler = signal.getsignal(signal.SIGINT)
    k = kernel()
    failed = {f["name"]: (f["stage"], f["error"]) for f in k.report()["failed"]}
    assert failed == {
        "embr-exits": ("import", "SystemExit: 3"),
        "embr-interrupts": ("import", "KeyboardInterrupt"),
        "embr-exits-registering": ("register_behaviours", "SystemExit: no behaviours today"),
    }
    assert "fine" in k.blend_policies  # the plugin beside them loaded
    if importlib.util.find_spec("embr_autonomous_blinking") is not None:
        assert "blinking" in k.behaviours
    assert signal.getsignal(signal.SIGINT) is handler  # put back as it was


def test_embr_plugins_lists_the_rest_and_names_a_plugin_that_exits(fake_site):
    add_exiting_plugins(fake_site)
    result = run_embr("plugins", env=fake_site.env())
    assert result.returncode == 0, result.stderr
    assert "embr-exits  (embr-exits 1.0) at import: SystemExit: 3" in result.stdout
    assert "embr-interrupts  (embr-interrupts 1.0) at import: KeyboardInterrupt" in result.stdout
    assert "embr-exits-registering  (embr-exits-registering 1.0) at register_behaviours: SystemExit" in result.stdout
    assert "embr-fine  (embr-fine 1.0, ?)" in result.stdout  # no licence stated: ?
    assert "Traceback" not in result.stdout + result.stderr


def test_a_real_ctrl_c_while_a_plugin_loads_still_stops_the_program(fake_site):
    handler = signal.signal(signal.SIGINT, signal.default_int_handler)  # as in a terminal (a background job ignores it)
    try:
        with pytest.raises(KeyboardInterrupt):
            with plugin_code():
                signal.raise_signal(signal.SIGINT)  # as the terminal sends it
        with pytest.raises(PluginExit):
            with plugin_code():
                raise KeyboardInterrupt  # the plugin's own
        fake_site.add("embr-slow-import", "import signal\nsignal.raise_signal(signal.SIGINT)\n")
        with pytest.raises(KeyboardInterrupt):
            kernel()
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, handler)


# -- the check itself -----------------------------------------------------------------------------

CHECKED = [  # (channel, indices or None, values, size, the problem)
    (
        Channel.ROTATION,
        [5, 6],
        [[0, 0, 0, 1], [0, 0, 0, 1e-7]],
        9,
        "a zero quaternion [0.0, 0.0, 0.0, 1e-07] for rotation entry 6",
    ),
    (Channel.ROTATION, [5], [[-np.inf, 0, 0, 1]], 9, "a non-finite value [-inf, 0.0, 0.0, 1.0] for rotation entry 5"),
    (Channel.ROTATION, [5], [[1e200, 0, 0, 1e200]], 9, None),  # huge, but a direction
    (Channel.ROTATION, None, np.zeros((0, 4)), 0, None),
    (
        Channel.TRANSLATION,
        None,
        [[0, 0, 1e308], [0, np.nan, 0]],
        2,
        "a non-finite value [0.0, nan, 0.0] for translation entry 1",
    ),
    (Channel.MORPH, [1, -1], [0.5, 0.5], 5, "morph index -1, outside 0..4"),
    (Channel.MORPH, [1, 5], [0.5, np.nan], 5, "morph index 5, outside 0..4"),
    (Channel.MORPH, [4, 3], [0.0, np.inf], 5, "a non-finite value inf for morph entry 3"),
    (Channel.MORPH, [0, 1], [1e308, 1e308], 5, None),
]


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "numpy"])
def test_the_boundary_check_finds_the_same_with_or_without_the_compiled_loop(monkeypatch, compiled):
    if not compiled:
        monkeypatch.setattr(kernels, "_kernel", lambda name: None)  # every loop in its numpy form
    elif kernels.BACKEND != "numba":
        pytest.skip("numba is not installed")
    for channel, indices, values, size, expected in CHECKED:
        indices = None if indices is None else np.array(indices, dtype=np.intp)
        assert entries_problem(channel, indices, np.array(values, dtype=float), size) == expected
