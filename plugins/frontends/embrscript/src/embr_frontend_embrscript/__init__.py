"""EMBRScript, the original EMBR animation language, as a front-end: text → motion description.

``parse(text, source)`` reads a whole script (every error collected, located; nothing returned
if any), :class:`IncrementalParser` reads one arriving in chunks, ``format_script`` writes the
canonical form (``parse(format_script(d)) == d``). Commands: ``embr fmt FILE`` (and ``embr check``,
from the kernel, reads scripts through this front-end; ``--dialect original`` flags its extensions).
"""

from __future__ import annotations

import re
from pathlib import Path

import click

import embr_kernel as embr
from embr_kernel.core.description import MAX_ERRORS

from . import dialect
from .formatter import format_script
from .parser import Accepted, IncrementalParser, Rejected, parse

__all__ = ["Accepted", "EmbrScript", "IncrementalParser", "Rejected", "format_file", "format_script", "parse"]

#: A top-level element at a line's start (CR, LF and CRLF all end lines).
_CLAIM = re.compile(r"(?:^|\r)[ \t]*(BEGIN\s+(K_POSE_SEQUENCE|NUCLEUS)\b|TIME_RESET\b)", re.MULTILINE)


class EmbrScript:
    name = "embrscript"
    extensions = (".embr",)
    dialects = dialect.DIALECTS  # embr check --dialect original

    def claims(self, text: str) -> bool:
        """EMBRScript's top-level elements at a line's start — in a file that is not XML (BML may
        hold inline EMBRScript)."""
        head = text[:200_000]
        return not head.lstrip("\ufeff \t\r\n").startswith("<") and _CLAIM.search(head) is not None

    def parse(self, text: str, source: str, max_errors: int = MAX_ERRORS):
        """``max_errors``: the most diagnostics reported (``embr check --max-errors``)."""
        return parse(text, source, max_errors)

    def format(self, script) -> str:
        return format_script(script)

    def dialect(self, script, name: str) -> list:
        """Warnings for what of ``script`` the dialect ``name`` lacks (:mod:`.dialect`)."""
        return dialect.original(script)


@embr.hookimpl
def register_frontends(register):
    register(EmbrScript())


def format_file(path: Path, output: Path | None = None) -> str:
    """The work of ``embr fmt``: the canonical form of an EMBRScript file, also written to
    ``output`` where given (checked before anything is read, so a bad output costs no parse)."""
    from embr_kernel.assets import files
    from embr_kernel.cli import read_text

    if output:
        files.check_output(output)
    text, _ = read_text(path)
    canonical = format_script(parse(text, str(path)))
    if output:
        files.write_text(output, canonical)
    return canonical


@click.command("fmt")
@click.argument("path", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("-o", "--output", type=click.Path(path_type=Path), help="Write here instead of printing.")
def fmt_command(path: Path, output: Path | None) -> None:
    """Print an EMBRScript file in canonical form (errors: nothing printed, exit 1)."""
    canonical = format_file(path, output)
    if not output:
        click.echo(canonical, nl=False)


@embr.hookimpl
def register_commands(cli: click.Group) -> None:
    cli.add_command(fmt_command)
