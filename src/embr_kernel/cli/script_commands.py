"""``embr check``: read scripts with the front-end that claims them, report every error and warning."""

from __future__ import annotations

import collections
import functools
import inspect
import json
import re
from collections.abc import Callable, Collection, Iterable
from pathlib import Path
from typing import TYPE_CHECKING

import attrs
import click

from embr_kernel.assets.files import MAX_INPUT_BYTES, read_bytes
from embr_kernel.cli.main import current_kernel
from embr_kernel.contracts.frontend import Frontend, choose_frontend
from embr_kernel.contracts.resolve import check_names, check_nuclei
from embr_kernel.core import description as d
from embr_kernel.core.errors import ScriptError, UsageError
from embr_kernel.plugin_system.hookspecs import hookimpl

if TYPE_CHECKING:
    from embr_kernel.core.character import Character
    from embr_kernel.plugin_system.kernel import Kernel


def frontend_for(kernel: Kernel, path: Path, text: str, name: str | None) -> Frontend:
    """The front-end named, or the one claiming the file by content, then by extension."""
    return choose_frontend(kernel.frontends, str(path), text, name)


def script_files(paths: Iterable[Path], suffixes: Collection[str] = (".embr", ".bml")) -> list[Path]:
    """The files named, and below each directory those with one of ``suffixes`` (the installed
    front-ends' extensions)."""
    files: list[Path] = []
    for path in paths:
        if path.is_dir():
            files += sorted(p for p in path.rglob("*") if p.suffix.lower() in suffixes and p.is_file())
        else:
            files.append(path)
    return files


def read_text(path: Path) -> tuple[str, list[d.Diagnostic]]:
    """A script's text (a regular file of at most MAX_INPUT_BYTES, else a FileError), with a
    warning where it is not valid UTF-8."""
    data = read_bytes(path, MAX_INPUT_BYTES)
    if _other_xml_encoding(data):  # UTF-16 or a declared encoding: decoded as XML specifies
        from embr_kernel.assets.safe_xml import decode

        return decode(data, str(path)), []
    try:
        return data.decode("utf-8"), []
    except UnicodeDecodeError as error:
        line = data[: error.start].count(b"\n") + 1
        return data.decode("utf-8", errors="replace"), [
            d.Diagnostic(
                "warning", d.Location(str(path), line), f"invalid UTF-8 (byte {error.start}); read with replacements"
            )
        ]


def _other_xml_encoding(data: bytes) -> bool:
    """Whether ``data`` is XML in UTF-16 (a byte-order mark, or ``<?`` in two bytes) or declares an
    encoding other than UTF-8."""
    if data[:2] in (b"\xff\xfe", b"\xfe\xff") or data[:4] in (b"<\x00?\x00", b"\x00<\x00?"):
        return True
    head = data[:200].lstrip(b"\xef\xbb\xbf \t\r\n")
    found = re.match(rb"<\?xml[^>]*encoding\s*=\s*[\"']([A-Za-z0-9._-]+)[\"']", head)
    return found is not None and found.group(1).lower().replace(b"_", b"-") not in (b"utf-8", b"utf8")


def parse_capped(language: Frontend, text: str, source: str, max_errors: int) -> d.Script:
    """``language.parse``, given the diagnostic cap where the front-end takes one (EMBRScript)."""
    parse: Callable[..., d.Script] = language.parse  # its signature inspected: the protocol's has no cap
    if "max_errors" in inspect.signature(parse).parameters:
        return parse(text, source, max_errors=max_errors)
    return language.parse(text, source)


def summarise(script: d.Script, counts: collections.Counter[str], by_type: collections.Counter[str]) -> None:
    """Add the script's sequences, key poses and constraints to ``counts``, and what its front-end
    counted in the source (BML: behaviours by element) to ``by_type``."""
    by_type.update(dict(script.counts))
    counts["sequences"] += len(script.sequences)
    for sequence in script.sequences:
        for element in sequence.elements:
            counts["key poses" if isinstance(element, d.KeyPose) else "animations"] += 1
    for _, _, constraint in script.constraints():
        counts[type(constraint).__name__] += 1
    speeches = sum(isinstance(i, d.Speech) for i in script.items)
    if speeches:
        by_type["SPEECH"] += speeches


@click.command("check")
@click.argument("paths", nargs=-1, required=True, type=click.Path(exists=True, path_type=Path))
@click.option("--character", metavar="NAME", help="Also check every name against this character.")
@click.option("--frontend", metavar="NAME", help="Read the files as this language (default: by content).")
@click.option("--strict", is_flag=True, help="Warnings count as errors.")
@click.option(
    "--max-errors",
    type=click.IntRange(1, 1_000_000),
    default=d.MAX_ERRORS,
    show_default=True,
    help="Report at most this many errors and warnings per file, then how many more.",
)
@click.option(
    "--dialect",
    metavar="NAME",
    help="Also flag what this dialect lacks (original: the C++ EMBR's EMBRScript), as warnings.",
)
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
def check(
    paths: tuple[Path, ...],
    character: str | None,
    frontend: str | None,
    strict: bool,
    max_errors: int,
    dialect: str | None,
    as_json: bool,
) -> None:
    """Read scripts (FILE or DIR: every file below it in an installed front-end's format) and
    report errors and warnings;
    exit 0 when there are none (no warnings either with --strict), 1 otherwise."""
    kernel = current_kernel()
    if dialect is not None:
        known = sorted({n for f in kernel.frontends.implementations().values() for n in getattr(f, "dialects", ())})
        if dialect not in known:
            raise UsageError(f"no installed front-end knows dialect '{dialect}' (known: {', '.join(known) or 'none'})")
    report = check_scripts(kernel, paths, character, frontend, max_errors, dialect)
    failed = report.errors > 0 or (strict and report.warnings > 0)
    if as_json:
        click.echo(json.dumps(report.as_json(ok=not failed), indent=2))
    else:
        for _, _, diagnostics in report.files:
            for x in diagnostics:
                click.echo(str(x), err=x.severity == "error")
        for line in report.summary():
            click.echo(line)
    if failed:
        raise SystemExit(1)


@attrs.define
class CheckReport:
    """What ``embr check`` found: per file (path, front-end, diagnostics), and counts of what the
    scripts hold (``counts``), of the front-ends' own element kinds (``by_type``) and of languages."""

    files: list[tuple[Path, str, list[d.Diagnostic]]] = attrs.Factory(list)
    counts: collections.Counter[str] = attrs.Factory(collections.Counter)
    by_type: collections.Counter[str] = attrs.Factory(collections.Counter)
    languages: collections.Counter[str] = attrs.Factory(collections.Counter)

    @property
    def errors(self) -> int:
        return sum(1 for _, _, ds in self.files for x in ds if x.severity == "error")

    @property
    def warnings(self) -> int:
        return sum(1 for _, _, ds in self.files for x in ds if x.severity == "warning")

    def as_json(self, ok: bool) -> dict:
        return {
            "files": [
                {
                    "path": str(p),
                    "frontend": f,
                    "diagnostics": [
                        {
                            "severity": x.severity,
                            "line": x.location.line,
                            "column": x.location.column,
                            "message": x.message,
                        }
                        for x in ds
                    ],
                }
                for p, f, ds in self.files
            ],
            "summary": dict(self.counts),
            "frontends": dict(self.languages),
            "by_type": dict(self.by_type),
            "errors": self.errors,
            "warnings": self.warnings,
            "ok": ok,
        }

    def summary(self) -> list[str]:
        counts = self.counts
        kinds = ", ".join(
            f"{counts[k]} {k}" for k in sorted(counts) if k not in ("files", "sequences", "key poses", "animations")
        )
        lines = [
            f"{counts['files']} files, {counts['sequences']} sequences, {counts['key poses']} key poses, "
            f"{counts['animations']} animations; constraints: {kinds or 'none'}; "
            f"{self.errors} errors, {self.warnings} warnings"
        ]
        if len(self.languages) > 1 or self.by_type:
            lines.append("by front-end: " + ", ".join(f"{n} {name}" for name, n in sorted(self.languages.items())))
        if self.by_type:
            lines.append("source elements: " + ", ".join(f"{n} {k}" for k, n in sorted(self.by_type.items())))
        return lines


def _the(character: Character, name: str) -> Character:
    """Every instance name read as the one character checked against."""
    return character


def check_scripts(
    kernel: Kernel,
    paths: Iterable[Path],
    character: str | None = None,
    frontend: str | None = None,
    max_errors: int = d.MAX_ERRORS,
    dialect: str | None = None,
) -> CheckReport:
    """Read every script of ``paths`` (files, or directories searched for the installed front-ends'
    extensions) with the front-end that claims it, each name checked against ``character`` if given,
    and what ``dialect`` lacks flagged where its front-end knows that dialect."""
    loaded = kernel.character(character) if character else None
    report = CheckReport()
    suffixes = {e for f in kernel.frontends.implementations().values() for e in f.extensions} or {".embr"}
    parameters = [p.name for b in kernel.behaviours.implementations().values() for p in b.parameters]
    for path in script_files(paths, tuple(suffixes)):
        text, diagnostics = read_text(path)
        language = frontend_for(kernel, path, text, frontend)
        try:
            script = parse_capped(language, text, str(path), max_errors)
            diagnostics += list(script.warnings) + check_nuclei(script)
            summarise(script, report.counts, report.by_type)
            if loaded is not None:
                diagnostics += check_names(script, functools.partial(_the, loaded), parameters)
            flag = getattr(language, "dialect", None)  # a front-end's optional dialect(script, name)
            if flag is not None and dialect in getattr(language, "dialects", ()):
                diagnostics += flag(script, dialect)
        except ScriptError as error:
            diagnostics += error.diagnostics
        report.counts["files"] += 1
        report.languages[language.name] += 1
        report.files.append((path, language.name, diagnostics))
    return report


@hookimpl
def register_commands(cli: click.Group) -> None:
    for command in (check,):
        cli.add_command(command)
