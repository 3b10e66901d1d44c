"""The documentation tells the truth: hooks documented, README example runs."""

import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

from embr_kernel import Config, Kernel
from embr_kernel.plugin_system import hookspecs
from embr_kernel.plugin_system.kinds import KINDS

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def hook_names():
    return sorted(name for name in vars(hookspecs) if name.startswith("register_"))


def test_every_hook_is_documented():
    plugins_doc = (ROOT / "docs" / "plugins.md").read_text()
    architecture = (ROOT / "docs" / "architecture.md").read_text()
    for name in hook_names():
        spec = getattr(hookspecs, name)
        assert spec.__doc__ and len(spec.__doc__) > 40, name
        args = ", ".join(spec.__code__.co_varnames[: spec.__code__.co_argcount])
        assert f"### `{name}({args})`" in plugins_doc, name
        assert name in architecture, name
    assert sorted([kind.hook for kind in KINDS] + ["register_commands"]) == hook_names()


def code_block(starting_with, language):
    blocks = re.findall(rf"```{language}\n(.*?)```", README, re.S)
    return next(b for b in blocks if b.startswith(starting_with))


def test_readme_plugin_example_runs_as_a_third_party_plugin(fake_site, tmp_path):
    source = code_block("# embr_brow_flash.py", "python")
    project = tomllib.loads(code_block("# pyproject.toml", "toml"))
    ((name, module),) = project["project"]["entry-points"]["embr"].items()
    assert module == "embr_brow_flash" and len(source.strip().splitlines()) <= 30
    fake_site.add(name, source, distribution=project["project"]["name"], version=project["project"]["version"])
    config = tmp_path / "embr.toml"
    config.write_text(code_block("[behaviours.brow-flash]", "toml"))
    kernel = Kernel(Config.load(config, environ={}))
    listed = {p["name"]: p for p in kernel.report()["plugins"]}
    assert listed[name]["registered"] == {"behaviour": ["brow-flash"]}
    kernel.check_config()
    pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")
    from embr_kernel.engine import Engine

    track = Engine(kernel).bake(7.0, 60)["Amber"]
    brow = track.morph_weights[:, track.morph_names.index("ModBrowUpLeft")]
    assert brow.max() == pytest.approx(0.6, abs=0.01)  # the configured height: it moved the character
    assert np.sum((brow[1:] > 0) & (brow[:-1] == 0)) >= 1  # flashes, not a constant


def test_readme_lists_every_repository_plugin():
    for pyproject in sorted(ROOT.glob("plugins/*/*/pyproject.toml")):
        name = tomllib.loads(pyproject.read_text())["project"]["name"]
        assert f"`{name}`" in README, name
        assert f"-e {pyproject.parent.relative_to(ROOT)}" in (ROOT / "requirements.txt").read_text(), name
