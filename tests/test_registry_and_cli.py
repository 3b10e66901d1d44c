"""Name-keyed registries (overrides, aliases, hints) and the embr command."""

import json

import pytest

from embr_kernel import Config, Kernel, UnknownNameError
from embr_kernel.plugin_system.kinds import KINDS
from embr_kernel.plugin_system.registry import Registry

from .conftest import run_embr

OVERRIDE_PRIORITY = """
    import attrs
    import embr_kernel as embr
    from embr_kernel.contracts.blending import PriorityOverride

    @embr.hookimpl
    def register_blend_policies(register):
        register(attrs.evolve(PriorityOverride(), description="my own priority"))
"""

CHARACTERS = """
    import embr_kernel as embr

    class Package:
        def __init__(self, name, aliases=()):
            self.name, self.aliases = name, aliases
        def load(self):
            return self.name

    @embr.hookimpl
    def register_characters(register):
        register(Package("{name}", {aliases}))
"""

COMMANDS = """
    import click
    import embr_kernel as embr

    @embr.hookimpl
    def register_commands(cli):
        @cli.command()
        @click.argument("who")
        def greet(who):
            "Say hello."
            click.echo(f"hello {who}")

        @cli.command()
        def explode():
            "Fail unexpectedly."
            raise ZeroDivisionError("oops")

        @cli.command("config")
        def config_clash():
            pass
"""


def kernel():
    return Kernel(Config.load(use_working_directory=False, environ={}))


def test_a_built_in_yields_to_an_installed_plugin_of_the_same_name(fake_site):
    fake_site.add("my-priority", OVERRIDE_PRIORITY, distribution="my-priority")
    k = kernel()
    assert k.blend_policies.get("priority").description == "my own priority"
    assert "blend policy 'priority': my-priority wins over embr-kernel (built-in)" in k.report()["notes"]
    result = run_embr("plugins", env=fake_site.env())
    assert "blend policy 'priority': my-priority wins over embr-kernel (built-in)" in result.stdout


def kernel_without_default_character():
    return Kernel(Config.load(use_working_directory=False, environ={"EMBR_DISABLE_PLUGINS": "embr-character-default"}))


def test_a_name_beats_an_alias(fake_site):
    fake_site.add("default-character", CHARACTERS.format(name="default", aliases=("Amber", "Alfonse")))
    k = kernel_without_default_character()
    assert k.characters.get("Amber").load() == "default"
    fake_site.add("amber-character", CHARACTERS.format(name="Amber", aliases=()))
    k = kernel_without_default_character()
    assert k.characters.get("Amber").load() == "Amber" and k.characters.get("Alfonse").load() == "default"
    listed = {p["name"]: p["registered"] for p in k.report()["plugins"]}
    assert listed["default-character"] == {"character": ["Alfonse (alias)", "Amber (alias)", "default"]}


def test_unknown_names_list_the_available_and_hint_the_distribution():
    registry = Registry(KINDS[4], hints={"blinking": "embr-autonomous-blinking"})
    with pytest.raises(
        UnknownNameError,
        match=r"unknown behaviour 'blinking'; no behaviour is installed; "
        r"install it with: pip install embr-autonomous-blinking",
    ):
        registry.get("blinking")
    with pytest.raises(
        UnknownNameError,
        match=r"unknown blend policy 'prority' \(did you mean 'priority'\?\); "
        r"available: priority, weighted",
    ):
        kernel().blend_policies.get("prority")


def test_disabled_repository_plugin_is_hinted_when_asked_for():
    k = Kernel(Config.load(use_working_directory=False, environ={"EMBR_DISABLE_PLUGINS": "embr-autonomous-blinking"}))
    with pytest.raises(UnknownNameError, match="pip install embr-autonomous-blinking"):
        k.behaviours.get("blinking")


def test_version_and_help():
    result = run_embr("--version")
    assert result.returncode == 0 and result.stdout.startswith("embr 0.1.0")
    for args in (["--help"], ["plugins", "--help"], ["config", "-h"]):
        result = run_embr(*args)
        assert result.returncode == 0 and "Usage: embr" in result.stdout, args


def test_plugin_commands_run_and_errors_stay_one_line(fake_site):
    fake_site.add("greeter", COMMANDS, distribution="greeter-dist")
    env = fake_site.env()
    assert run_embr("greet", "Amber", env=env).stdout == "hello Amber\n"
    assert "greet" in run_embr("--help", env=env).stdout
    result = run_embr("explode", env=env)
    assert result.returncode == 1
    assert result.stderr == ("embr: internal error: ZeroDivisionError: oops (run with --debug for the traceback)\n")
    assert "Traceback" in run_embr("--debug", "explode", env=env).stderr
    report = json.loads(run_embr("plugins", "--json", env=env).stdout)
    greeter = next(p for p in report["plugins"] if p["name"] == "greeter")
    assert greeter["commands"] == ["explode", "greet"]
    assert "command 'config' of greeter-dist is left out: the name is taken" in report["notes"]


def test_unknown_command_is_a_usage_error():
    result = run_embr("frobnicate")
    assert result.returncode == 2 and "No such command 'frobnicate'" in result.stderr


def test_a_broken_plugin_does_not_stop_other_commands(fake_site):
    fake_site.add("broken", "raise RuntimeError('bad plugin')\n")
    fake_site.add("greeter", COMMANDS)
    assert run_embr("greet", "you", env=fake_site.env()).stdout == "hello you\n"


def test_an_installed_character_named_amber_wins_over_the_default_alias(fake_site):
    pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")
    fake_site.add("amber-character", CHARACTERS.format(name="Amber", aliases=()))
    k = kernel()
    assert k.characters.get("Amber").load() == "Amber"
    assert k.characters.resolve("Alfonse").distribution == "embr-character-default"
    assert any(
        "character 'Amber': amber-character wins over embr-character-default (alias)" in n for n in k.report()["notes"]
    )
    listed = run_embr("character", "list", env=fake_site.env()).stdout
    assert "Amber (taken by another character)" in listed


def test_embr_checks_work_is_a_plain_function(tmp_path):
    pytest.importorskip("embr_frontend_embrscript", reason="embr-frontend-embrscript is not installed")
    from embr_kernel.cli.script_commands import check_scripts

    (tmp_path / "good.embr").write_text("TIME_RESET\n")
    (tmp_path / "bad.embr").write_text("BEGIN K_POSE_SEQUENCE\n  WIGGLE\nEND\n")
    report = check_scripts(Kernel(Config.load(use_working_directory=False, environ={})), [tmp_path])
    assert report.counts["files"] == 2 and report.errors >= 1
    assert [p.name for p, _, ds in report.files if any(x.severity == "error" for x in ds)] == ["bad.embr"]
    assert report.as_json(ok=False)["errors"] == report.errors and report.summary()[0].startswith("2 files")


def test_the_track_character_and_snapshot_commands_work_in_plain_functions(tmp_path):
    pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")
    from embr_kernel.cli.character_commands import installed_characters
    from embr_kernel.cli.render_commands import posed
    from embr_kernel.cli.track_commands import describe_tracks, track_from_poses
    from embr_kernel.output.track import Scene

    kernel = Kernel(Config.load(use_working_directory=False, environ={}))
    assert installed_characters(kernel)["default"]["distribution"] == "embr-character-default"
    character = kernel.character()
    pose = posed(character, (), {character.layout.morph_names[0]: 0.5}, {})
    assert pose.morph[0] == 0.5
    track = track_from_poses(kernel, (), seconds=0.5, fps=10.0)
    assert track.frames == 6 and track.duration == pytest.approx(0.5)
    (row,) = describe_tracks(kernel, Scene((track,), {}))
    assert row["frames"] == 6 and row["problems"] == []
