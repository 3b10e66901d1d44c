"""Plugin discovery, listing, selection and isolation of broken plugins."""

import importlib.metadata
import json

import pytest

import embr_kernel as embr
from embr_kernel import Config, Kernel
from embr_kernel.core.errors import EmbrError

from .conftest import run_embr

REPOSITORY_PLUGINS = {
    "embr-actuator-morph": "actuator",
    "embr-actuator-shader": "actuator",
    "embr-actuator-autonomous-parameter": "actuator",
    "embr-autonomous-blinking": "behaviour",
}

BEHAVIOUR_PLUGIN = """
    import numpy as np
    import embr_kernel as embr

    class Nod:
        name = "nod"
        parameters = (embr.Parameter("nodRate", 1.0, 0.0),)
        def create(self, layout, rng):
            return self
        def update(self, time, parameters):
            return []

    @embr.hookimpl
    def register_behaviours(register):
        register(Nod())
"""

RENDERER_PLUGIN = """
    import numpy as np
    import embr_kernel as embr

    class Flat:
        name = "flat"
        capabilities = frozenset({"offscreen"})
        options = {"colour": "grey"}
        def open(self, characters, size, options):
            return self
        def draw(self, poses, camera):
            return np.zeros((2, 2, 3), np.uint8)
        def close(self):
            pass

    @embr.hookimpl
    def register_renderers(register):
        register(Flat())
"""


def kernel(**environ) -> Kernel:
    return Kernel(Config.load(use_working_directory=False, environ=environ))


def test_repository_plugins_are_discovered_with_versions():
    report = kernel().report()
    by_name = {p["name"]: p for p in report["plugins"]}
    for name, kind in REPOSITORY_PLUGINS.items():
        try:
            version = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            assert name not in by_name  # uninstalled: gone from the list
            continue
        assert by_name[name]["version"] == version == "0.1.0"
        assert by_name[name]["distribution"] == name
        assert kind in by_name[name]["registered"]
    builtin = by_name["embr_kernel.plugin_system.blend_policies"]
    assert builtin["builtin"] and builtin["version"] == embr.__version__
    assert builtin["registered"] == {"blend policy": ["priority", "weighted"]}
    assert report["failed"] == []


def test_third_party_plugin_is_discovered_listed_and_registers(fake_site):
    fake_site.add("nod-plugin", BEHAVIOUR_PLUGIN, distribution="nod-dist", version="2.3")
    fake_site.add("flat-renderer", RENDERER_PLUGIN)
    k = kernel()
    assert "nod" in k.behaviours and k.behaviours.get("nod").parameters[0].name == "nodRate"
    assert k.renderers.get("flat").open([], (2, 2), {}).draw([], None).shape == (2, 2, 3)
    listed = {p["name"]: p for p in k.report()["plugins"]}
    assert listed["nod-plugin"]["distribution"] == "nod-dist"
    assert listed["nod-plugin"]["version"] == "2.3"
    assert listed["nod-plugin"]["hooks"] == ["register_behaviours"]
    assert listed["flat-renderer"]["registered"] == {"renderer": ["flat"]}
    result = run_embr("plugins", "--json", env=fake_site.env())
    assert result.returncode == 0, result.stderr
    assert "nod-plugin" in {p["name"] for p in json.loads(result.stdout)["plugins"]}


def test_plugin_failing_on_import_is_listed_and_the_rest_works(fake_site):
    fake_site.add("broken", "import a_module_that_does_not_exist\n", distribution="broken-dist")
    fake_site.add("nod-plugin", BEHAVIOUR_PLUGIN)
    k = kernel()
    failed = k.report()["failed"]
    assert [(f["name"], f["distribution"], f["stage"]) for f in failed] == [("broken", "broken-dist", "import")]
    assert "a_module_that_does_not_exist" in failed[0]["error"]
    assert "nod" in k.behaviours and "priority" in k.blend_policies
    result = run_embr("plugins", env=fake_site.env())
    assert result.returncode == 0
    assert "broken  (broken-dist 1.0) at import: ModuleNotFoundError" in result.stdout
    assert "Traceback" not in result.stdout + result.stderr


def test_plugin_failing_while_registering_is_withdrawn_whole(fake_site):
    fake_site.add(
        "half",
        """
        import embr_kernel as embr
        from embr_kernel.contracts.blending import PriorityOverride
        import attrs

        @embr.hookimpl
        def register_blend_policies(register):
            register(attrs.evolve(PriorityOverride(), name="mine"))

        @embr.hookimpl
        def register_renderers(register):
            raise RuntimeError("no GPU here")
    """,
    )
    k = kernel()
    assert "mine" not in k.blend_policies  # what it registered before failing is gone
    (failure,) = k.report()["failed"]
    assert failure["stage"] == "register_renderers" and "no GPU here" in failure["error"]


def test_malformed_implementations_and_unknown_hooks_fail_the_plugin(fake_site):
    fake_site.add(
        "nameless",
        """
        import embr_kernel as embr

        @embr.hookimpl
        def register_renderers(register):
            register(object())
    """,
    )
    fake_site.add(
        "typo",
        """
        import embr_kernel as embr

        @embr.hookimpl
        def register_renderer(register):
            pass
    """,
    )
    failed = {f["name"]: f for f in kernel().report()["failed"]}
    assert "lacks name, capabilities, open" in failed["nameless"]["error"]
    assert "unknown hook register_renderer" in failed["typo"]["error"]


def test_strict_mode_makes_a_failing_plugin_fatal(fake_site):
    fake_site.add("broken", "raise ImportError('boom')\n")
    with pytest.raises(EmbrError, match="plugin broken .* failed at import: ImportError: boom"):
        kernel(EMBR_STRICT_PLUGINS="1")
    result = run_embr("plugins", env=fake_site.env(EMBR_STRICT_PLUGINS="1"))
    assert result.returncode == 1 and result.stderr.startswith("embr: error: plugin broken")


def test_load_plugins_allows_only_the_named(fake_site):
    fake_site.add("nod-plugin", BEHAVIOUR_PLUGIN)
    fake_site.add("flat-renderer", RENDERER_PLUGIN)
    report = kernel(EMBR_LOAD_PLUGINS="flat-renderer,missing-one").report()
    names = {p["name"] for p in report["plugins"]}
    assert "flat-renderer" in names and "nod-plugin" not in names
    assert "embr_kernel.plugin_system.blend_policies" in names  # built-ins always load
    assert {"name": "nod-plugin", "distribution": "nod-plugin", "reason": "not in plugins.load"} in report["skipped"]
    assert report["not_found"] == ["missing-one"]


def test_empty_load_plugins_loads_built_ins_only(fake_site):
    fake_site.add("nod-plugin", BEHAVIOUR_PLUGIN)
    report = kernel(EMBR_LOAD_PLUGINS="").report()
    assert report["plugins"] and all(p["builtin"] for p in report["plugins"])


def test_disable_plugins_skips_the_named(fake_site):
    fake_site.add("nod-plugin", BEHAVIOUR_PLUGIN)
    fake_site.add("flat-renderer", RENDERER_PLUGIN)
    k = kernel(EMBR_DISABLE_PLUGINS="nod-plugin, embr-autonomous-blinking")
    assert "nod" not in k.behaviours and "blinking" not in k.behaviours
    assert "flat" in k.renderers
    reasons = {s["name"]: s["reason"] for s in k.report()["skipped"]}
    assert reasons["nod-plugin"] == "in plugins.disable"
    result = run_embr("plugins", "--json", env=fake_site.env(EMBR_DISABLE_PLUGINS="nod-plugin"))
    assert "nod-plugin" not in {p["name"] for p in json.loads(result.stdout)["plugins"]}


def test_plugins_disabled_in_embr_toml(fake_site, tmp_path):
    fake_site.add("nod-plugin", BEHAVIOUR_PLUGIN)
    (tmp_path / "embr.toml").write_text('[plugins]\ndisable = ["nod-plugin"]\n')
    result = run_embr("plugins", "--json", cwd=tmp_path, env=fake_site.env())
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert "nod-plugin" in {s["name"] for s in report["skipped"]}
