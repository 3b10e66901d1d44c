"""``embr bml …``: solve a block's timing, compile it to EMBRScript, upgrade an older file, show
what is supported, look up the lexicon.

The click commands only read their arguments and print; the work is done by the plain functions
beside them, which take typed arguments and return the report or the lines printed, so it can be
called and tested without a command line. ``register_commands`` (the package's hook) adds the
``bml`` group.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TypedDict

import click

from embr_kernel.contracts.resolve import check_names
from embr_kernel.core import description as d
from embr_kernel.core.character import Character
from embr_kernel.core.errors import EmbrError

from .frontend import DEFAULT_INSTANCE, configured_lexicon, parse, solve_text
from .lexicon import Gesture, HeadMovement, Lexicon, PosePart, Stance
from .solver import binding
from .support import ROWS, markdown
from .upgrade import needed, upgrade

#: The argument of the commands that read a BML file.
FILE = click.Path(exists=True, dir_okay=False, path_type=Path)
#: The lexicon's kinds of entry, in the order ``lexicon show`` looks a name up.
KINDS = ("gesture", "head", "face", "stance", "pose")


class SolvedBlock(TypedDict):
    """One block as ``embr bml solve --json`` prints it."""

    block: str
    syncs: dict[str, float]  # "behaviour:sync" → seconds from the block's start, to 0.1 ms
    dropped: dict[str, str]  # behaviour id → why
    binding: list[str]  # the constraints that hold with equality, each once


def solve_report(text: str, source: str) -> tuple[list[SolvedBlock], list[d.Diagnostic]]:
    """Every block of ``text`` solved, as ``embr bml solve`` reports it, and the diagnostics."""
    schedules, diagnostics = solve_text(text, source)
    report: list[SolvedBlock] = []
    for s in schedules:
        times = {f"{b}:{sync}": t for (b, sync), t in s.times.items()}
        report.append(
            {
                "block": s.block.id,
                "syncs": {name: round(t, 4) for name, t in times.items()},
                "dropped": dict(s.dropped),
                "binding": list(
                    dict.fromkeys(c.why for c in binding(s.differences, times | {"@block": 0.0}) if c.owner is not None)
                ),
            }
        )
    return report, diagnostics


def solve_lines(report: Iterable[SolvedBlock]) -> list[str]:
    """The report as text: each block's sync times, then its binding constraints and what was dropped."""
    lines = []
    for block in report:
        lines.append(f"block {block['block']}:")
        lines += [f"  {name:<32} {t:8.3f} s" for name, t in block["syncs"].items()]
        lines += [f"  binding: {c}" for c in block["binding"]]
        lines += [f"  dropped: {name}: {why}" for name, why in block["dropped"].items()]
    return lines


def compile_text(text: str, source: str, planner=None) -> tuple[str, tuple[d.Diagnostic, ...]]:
    """The canonical EMBRScript ``text`` compiles to, and the warnings reading it gave; its speech
    timed by ``planner`` (default: the text estimate), the mouth as morph keys where the voice's
    viseme curves bend."""
    from embr_frontend_embrscript import format_script

    script = parse(text, source, planner=planner, mouth="keys")
    return format_script(script), script.warnings


def upgrade_text(text: str, source: str) -> tuple[str, list[d.Diagnostic]] | None:
    """``text`` (pre-1.0 BML, or JSON) as BML 1.0, with a warning per construct upgraded or left
    out; None where it is BML 1.0 already."""
    return upgrade(text, source) if needed(text) else None


def support_lines() -> list[str]:
    """The support matrix as plain text, one feature a line."""
    return [
        f"{feature.replace('`', ''):<62} parsed: {parsed:<4} realized: {realized:<4} {notes}"
        for feature, parsed, realized, notes in ROWS
    ]


def lexicon_lines(lexicon: Lexicon) -> list[str]:
    """Every entry of ``lexicon`` with its aliases, then the action units and the files read."""
    lines = []
    for kind, table in (
        ("gesture", lexicon.gestures),
        ("head", lexicon.heads),
        ("face", lexicon.faces),
        ("stance", lexicon.stances),
        ("pose", lexicon.poses),
    ):
        for name in sorted(table):
            aliases = sorted(a for (k, a), n in lexicon.names.items() if k == kind and n == name and a != name.lower())
            lines.append(f"{kind:8} {name}" + (f"  ({', '.join(aliases)})" if aliases else ""))
    lines.append(f"au       {', '.join(sorted(lexicon.units, key=int))}")
    lines.append(f"files: {', '.join(str(f) for f in lexicon.files)}")
    return lines


def entry_lines(lexicon: Lexicon, name: str) -> list[str]:
    """The first entry named or aliased ``name`` (gesture, head, face, stance, pose) as the lexicon
    holds it; an EmbrError if there is none."""
    for kind in KINDS:
        try:
            entry = lexicon.find(kind, name)
        except LookupError:
            continue
        lines = [f"{kind} {entry.name}"]
        if isinstance(entry, Gesture):
            lines.append(f"  hands {entry.hands}; syncs {dict(entry.syncs)}; {entry.description}")
            for label, table in (("least", entry.shortest), ("most", entry.longest)):
                if table:
                    lines.append(f"  {label} seconds of the phase ending at: {dict(table)}")
            for side, keys in (("", entry.keys), (" (left hand)", entry.left)):
                for key in keys:
                    lines.append(f"  at {key.sync}{side}:")
                    lines += _constraint_lines(key.constraints)
        elif isinstance(entry, Stance):
            lines.append(f"  root displaced {list(entry.target)} m, leaning {entry.lean:g}°; {entry.description}")
        elif isinstance(entry, PosePart):
            lines.append(f"  written for {entry.part}; {entry.description}")
            lines += _constraint_lines(entry.constraints)
        elif isinstance(entry, HeadMovement):
            lines.append(f"  syncs {dict(entry.syncs)}; keys {list(entry.keys)}; period {entry.period} s")
        else:
            lines.append(f"  morphs {dict(entry.morphs)}")
        return lines
    raise EmbrError(f"no lexicon entry '{name}'")


def _constraint_lines(constraints: Iterable) -> list[str]:
    """A key pose's constraints in EMBRScript, indented under the entry they belong to."""
    from embr_frontend_embrscript import format_script

    key = d.KeyPose(d.TimePoint(100, True), tuple(constraints))
    lines = format_script(d.Script((d.Sequence(DEFAULT_INSTANCE, elements=(key,)),))).splitlines()
    first = next(i for i, line in enumerate(lines) if "TIME_POINT" in line) + 1
    shown = "\n".join(
        "    " + line.strip() if line.strip().startswith(("BEGIN", "END")) else "      " + line.strip()
        for line in lines[first:-2]
    )
    return shown.split("\n")


def check_lexicon(lexicon: Lexicon, character: Character) -> tuple[list[str], str]:
    """What of ``lexicon`` ``character`` lacks — each gesture's (either hand) and pose's body
    groups, joints and stored poses, each face's and action unit's morphs — one message each, and
    the summary line."""
    problems = []
    for name, entry in sorted(lexicon.gestures.items()):
        for mode in ("RIGHT_HAND", "LEFT_HAND"):
            poses = [
                d.KeyPose(d.TimePoint(100 * (n + 1), True), k.constraints) for n, k in enumerate(entry.for_hands(mode))
            ]
            problems += [f"gesture {name} ({mode}): {x.message}" for x in _missing(poses, character)]
    for name, pose in sorted(lexicon.poses.items()):
        problems += [
            f"pose {name}: {x.message}"
            for x in _missing([d.KeyPose(d.TimePoint(100, True), pose.constraints)], character)
        ]
    morphs = set(character.layout.morph_names)
    for table, label in ((lexicon.faces, "face"), (lexicon.units, "au")):
        for name, face in sorted(table.items()):
            problems += [f"{label} {name}: no morph '{m}' on {character.name}" for m in face.morphs if m not in morphs]
    summary = (
        f"{len(lexicon.gestures)} gestures, {len(lexicon.heads)} head movements, {len(lexicon.faces)} "
        f"faces, {len(lexicon.units)} action units, {len(lexicon.stances)} stances, {len(lexicon.poses)} "
        f"pose parts checked on {character.name}: {len(problems)} problems"
    )
    return problems, summary


def _missing(poses: Sequence[d.KeyPose], character: Character) -> list[d.Diagnostic]:
    """The names in these key poses (one sequence) that ``character`` cannot resolve."""
    script = d.Script((d.Sequence(DEFAULT_INSTANCE, elements=tuple(poses)),))
    return check_names(script, lambda _: character)


@click.group("bml")
def bml() -> None:
    """BML 1.0: solve a block's timing, compile it to EMBRScript, look up the lexicon."""


@bml.command("solve")
@click.argument("path", type=FILE)
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
def solve(path: Path, as_json: bool) -> None:
    """The solved time of every sync (seconds from the block's start), the constraints that hold
    with equality, and each behaviour's stretch against its nominal timing."""
    report, diagnostics = solve_report(_read(path), str(path))
    for x in diagnostics:
        click.echo(str(x), err=True)
    if as_json:
        click.echo(json.dumps(report, indent=2))
        return
    for line in solve_lines(report):
        click.echo(line)


@bml.command("compile")
@click.argument("path", type=FILE)
def compile_(path: Path) -> None:
    """Print the canonical EMBRScript a BML file compiles to (speech timed by the installed voice)."""
    from embr_kernel.cli import current_kernel

    script, warnings = compile_text(_read(path), str(path), current_kernel().speech_planner())
    for x in warnings:
        click.echo(str(x), err=True)
    click.echo(script, nl=False)


@bml.command("upgrade")
@click.argument("path", type=FILE)
def upgrade_(path: Path) -> None:
    """Print a pre-1.0 (EMBOTS, SmartBody, Greta) or JSON BML file as BML 1.0, with a located
    warning per construct upgraded or left out."""
    text = _read(path)
    upgraded = upgrade_text(text, str(path))
    if upgraded is None:
        click.echo(f"{path}: already BML 1.0", err=True)
        click.echo(text, nl=False)
        return
    written, notes = upgraded
    for x in notes:
        click.echo(str(x), err=True)
    click.echo(written)


@bml.command("support")
@click.option("--markdown", "as_markdown", is_flag=True, help="As a Markdown table (the README's).")
def support(as_markdown: bool) -> None:
    """What of BML 1.0 is parsed and realized."""
    if as_markdown:
        click.echo(markdown(), nl=False)
        return
    for line in support_lines():
        click.echo(line)


@bml.group("lexicon")
def lexicon_group() -> None:
    """The gesture, head, face and posture lexicon."""


@lexicon_group.command("list")
def lexicon_list() -> None:
    """Every entry, with its aliases."""
    from embr_kernel.cli import current_kernel

    for line in lexicon_lines(configured_lexicon(current_kernel())):
        click.echo(line)


@lexicon_group.command("show")
@click.argument("name")
def lexicon_show(name: str) -> None:
    """One entry (gesture, head, face, stance or pose lexeme) as the lexicon holds it."""
    from embr_kernel.cli import current_kernel

    for line in entry_lines(configured_lexicon(current_kernel()), name):
        click.echo(line)


@lexicon_group.command("check")
@click.option("--character", metavar="NAME", help="The character to check against (default: the configured one).")
def lexicon_check(character: str | None) -> None:
    """Every entry's body groups, joints, poses and morphs against a character."""
    from embr_kernel.cli import current_kernel

    kernel = current_kernel()
    loaded = kernel.character(character)
    problems, summary = check_lexicon(configured_lexicon(kernel), loaded)
    for message in problems:
        click.echo(message, err=True)
    click.echo(summary)
    if problems:
        raise SystemExit(1)


def _read(path: Path) -> str:
    """A BML file's text, bytes that are not UTF-8 replaced."""
    return path.read_text(encoding="utf-8", errors="replace")
