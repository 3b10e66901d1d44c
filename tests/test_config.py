"""embr.toml: validation with located one-line errors, provenance, overrides."""

import json

import pytest

from embr_kernel import Config, ConfigError, Kernel

from .conftest import embr_env, run_embr
from .test_plugins import RENDERER_PLUGIN


def write(tmp_path, text):
    path = tmp_path / "embr.toml"
    path.write_text(text)
    return path


def one_line_error(result, *fragments):
    assert result.returncode == 2, (result.stdout, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr
    for fragment in fragments:
        assert fragment in lines[0]
    return lines[0]


def test_bad_toml_names_file_line_and_column(tmp_path):
    write(tmp_path, 'renderer = "moderngl"\ncharacter =\n')
    line = one_line_error(run_embr("config", cwd=tmp_path), "embr.toml:2:", "invalid TOML")
    assert line.startswith("embr: error: ")


def test_bad_toml_stops_every_command(tmp_path):
    write(tmp_path, "[plugins\n")
    one_line_error(run_embr("plugins", cwd=tmp_path), "embr.toml:1:", "invalid TOML")


def test_unknown_key_names_file_line_key_and_valid_keys(tmp_path):
    write(tmp_path, '# my setup\nrenderer = "moderngl"\nrendrer = "pyvista"\n')
    one_line_error(
        run_embr("config", cwd=tmp_path),
        "embr.toml:3:",
        "unknown key 'rendrer'",
        "did you mean 'renderer'",
        "valid keys: renderer, character",
    )


def test_unknown_nested_key_is_located(tmp_path):
    path = write(tmp_path, "[plugins]\ndisable = []\nstrictly = true\n")
    with pytest.raises(ConfigError, match=r"embr.toml:3: unknown key 'plugins.strictly'"):
        Config.load(path, environ={})


def test_wrong_type_is_an_error(tmp_path):
    path = write(tmp_path, '[plugins]\ndisable = "embr-autonomous-blinking"\n')
    with pytest.raises(ConfigError, match=r"embr.toml:2: plugins.disable must be a list of strings"):
        Config.load(path, environ={})


def test_unknown_renderer_name_lists_installed_ones(tmp_path, fake_site):
    fake_site.add("flat-renderer", RENDERER_PLUGIN)
    write(tmp_path, 'renderer = "flatt"\n')
    one_line_error(
        run_embr("config", cwd=tmp_path, env=fake_site.env()),
        "embr.toml:1:",
        "unknown renderer 'flatt'",
        "did you mean 'flat'",
        "available: flat",
    )


def test_unknown_renderer_with_none_installed(tmp_path):
    write(tmp_path, 'renderer = "nothing"\n')
    one_line_error(run_embr("config", cwd=tmp_path), "embr.toml:1:", "unknown renderer 'nothing'")


def test_unknown_blend_policy_from_the_command_line():
    one_line_error(
        run_embr("--set", "blending.morph=average", "config"),
        "--set: blending.morph: unknown blend policy 'average'",
        "available: priority, weighted",
    )


def test_effective_configuration_shows_sources(tmp_path):
    write(tmp_path, 'plugins.strict = false\n\n[blending]\nmorph = "weighted"\n')
    result = run_embr(
        "--set",
        "blending.shader=weighted",
        "config",
        "--json",
        cwd=tmp_path,
        env=embr_env(EMBR_DISABLE_PLUGINS="embr-autonomous-blinking"),
    )
    assert result.returncode == 0, result.stderr
    settings = json.loads(result.stdout)["settings"]
    assert settings["plugins.strict"] == {"value": False, "source": "embr.toml:1"}
    assert settings["blending.morph"] == {"value": "weighted", "source": "embr.toml:4"}
    assert settings["blending.shader"] == {"value": "weighted", "source": "--set"}
    assert settings["plugins.disable"] == {"value": ["embr-autonomous-blinking"], "source": "EMBR_DISABLE_PLUGINS"}
    assert settings["renderer"] == {"value": "moderngl", "source": "default"}
    text = run_embr("config", cwd=tmp_path).stdout
    assert 'blending.morph = "weighted"' in text and "# embr.toml:4" in text


def test_command_line_beats_file_and_explicit_config_path(tmp_path, fake_site):
    fake_site.add("flat-renderer", RENDERER_PLUGIN)
    path = tmp_path / "other.toml"
    path.write_text('renderer = "nothing"\n')
    result = run_embr("--config", str(path), "--renderer", "flat", "config", "--json", env=fake_site.env())
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["settings"]["renderer"] == {"value": "flat", "source": "--renderer"}


def test_missing_config_file_is_a_usage_error(tmp_path):
    result = run_embr("--config", str(tmp_path / "absent.toml"), "config")
    assert result.returncode == 2 and "does not exist" in result.stderr


def test_implementation_options_are_checked_against_declarations(tmp_path, fake_site):
    fake_site.add("flat-renderer", RENDERER_PLUGIN)
    path = write(tmp_path, '[renderers.flat]\ncolor = "red"\n')
    kernel = Kernel(Config.load(path, environ={}))
    with pytest.raises(
        ConfigError,
        match=r"embr.toml:2: unknown option 'color' for renderer 'flat' "
        r"\(did you mean 'colour'\?\); valid options: colour",
    ):
        kernel.check_config()
    path.write_text("[renderers.flat]\ncolour = 3\n")
    with pytest.raises(ConfigError, match="option 'colour' of renderer 'flat' must be str"):
        Kernel(Config.load(path, environ={})).check_config()
    path.write_text('[renderers.flat]\ncolour = "red"\n')
    kernel = Kernel(Config.load(path, environ={}))
    kernel.check_config()
    assert kernel.options("renderer", "flat") == {"colour": "red"}


def test_options_of_uninstalled_implementations_are_ignored(tmp_path):
    write(tmp_path, "[renderers.ogre]\nwindow_size = [640, 480]\n")
    result = run_embr("config", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "[renderers.ogre] is ignored" in result.stdout


def test_options_need_a_table_per_implementation(tmp_path):
    path = write(tmp_path, "[renderers]\nmsaa = 4\n")
    with pytest.raises(
        ConfigError,
        match=r"embr.toml:2: unknown key 'renderers.msaa' \(options go in a "
        r"table per implementation: \[renderers.<name>\]\)",
    ):
        Config.load(path, environ={})


def test_choose_between_two_distributions(tmp_path, fake_site):
    fake_site.add("flat-a", RENDERER_PLUGIN, distribution="flat-a")
    fake_site.add("flat-b", RENDERER_PLUGIN, distribution="flat-b")
    write(tmp_path, 'renderer = "flat"\n')
    one_line_error(
        run_embr("config", cwd=tmp_path, env=fake_site.env()),
        "renderer 'flat' is registered by flat-a and flat-b",
        "[plugins.choose.renderer]",
    )
    write(tmp_path, 'renderer = "flat"\n[plugins.choose.renderer]\nflat = "flat-b"\n')
    kernel = Kernel(Config.load(tmp_path / "embr.toml", environ={}))
    assert kernel.renderers.resolve("flat").distribution == "flat-b"
    assert "renderer 'flat': flat-b wins over flat-a" in kernel.report()["notes"]


def test_environment_flags_are_validated():
    with pytest.raises(ConfigError, match="EMBR_STRICT_PLUGINS='maybe': expected 1 or 0"):
        Config.load(use_working_directory=False, environ={"EMBR_STRICT_PLUGINS": "maybe"})


def test_set_needs_key_and_value():
    one_line_error(run_embr("--set", "renderer", "config"), "--set expects KEY=VALUE")


def test_plugins_still_lists_with_an_unknown_name_and_warns(tmp_path):
    write(tmp_path, 'renderer = "nothing"\n')
    result = run_embr("plugins", cwd=tmp_path)
    assert result.returncode == 0
    assert result.stderr.startswith("embr: warning: embr.toml:1: renderer: unknown renderer 'nothing'")
    assert "plugins loaded" in result.stdout


def test_config_shows_declared_option_defaults(fake_site):
    fake_site.add("flat-renderer", RENDERER_PLUGIN)
    result = run_embr("config", env=fake_site.env())
    assert result.returncode == 0, result.stderr
    assert any(
        line.startswith('renderers.flat.colour = "grey"') and line.endswith("# default of flat-renderer")
        for line in result.stdout.splitlines()
    )
