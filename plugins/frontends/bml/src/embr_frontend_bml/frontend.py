"""The front-end itself: BML text read, solved and compiled to the motion description
(:func:`parse`), its timing alone (:func:`solve_text`), the lexicon with the plugins' and the
configuration's files (:func:`configured_lexicon`), and :class:`Bml`, what the kernel registers.
Kept apart from the package's hooks so that the commands (:mod:`.commands`) can use it."""

from __future__ import annotations

import re
from collections import Counter
from pathlib import Path

import attrs

from embr_kernel.core import description as d
from embr_kernel.core.errors import ScriptError

from .body import REFERENCE
from .compile import compile_block, expressive_syncs
from .context import CompileContext
from .extensions import handlers, lexicon_files
from .lexicon import Lexicon, default_lexicon
from .model import BML, BMLA, BMLT, PROJECT
from .parser import COMPOSING, read
from .realizer import BMLRealizer
from .timing import BlockFailed, Schedule, schedule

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
    text: str,
    source: str = "<bml>",
    lexicon: Lexicon | None = None,
    planner=None,
    max_errors: int = d.MAX_ERRORS,
    mouth: str = "lipsync",
) -> d.Script:
    """The motion description of every block in ``text``; its diagnostics are the script's warnings
    (a behaviour that breaks the standard is reported as an error and left out; the rest runs).
    At most ``max_errors`` diagnostics are kept, then one says how many more there were. Without a
    scene, each block is for its ``characterId`` (else :data:`DEFAULT_INSTANCE`) with the reference
    body (:data:`.body.REFERENCE`: the lexicon's targets as written). ``mouth``: how a voiced
    speech moves the mouth (:class:`.context.CompileContext`)."""
    lexicon = lexicon or default_lexicon()
    try:
        schedules, diagnostics = solve_text(text, source, lexicon, planner)
    except ScriptError as error:
        raise ScriptError(d.capped(error.diagnostics, max_errors, "error")) from None
    items: list = []
    elements = handlers()
    for solved in schedules:
        script, problems = compile_block(
            CompileContext(
                solved, lexicon, solved.block.character or DEFAULT_INSTANCE, REFERENCE, elements=elements, mouth=mouth
            )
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
