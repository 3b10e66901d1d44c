"""BML 1.0 as a front-end: a block's behaviours, solved in time and compiled to EMBRScript.

``parse(text, source)`` reads every ``<bml>`` block (:mod:`.parser`), solves its timing
(:mod:`.timing` on :mod:`.solver`), and compiles it (:mod:`.compile`) to the motion description the
engine's factory plans like any script; diagnostics are located (``file:line:col``). Commands:
``embr bml solve FILE`` (the times, and the constraints that shaped them), ``embr bml compile FILE``
(the canonical EMBRScript), ``embr bml lexicon list|show``.
"""

from __future__ import annotations

import json
import re
from collections import Counter
from pathlib import Path

import attrs
import click

import embr_kernel as embr
from embr_kernel.core import description as d
from embr_kernel.core.errors import ScriptError

from .body import REFERENCE
from .compile import compile_block, expressive_syncs
from .context import CompileContext
from .extensions import BUILT_IN, handlers, lexicon_files
from .lexicon import Lexicon, default_lexicon
from .model import BML, BMLA, BMLT, PROJECT, Block
from .parser import COMPOSING, read
from .realizer import BMLRealizer
from .solver import binding
from .timing import BlockFailed, Schedule, schedule

__all__ = [
    "BMLRealizer",
    "Bml",
    "Block",
    "Lexicon",
    "Schedule",
    "compile_block",
    "parse",
    "read",
    "schedule",
    "solve_text",
]

#: Whom a block without a ``characterId`` is for where there is no scene (``parse``): the name the
#: original's scripts use, which the default character answers to.
DEFAULT_INSTANCE = "Amber"
_CLAIM = re.compile(r"<bml\b[^>]*xmlns(:\w+)?\s*=\s*[\"']" + re.escape(BML))
_OLDER = re.compile(r"^\s*(<\?xml[^>]*\?>\s*)?(<!--.*?-->\s*)*<(act|fml-apml|bml)\b", re.S)


def solve_text(
    text: str, source: str, lexicon: Lexicon | None = None, planner=None
) -> tuple[list[Schedule], list[d.Diagnostic]]:
    """Every block of ``text`` solved; raises :class:`ScriptError` if the XML is broken or a
    block's required parts cannot be met. ``planner``: a speech planner's ``plan`` (default: the
    text estimate, ``embr_kernel.contracts.speech.estimate``)."""
    from embr_kernel.contracts.speech import estimate

    lexicon = lexicon or default_lexicon()
    blocks, diagnostics = read(text, source)
    schedules = []
    for block in blocks:
        try:
            solved = schedule(block, lexicon, planner or estimate, expressive=expressive_syncs)
        except BlockFailed as failure:
            raise ScriptError(diagnostics + list(failure.diagnostics)) from None
        diagnostics += solved.diagnostics
        schedules.append(solved)
    return schedules, diagnostics


def parse(
    text: str, source: str = "<bml>", lexicon: Lexicon | None = None, planner=None, max_errors: int = d.MAX_ERRORS
) -> d.Script:
    """The motion description of every block in ``text``; its diagnostics are the script's warnings
    (a behaviour that breaks the standard is reported as an error and left out; the rest runs).
    At most ``max_errors`` diagnostics are kept, then one says how many more there were. Without a
    scene, each block is for its ``characterId`` (else :data:`DEFAULT_INSTANCE`) with the reference
    body (:data:`.body.REFERENCE`: the lexicon's targets as written)."""
    lexicon = lexicon or default_lexicon()
    try:
        schedules, diagnostics = solve_text(text, source, lexicon, planner)
    except ScriptError as error:
        raise ScriptError(d.capped(error.diagnostics, max_errors, "error")) from None
    items: list = []
    elements = handlers()
    for solved in schedules:
        script, problems = compile_block(
            CompileContext(solved, lexicon, solved.block.character or DEFAULT_INSTANCE, REFERENCE, elements=elements)
        )
        items += script.items
        diagnostics += problems
        for b in solved.realized:
            handler = elements.get(b.kind)
            if getattr(handler, "act", None) is not None and not _keys_of(handler, b, solved):
                diagnostics.append(
                    d.Diagnostic(
                        "warning",
                        b.location or d.Location(source, 1),
                        (
                            f"[CUSTOM_BEHAVIOUR_NOT_SUPPORTED] '{b.id}' acts on running blocks: it needs "
                            "embr_frontend_bml.BMLRealizer; read alone, it does nothing"
                        ),
                    )
                )
        for name in COMPOSING:
            if name in solved.block.extensions:
                diagnostics.append(
                    d.Diagnostic(
                        "warning",
                        solved.block.location or d.Location(source, 1),
                        (
                            "[CUSTOM_ATTRIBUTE_NOT_SUPPORTED] "
                            f"bmla:{name.split('}')[1]} schedules a block among others: "
                            "it needs embr_frontend_bml.BMLRealizer; read alone, the block starts now"
                        ),
                    )
                )
    counts = Counter({"bml blocks": len(schedules)})
    for solved in schedules:
        counts.update(f"<{_shown(b.kind)}>" for b in solved.block.behaviours)
    return attrs.evolve(
        d.Script(tuple(items), source=source),
        warnings=tuple(d.capped(diagnostics, max_errors)),
        counts=tuple(sorted(counts.items())),
    )


def _shown(kind: str) -> str:
    namespace, _, tag = kind[1:].partition("}") if kind.startswith("{") else ("", "", kind)
    return f"{ {BMLA: 'bmla', BMLT: 'bmlt', PROJECT: 'embr'}.get(namespace, namespace) }:{tag}" if namespace else tag


def _keys_of(handler, b, solved) -> list:
    made = getattr(handler, "keys", None)
    try:
        return made(b, {s: solved.time(b.id, s) for s in b.syncs if (b.id, s) in solved.times}) if made else []
    except LookupError:
        return []


def configured_lexicon(kernel) -> Lexicon:
    """The built-in lexicon with the plugins' lexicon files (:mod:`.extensions`), then those of
    ``[frontends.bml] lexicons`` (later entries win)."""
    files = lexicon_files(kernel.extensions_of("bml")) + [
        Path(f) for f in kernel.options("frontend", "bml").get("lexicons", [])
    ]
    return Lexicon(files) if files else default_lexicon()


class Bml:
    name = "bml"
    extensions = (".bml", ".xml")
    #: [frontends.bml] lexicons = ["mine.toml"]: more entries, later ones winning; targets = {lamp = [x, y, z]}:
    #: named gaze and pointing targets (world metres, :mod:`.targets`)
    options: dict[str, object] = {"lexicons": [], "targets": {}}

    def claims(self, text: str) -> bool:
        """BML 1.0 by its namespace, or an older encoding by its root (``<act>``, ``<fml-apml>``, a
        namespace-free ``<bml>``)."""
        head = text[:200_000]
        return _CLAIM.search(head) is not None or _OLDER.match(head) is not None

    def parse(self, text: str, source: str, max_errors: int = d.MAX_ERRORS) -> d.Script:
        """``max_errors``: the most diagnostics reported (``embr check --max-errors``)."""
        return parse(text, source, max_errors=max_errors)

    def session(self, engine) -> BMLRealizer:
        """Blocks submitted together (a bake of several files): composition among them, with the
        configured lexicon."""
        return BMLRealizer(engine, configured_lexicon(engine.kernel))


@embr.hookimpl
def register_frontends(register):
    register(Bml())


@embr.hookimpl
def register_frontend_extensions(register):
    for extension in BUILT_IN:
        register(extension)


@embr.hookimpl
def register_commands(cli):
    @cli.group("bml")
    def bml():
        """BML 1.0: solve a block's timing, compile it to EMBRScript, look up the lexicon."""

    @bml.command("solve")
    @click.argument("path", type=click.Path(exists=True, dir_okay=False, path_type=Path))
    @click.option("--json", "as_json", is_flag=True, help="Print JSON.")
    def solve(path, as_json):
        """The solved time of every sync (seconds from the block's start), the constraints that hold
        with equality, and each behaviour's stretch against its nominal timing."""
        schedules, diagnostics = solve_text(path.read_text(encoding="utf-8", errors="replace"), str(path))
        for x in diagnostics:
            click.echo(str(x), err=True)
        report = [
            {
                "block": s.block.id,
                "syncs": {f"{b}:{sync}": round(t, 4) for (b, sync), t in s.times.items()},
                "dropped": dict(s.dropped),
                "binding": list(
                    dict.fromkeys(
                        c.why
                        for c in binding(
                            s.differences, {f"{b}:{sync}": t for (b, sync), t in s.times.items()} | {"@block": 0.0}
                        )
                        if c.owner is not None
                    )
                ),
            }
            for s in schedules
        ]
        if as_json:
            click.echo(json.dumps(report, indent=2))
            return
        for block in report:
            click.echo(f"block {block['block']}:")
            for name, t in block["syncs"].items():
                click.echo(f"  {name:<32} {t:8.3f} s")
            for c in block["binding"]:
                click.echo(f"  binding: {c}")
            for name, why in block["dropped"].items():
                click.echo(f"  dropped: {name}: {why}")

    @bml.command("compile")
    @click.argument("path", type=click.Path(exists=True, dir_okay=False, path_type=Path))
    def compile_(path):
        """Print the canonical EMBRScript a BML file compiles to."""
        from embr_frontend_embrscript import format_script

        script = parse(path.read_text(encoding="utf-8", errors="replace"), str(path))
        for x in script.warnings:
            click.echo(str(x), err=True)
        click.echo(format_script(script), nl=False)

    @bml.command("upgrade")
    @click.argument("path", type=click.Path(exists=True, dir_okay=False, path_type=Path))
    def upgrade_(path):
        """Print a pre-1.0 (EMBOTS, SmartBody, Greta) or JSON BML file as BML 1.0, with a located
        warning per construct upgraded or left out."""
        from .upgrade import needed, upgrade

        text = path.read_text(encoding="utf-8", errors="replace")
        if not needed(text):
            click.echo(f"{path}: already BML 1.0", err=True)
            click.echo(text, nl=False)
            return
        upgraded, notes = upgrade(text, str(path))
        for x in notes:
            click.echo(str(x), err=True)
        click.echo(upgraded)

    @bml.command("support")
    @click.option("--markdown", "as_markdown", is_flag=True, help="As a Markdown table (the README's).")
    def support(as_markdown):
        """What of BML 1.0 is parsed and realized."""
        from .support import ROWS, markdown

        if as_markdown:
            click.echo(markdown(), nl=False)
            return
        for feature, parsed, realized, notes in ROWS:
            click.echo(f"{feature.replace('`', ''):<62} parsed: {parsed:<4} realized: {realized:<4} {notes}")

    @bml.group("lexicon")
    def lexicon_group():
        """The gesture, head, face and posture lexicon."""

    @lexicon_group.command("list")
    def lexicon_list():
        """Every entry, with its aliases."""
        from embr_kernel.cli import current_kernel

        lexicon = configured_lexicon(current_kernel())
        for kind, table in (
            ("gesture", lexicon.gestures),
            ("head", lexicon.heads),
            ("face", lexicon.faces),
            ("stance", lexicon.stances),
            ("pose", lexicon.poses),
        ):
            for name in sorted(table):
                aliases = sorted(
                    a for (k, a), n in lexicon.names.items() if k == kind and n == name and a != name.lower()
                )
                click.echo(f"{kind:8} {name}" + (f"  ({', '.join(aliases)})" if aliases else ""))
        click.echo(f"au       {', '.join(sorted(lexicon.units, key=int))}")
        click.echo(f"files: {', '.join(str(f) for f in lexicon.files)}")

    @lexicon_group.command("show")
    @click.argument("name")
    def lexicon_show(name):
        """One entry (gesture, head, face, stance or pose lexeme) as the lexicon holds it."""
        from embr_frontend_embrscript import format_script

        from embr_kernel.cli import current_kernel
        from embr_kernel.core.errors import EmbrError

        lexicon = configured_lexicon(current_kernel())

        def constraints(listed) -> None:
            key = d.KeyPose(d.TimePoint(100, True), tuple(listed))
            pose = d.Script((d.Sequence(DEFAULT_INSTANCE, elements=(key,)),))
            lines = format_script(pose).splitlines()
            first = next(i for i, line in enumerate(lines) if "TIME_POINT" in line) + 1
            click.echo(
                "\n".join(
                    "    " + line.strip() if line.strip().startswith(("BEGIN", "END")) else "      " + line.strip()
                    for line in lines[first:-2]
                )
            )

        for kind in ("gesture", "head", "face", "stance", "pose"):
            try:
                entry = lexicon.find(kind, name)
            except LookupError:
                continue
            click.echo(f"{kind} {entry.name}")
            if kind == "gesture":
                click.echo(f"  hands {entry.hands}; syncs {dict(entry.syncs)}; {entry.description}")
                for label, table in (("least", entry.shortest), ("most", entry.longest)):
                    if table:
                        click.echo(f"  {label} seconds of the phase ending at: {dict(table)}")
                for side, keys in (("", entry.keys), (" (left hand)", entry.left)):
                    for key in keys:
                        click.echo(f"  at {key.sync}{side}:")
                        constraints(key.constraints)
            elif kind == "stance":
                click.echo(f"  root displaced {list(entry.target)} m, leaning {entry.lean:g}°; {entry.description}")
            elif kind == "pose":
                click.echo(f"  written for {entry.part}; {entry.description}")
                constraints(entry.constraints)
            elif kind == "head":
                click.echo(f"  syncs {dict(entry.syncs)}; keys {list(entry.keys)}; period {entry.period} s")
            else:
                click.echo(f"  morphs {dict(entry.morphs)}")
            return
        raise EmbrError(f"no lexicon entry '{name}'")

    @lexicon_group.command("check")
    @click.option("--character", metavar="NAME", help="The character to check against (default: the configured one).")
    def lexicon_check(character):
        """Every entry's body groups, joints, poses and morphs against a character."""
        from embr_kernel.cli import current_kernel
        from embr_kernel.contracts.resolve import check_names

        kernel = current_kernel()
        loaded = kernel.character(character)
        lexicon = configured_lexicon(kernel)
        problems = 0
        for name, entry in sorted(lexicon.gestures.items()):
            for mode in ("RIGHT_HAND", "LEFT_HAND"):
                keys = entry.for_hands(mode)
                script = d.Script(
                    (
                        d.Sequence(
                            DEFAULT_INSTANCE,
                            elements=tuple(
                                d.KeyPose(d.TimePoint(100 * (n + 1), True), k.constraints) for n, k in enumerate(keys)
                            ),
                        ),
                    )
                )
                for x in check_names(script, lambda _: loaded):
                    click.echo(f"gesture {name} ({mode}): {x.message}", err=True)
                    problems += 1
        for name, entry in sorted(lexicon.poses.items()):
            key = d.KeyPose(d.TimePoint(100, True), entry.constraints)
            script = d.Script((d.Sequence(DEFAULT_INSTANCE, elements=(key,)),))
            for x in check_names(script, lambda _: loaded):
                click.echo(f"pose {name}: {x.message}", err=True)
                problems += 1
        morphs = set(loaded.layout.morph_names)
        for table, label in ((lexicon.faces, "face"), (lexicon.units, "au")):
            for name, face in sorted(table.items()):
                for morph in face.morphs:
                    if morph not in morphs:
                        click.echo(f"{label} {name}: no morph '{morph}' on {loaded.name}", err=True)
                        problems += 1
        click.echo(
            f"{len(lexicon.gestures)} gestures, {len(lexicon.heads)} head movements, {len(lexicon.faces)} "
            f"faces, {len(lexicon.units)} action units, {len(lexicon.stances)} stances, {len(lexicon.poses)} "
            f"pose parts checked on {loaded.name}: {problems} problems"
        )
        if problems:
            raise SystemExit(1)
