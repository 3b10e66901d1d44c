"""The ``embr`` command: the kernel's own commands plus every plugin's.

Plugins add subcommands through the ``register_commands`` hook; they are
looked up only when needed, so ``embr plugins`` and ``embr config`` work even
when a plugin is broken. Errors print one line and exit non-zero (2 for bad
configuration or usage); ``--debug`` shows the traceback. Every command but ``embr plugins``
checks the configuration against the loaded plugins first, and numeric options go through the
configuration's validator (:class:`Checked`), so the command line refuses what embr.toml refuses.
"""

from __future__ import annotations

import json
import sys
import traceback
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any, TextIO, TypeVar

import attrs
import click

from embr_kernel.core.errors import ConfigError, EmbrError, FileError
from embr_kernel.core.version import __version__
from embr_kernel.plugin_system.config import Config, parse_value
from embr_kernel.plugin_system.kernel import Kernel

#: A click command's function, as the decorators that add options take and return it.
F = TypeVar("F", bound=Callable[..., Any])


@attrs.define
class State:
    """What the group's options say, and the kernel they lead to (built once)."""

    config_path: Path | None = None
    overrides: list[tuple[str, Any, str]] = attrs.Factory(list)
    debug: bool = False
    commands_added: bool = False
    _kernel: Kernel | None = None
    _checked: bool = False

    @classmethod
    def from_params(cls, params: dict[str, Any]) -> State:
        overrides = [(key, params[key], f"--{key}") for key in ("renderer", "character", "skeleton") if params.get(key)]
        if params.get("poses"):
            overrides.append(("poses", [str(p) for p in params["poses"]], "--poses"))
        for item in params.get("settings") or ():
            key, sep, value = item.partition("=")
            if not sep or not key.strip():
                raise ConfigError(f"--set expects KEY=VALUE, got {item!r}")
            overrides.append((key.strip(), parse_value(value.strip(), f"--set {key.strip()}"), "--set"))
        return cls(params.get("config"), overrides, bool(params.get("debug")))

    def config(self) -> Config:
        return Config.load(self.config_path, overrides=self.overrides)

    @property
    def kernel(self) -> Kernel:
        if self._kernel is None:
            self._kernel = Kernel(self.config())
        return self._kernel

    @property
    def checked_kernel(self) -> Kernel:
        """The kernel, its configuration checked once against what the plugins declare (an
        option of the wrong type, ``enabled = "no"``, is refused by every command)."""
        kernel = self.kernel
        if not self._checked:
            kernel.check_config()
            self._checked = True
        return kernel


def current_kernel() -> Kernel:
    """The kernel of the running ``embr`` command (for plugins' commands), its configuration checked."""
    return _state(click.get_current_context()).checked_kernel


class Checked(click.ParamType):
    """An option's value through one of the configuration's checks (a
    :class:`~embr_kernel.plugin_system.config_keys.Number`,
    :func:`~embr_kernel.plugin_system.config_keys.frame_size`): a bad value is one line naming the option, exit 2.
    ``keep_text``: the option keeps the text it was given (the check only validates it)."""

    def __init__(self, check: Callable[[Any, str], Any], name: str = "number", keep_text: bool = False):
        self.check, self.name, self.keep_text = check, name, keep_text

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        what = max(param.opts, key=len) if param is not None else self.name
        checked = self.check(value, what)
        return value if self.keep_text else checked


class OutputPath(click.ParamType):
    """A file or folder to write: never the empty name (which would mean the working folder)."""

    name = "path"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Path:
        if isinstance(value, Path):
            return value
        if not str(value).strip():
            what = max(param.opts, key=len) if param is not None else "output"
            raise FileError(f"{what}: an empty output name; give a file name")
        return Path(value)


def _state(ctx: click.Context) -> State:
    root = ctx.find_root()
    if not isinstance(root.obj, State):
        root.obj = State.from_params(root.params)
    return root.obj


def _add_plugin_commands(ctx: click.Context) -> None:
    state = _state(ctx)
    if not state.commands_added:
        state.commands_added = True
        root = ctx.find_root().command
        assert isinstance(root, click.Group)  # the embr group
        state.kernel.add_commands(root)


class EmbrGroup(click.Group):
    """Adds the plugins' commands the first time a command is looked up."""

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        if name not in ("plugins", "config"):  # the kernel's own work without plugin commands
            _add_plugin_commands(ctx)
        return super().get_command(ctx, name)

    def list_commands(self, ctx: click.Context) -> list[str]:
        try:
            _add_plugin_commands(ctx)
        except EmbrError:
            pass  # --help still lists the kernel's commands
        return super().list_commands(ctx)


@click.group(cls=EmbrGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, "--version", prog_name="embr", message="%(prog)s %(version)s (embr-kernel)")
@click.option(
    "--config",
    type=click.Path(dir_okay=False, exists=True, path_type=Path),
    help="Configuration file (default: ./embr.toml when present).",
)
@click.option("--renderer", metavar="NAME", help="Renderer to use (overrides embr.toml).")
@click.option(
    "--character",
    metavar="NAME|FILE.xml",
    help="Character to use (overrides embr.toml): an installed one, or a character configuration "
    "(one instance per character it defines).",
)
@click.option(
    "--skeleton",
    metavar="FILE.bvh[:FRAME]",
    help="The skeleton of a configured character that names none: that BVH frame is its rest pose.",
)
@click.option(
    "--poses",
    multiple=True,
    metavar="DIR",
    help="A folder of BVH files, each added to the characters as a stored pose and a clip (repeatable).",
)
@click.option(
    "--set",
    "settings",
    multiple=True,
    metavar="KEY=VALUE",
    help="Override any configuration key, e.g. --set blending.morph=weighted.",
)
@click.option("--debug", is_flag=True, help="Show tracebacks of errors.")
@click.pass_context
def cli(ctx: click.Context, **params: Any) -> None:
    """EMBR for Python: a real-time behaviour realizer for embodied agents."""
    _state(ctx)


@cli.command("plugins")
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
@click.pass_context
def plugins_command(ctx: click.Context, as_json: bool) -> None:
    """List the plugins: what each registered, and those that failed or were skipped."""
    _add_plugin_commands(ctx)
    kernel = _state(ctx).kernel
    try:
        kernel.check_config()
    except ConfigError as error:  # still list: the listing is how one finds out why
        click.echo(f"embr: warning: {error}", err=True)
    report = kernel.report()
    if as_json:
        click.echo(json.dumps(report, indent=2))
        return
    loaded = len(report["plugins"])
    click.echo(
        f"{loaded} plugin{'s' if loaded != 1 else ''} loaded, {len(report['failed'])} failed, "
        f"{len(report['skipped'])} skipped"
    )
    for p in report["plugins"]:
        origin = "built-in, " if p["builtin"] else ""
        click.echo(f"\n  {p['name']}  ({origin}{p['distribution']} {p['version']}, {p['license']})")
        for kind, names in p["registered"].items():
            click.echo(f"    {kind}: {', '.join(names)}")
        if p["commands"]:
            click.echo(f"    commands: {', '.join(p['commands'])}")
        click.echo(f"    hooks: {', '.join(p['hooks']) or '-'}")
    sections = [
        (
            "Failed",
            [
                f"{f['name']}  ({f['distribution']} {f['version']}) at {f['stage']}: {f['error']}"
                for f in report["failed"]
            ],
        ),
        ("Skipped", [f"{s['name']}  ({s['distribution']}): {s['reason']}" for s in report["skipped"]]),
        ("Not found (named in plugins.load)", report["not_found"]),
        ("Notes", report["notes"]),
    ]
    for title, lines in sections:
        if lines:
            click.echo(f"\n{title}:")
            for line in lines:
                click.echo(f"  {line}")


@cli.command("config")
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
@click.pass_context
def config_command(ctx: click.Context, as_json: bool) -> None:
    """Show the effective configuration and where each value came from."""
    kernel = _state(ctx).kernel
    kernel.check_config()
    rows = [(key, s.value, s.source) for key, s in kernel.config.items()] + kernel.option_defaults()
    ignored = kernel.ignored_option_tables()
    if as_json:
        click.echo(
            json.dumps(
                {
                    "file": str(kernel.config.path) if kernel.config.path else None,
                    "settings": {k: {"value": v, "source": s} for k, v, s in rows},
                    "ignored_tables": ignored,
                },
                indent=2,
            )
        )
        return
    click.echo(f"# configuration file: {kernel.config.path or 'none'}")
    width = max(len(k) + len(_toml(v)) for k, v, _ in rows) + 3
    for key, value, source in rows:
        click.echo(f"{key} = {_toml(value)}".ljust(width) + f" # {source}")
    for table in ignored:
        click.echo(f"# [{table}] is ignored: that implementation is not installed")


def _toml(value: Any) -> str:
    return "(all)" if value is None else json.dumps(value)


def main(argv: list[str] | None = None) -> None:
    """Entry point of the ``embr`` script."""
    args = sys.argv[1:] if argv is None else argv
    debug = "--debug" in args
    previous = warnings.showwarning
    if not debug:
        warnings.showwarning = _show_warning
    try:
        code = cli.main(args=args, prog_name="embr", standalone_mode=False)
    except click.exceptions.Exit as exit_:
        code = exit_.exit_code
    except click.ClickException as error:
        error.show()
        code = error.exit_code
    except click.Abort:
        click.echo("Aborted.", err=True)
        code = 1
    except EmbrError as error:
        if debug:
            traceback.print_exc()
        click.echo(f"embr: error: {error}", err=True)
        code = error.exit_code
    except Exception as error:  # never a bare traceback for the user
        if debug:
            traceback.print_exc()
        click.echo(
            f"embr: internal error: {type(error).__name__}: {error} (run with --debug for the traceback)", err=True
        )
        code = 1
    finally:
        warnings.showwarning = previous
    sys.exit(code if isinstance(code, int) else 0)


def _show_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: TextIO | None = None,
    line: str | None = None,
) -> None:
    """A warning as one line of the command's own (``--debug``: Python's form, with where it came from)."""
    click.echo(f"embr: warning: {message}", err=True)
