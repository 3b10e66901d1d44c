"""Reading BML 1.0 safely into the :mod:`.model`, with located diagnostics.

The XML is read by the kernel's safe reader (:mod:`embr_kernel.assets.safe_xml`: no entity, DTD or network;
a document declaring entities is refused). Diagnostics have EMBRScript's form
``file:line:col: error|warning: [TYPE] message`` with the source line; an *error* breaks the
standard, a *warning* is valid BML not fully realizable. An undeclared namespace prefix is a located
warning (the item is kept); XML that is not well-formed is ``PARSING_FAILURE`` and nothing runs, and
so is a document beyond one of the limits below (size, nesting, behaviours, speech syncs, attribute
length). Numbers follow a plain grammar (ASCII digits, sign, point, exponent; :func:`plain_number`);
a number out of its attribute's range is an error and the attribute is not used. Every scan is
linear in the input.
"""

from __future__ import annotations

import re
from collections.abc import Mapping

from lxml import etree

from embr_kernel.assets import safe_xml
from embr_kernel.core import description as d
from embr_kernel.core import numbers
from embr_kernel.core.errors import ScriptError, did_you_mean

from . import inline, upgrade
from .extensions import ids
from .model import (
    BML,
    BMLA,
    BMLT,
    CORE_EXTENSIONS,
    KNOWN_NAMESPACES,
    MAX_BYTES,
    MAX_DEPTH,
    PROJECT,
    SYNCS,
    Behaviour,
    Block,
    Constraint,
    Ref,
    SpeechSync,
)

#: Most behaviours in one document (all its blocks together): the timing solver's feasibility check
#: (Bellman–Ford) grows with the square of a chain's length; a chain of this many solves and compiles in
#: well under 60 s (``benchmarks/bml.py``: 10,000 would take hours).
MAX_BEHAVIOURS = 1_000
#: Most ``<sync>`` marks in one speech (the same reason: ``benchmarks/bml.py``).
MAX_SPEECH_SYNCS = 1_000
#: Most characters one ``<speech>`` says, and all of a document's together (planning costs about
#: 0.1 ms a character on a voice, 25 µs on the text estimate).
MAX_SPEECH_CHARS = 10_000
MAX_DOCUMENT_SPEECH_CHARS = 20_000
#: Most sync references in one document's ``<constraint>`` elements.
MAX_CONSTRAINT_SYNCS = 10_000
#: Longest attribute value, in characters.
MAX_ATTRIBUTE_CHARS = 64 * 1024
#: Most attributes of one element (lxml looks each one up by a scan: k attributes cost k²).
MAX_ATTRIBUTES = 64
#: Most strokes of a repeated movement (``repetition``, a Greta ``REP.value``).
MAX_REPETITION = 100
#: Latest sync time and largest offset, in seconds (a day).
MAX_SECONDS = 86_400.0
#: Longest number, in characters.
MAX_NUMBER_CHARS = 32
#: Numeric attributes: (lowest, highest) allowed.
NUMBERS = {
    "amount": (-1.0, 1.0),
    "repetition": (0.0, float(MAX_REPETITION)),
    "offsetAngle": (-360.0, 360.0),
    **{f"{{{PROJECT}}}{quality}": (-1.0, 1.0) for quality in ("spc", "tmp", "pwr", "fld")},
}
#: A Greta ``<description type="gretabml">``'s numbers: (lowest, highest) allowed.
GRETA_NUMBERS = {
    **{f"{quality}.value": (-1.0, 1.0) for quality in ("SPC", "TMP", "PWR", "FLD", "OPN", "TEN")},
    "REP.value": (0.0, float(MAX_REPETITION)),
}
#: BMLA's scheduling attributes of <bml>: realized by :class:`~.realizer.BMLRealizer`.
COMPOSING = tuple(f"{{{BMLA}}}{name}" for name in ("interrupt", "appendAfter", "chunkAfter", "onStart", "preplan"))
_CORE = (BML, CORE_EXTENSIONS)
_NAME = re.compile(r"^[\w.\-]+$")  # ids; older encodings use numbers too
NO_ID = "?"  # the id of a <bml> without one (an error: a realizer refuses the block)
_OLDER_COMPOSITION = re.compile(r"^\s*(APPEND|CHUNK)-AFTER\s*\(([^)]*)\)\s*$", re.I)

ENUMERATIONS = {
    ("gesture", "mode"): ("LEFT_HAND", "RIGHT_HAND", "BOTH_HANDS"),
    ("pointing", "mode"): ("LEFT_HAND", "RIGHT_HAND", "BOTH_HANDS"),
    ("gaze", "influence"): ("EYES", "NECK", "HEAD", "SHOULDER", "WAIST", "WHOLE"),
    ("gazeShift", "influence"): ("EYES", "NECK", "HEAD", "SHOULDER", "WAIST", "WHOLE"),
    ("gaze", "offsetDirection"): ("RIGHT", "LEFT", "UP", "DOWN", "UPRIGHT", "UPLEFT", "DOWNLEFT", "DOWNRIGHT", "POLAR"),
    ("gazeShift", "offsetDirection"): (
        "RIGHT",
        "LEFT",
        "UP",
        "DOWN",
        "UPRIGHT",
        "UPLEFT",
        "DOWNLEFT",
        "DOWNRIGHT",
        "POLAR",
    ),
    ("faceFacs", "side"): ("LEFT", "RIGHT", "BOTH"),
    ("stance", "type"): ("STANDING", "SITTING", "CROUCHING", "LYING"),
    ("pose", "part"): ("ARMS", "LEFT_ARM", "RIGHT_ARM", "LEGS", "LEFT_LEG", "RIGHT_LEG", "HEAD", "WHOLEBODY"),
    ("bml", "composition"): ("MERGE", "APPEND", "REPLACE"),
}
REQUIRED = {
    "gesture": ("lexeme",),
    "head": ("lexeme",),
    "faceLexeme": ("lexeme",),
    "faceFacs": ("au",),
    "gaze": ("target",),
    "gazeShift": ("target",),
    "pointing": ("target",),
    "headDirectionShift": (),
    "locomotion": ("target",),
}


class Reader:
    """One file's reading: its lines (for columns and excerpts) and its diagnostics."""

    def __init__(self, text: str, source: str):
        self.source, self.text, self.lines = source, text, safe_xml.lines(text)
        self.diagnostics: list[d.Diagnostic] = []
        self.subject = ""  # the block (``block``) or behaviour (``block:behaviour``) being read
        self.locator: safe_xml.Locator | None = None  # set once the document is parsed
        self.elements: Mapping[str, object] = {}  # the extension handlers by element (set by ``read``)
        self._original: dict = {}  # element → its line before an upgrade (None: not upgraded)

    def line(self, number: int) -> str:
        return self.lines[number - 1] if 0 < number <= len(self.lines) else ""

    def line_of(self, element) -> int:
        original = self.original_line(element)
        return element.sourceline if original is None else original

    def original_line(self, element) -> int | None:
        """An upgraded element's line in the file as written (None for an element read as written);
        remembered, as looking an attribute up takes time in the element's attribute count."""
        if element not in self._original:
            written = element.get(f"{{{PROJECT}}}line")
            self._original[element] = int(written) if written is not None else None
        return self._original[element]

    def report(self, severity: str, kind: str, message: str, line: int, column: int = 1) -> None:
        self.diagnostics.append(
            d.Diagnostic(
                severity,
                d.Location(self.source, line, column),
                f"[{kind}] {message}",
                self.line(line),
                subject=self.subject,
            )
        )

    def refuse(self, message: str, line: int, column: int = 1) -> ScriptError:
        """The error that stops the reading: the document is refused as a whole."""
        self.report("error", "PARSING_FAILURE", message, line, column)
        return ScriptError(self.diagnostics)

    def column(self, element, attribute: str) -> tuple[int, int]:
        """(column, line) of ``attribute=`` in the element's start tag (the tag's own if not found)."""
        original = self.original_line(element)  # an upgraded element: where it was written
        if original is not None:
            return 1, original
        found = self.locator.attribute(element, attribute) if self.locator else None
        if found is None:
            found = (self.locator.tag(element) if self.locator else None) or (element.sourceline, 1)
        return found[1], found[0]

    def at(self, element, attribute: str | None = None) -> d.Location:
        original = self.original_line(element)  # an upgraded element: where it was written
        if original is not None:
            return d.Location(self.source, original, 1)
        if attribute is None:
            line, column = (self.locator.tag(element) if self.locator else None) or (element.sourceline, 1)
            return d.Location(self.source, line, column)
        column, line = self.column(element, attribute)
        return d.Location(self.source, line, column)


def read(
    text: str, source: str, elements: Mapping[str, object] | None = None
) -> tuple[list[Block], list[d.Diagnostic]]:
    """Every ``<bml>`` block of ``text`` (one, or several under any root) and the diagnostics.
    ``elements``: the extension handlers, ``{"{namespace}tag": handler}`` (default: the built-in
    ones, :mod:`.extensions`): such elements are read as behaviours with sync references.
    Raises :class:`ScriptError` when the XML is not well-formed or a limit is exceeded
    (``PARSING_FAILURE``)."""
    from .extensions import handlers

    reader = Reader(text, source)
    reader.elements = handlers() if elements is None else elements
    upgraded: str | None = None  # None: the original, whose positions the reader knows
    if upgrade.needed(text):
        try:
            upgraded, notes = upgrade.upgrade(text, source)
        except ValueError as error:  # what the older encoding holds cannot be written as BML 1.0
            raise reader.refuse(f"cannot upgrade this older BML: {error}", 1) from None
        reader.diagnostics += notes
    root = _parse_xml(upgraded, reader)
    blocks = [root] if _local(root.tag) == "bml" else [e for e in root.iter() if _local(e.tag) == "bml"]
    if not blocks:
        raise reader.refuse(f"no <bml> block (the root is <{_local(root.tag)}>)", root.sourceline)
    foreign = [b for b in blocks if _namespace(b.tag) != BML]
    if foreign:
        raise reader.refuse(
            f"this <bml> is not BML 1.0 (its namespace is '{_namespace(foreign[0].tag) or 'none'}', "
            f"not {BML}); the pre-1.0 dialects (SmartBody, Greta, EMBOTS) are not read yet",
            foreign[0].sourceline,
        )
    _check_sizes(root, reader)
    result: list[Block] = []
    first: dict[str, int] = {}  # block id → the line it is first used on
    for element in blocks:
        block = _block(element, reader)
        assert block.location is not None  # every block read is located
        if block.id in first and block.id != NO_ID:
            reader.subject = block.id
            reader.report(
                "error",
                "PARSING_FAILURE",
                f"block id '{block.id}' is used twice (first on line {first[block.id]}): each block needs its own id",
                block.location.line,
                block.location.column,
            )
            reader.subject = ""
        first.setdefault(block.id, block.location.line)
        result.append(block)
    return result, reader.diagnostics


def _parse_xml(upgraded: str | None, reader: Reader):
    """The document's root (``upgraded``: the BML 1.0 text an older encoding became, else the reader's own)."""
    try:
        document = safe_xml.parse(
            reader.text if upgraded is None else upgraded,
            reader.source,
            max_bytes=MAX_BYTES,
            max_depth=MAX_DEPTH,
            undeclared_prefixes=True,
        )
    except safe_xml.XMLError as error:
        raise reader.refuse(error.reason, error.line or 1, error.column or 1) from None
    if upgraded is None:
        reader.locator = safe_xml.Locator(document.text, document.root)
    for problem in document.undeclared_prefixes:
        what = _undeclared(problem.message)
        reader.report(
            "warning",
            "CUSTOM_ATTRIBUTE_NOT_SUPPORTED",
            f"undeclared namespace prefix in {what}: kept, not realized",
            problem.line,
            problem.column,
        )
    return document.root


def _undeclared(message: str) -> str:
    """``'prefix:name'`` from libxml2's "Namespace prefix p on n is not defined" (a linear split)."""
    words = message.split()
    if len(words) >= 5 and words[0] == "Namespace" and words[1] == "prefix" and words[3] in ("on", "for"):
        return f"'{words[2]}:{words[4]}'"
    return message


def _check_sizes(root, reader: Reader) -> None:
    """Refuse a document beyond the limits on attributes, behaviours, speech syncs and constraints."""
    behaviours = constraint_syncs = spoken = 0
    for element in root.iter(etree.Element):
        if len(element.attrib) > MAX_ATTRIBUTES:
            line, column = (reader.locator.tag(element) if reader.locator else None) or (reader.line_of(element), 1)
            raise reader.refuse(
                f"<{_local(element.tag)}> has {len(element.attrib):,} attributes: more than the "
                f"{MAX_ATTRIBUTES} of one element",
                line,
                column,
            )
        for name, value in element.attrib.items():
            if len(value) > MAX_ATTRIBUTE_CHARS:
                column, line = reader.column(element, name)
                raise reader.refuse(
                    f"attribute '{_pretty(name, element)}' is {len(value):,} characters long: more than "
                    f"the {MAX_ATTRIBUTE_CHARS:,} read",
                    line,
                    column,
                )
        tag, parent = _local(element.tag), element.getparent()
        if parent is not None and _local(parent.tag) in ("bml", "required") and tag not in ("constraint", "required"):
            behaviours += 1
            if behaviours > MAX_BEHAVIOURS:
                line, column = reader.at(element).line, reader.at(element).column
                raise reader.refuse(f"more than {MAX_BEHAVIOURS:,} behaviours in one document", line, column)
        elif tag == "text" and parent is not None and _local(parent.tag) == "speech":
            marks = sum(1 for c in element if isinstance(c.tag, str) and _local(c.tag) == "sync")
            said = sum(len(t) for t in element.itertext())
            spoken += said
            location = reader.at(parent)
            if marks > MAX_SPEECH_SYNCS:
                raise reader.refuse(
                    f"this speech has {marks:,} <sync> marks: more than the {MAX_SPEECH_SYNCS:,} of one speech",
                    location.line,
                    location.column,
                )
            if said > MAX_SPEECH_CHARS:
                message = f"this speech says {said:,} characters: more than the {MAX_SPEECH_CHARS:,} of one speech"
                raise reader.refuse(message, location.line, location.column)
            if spoken > MAX_DOCUMENT_SPEECH_CHARS:
                message = f"the document's speeches say more than the {MAX_DOCUMENT_SPEECH_CHARS:,} characters read"
                raise reader.refuse(message, location.line, location.column)
        elif tag == "sync" and parent is not None and _local(parent.tag) in ("synchronize", "before", "after"):
            constraint_syncs += 1
            if constraint_syncs > MAX_CONSTRAINT_SYNCS:
                location = reader.at(element)
                raise reader.refuse(
                    f"more than {MAX_CONSTRAINT_SYNCS:,} constraint syncs in one document",
                    location.line,
                    location.column,
                )


def _local(tag) -> str:
    return tag.split("}")[-1] if isinstance(tag, str) else ""


def _namespace(tag) -> str:
    return tag[1:].split("}")[0] if isinstance(tag, str) and tag.startswith("{") else ""


def _block(element, reader: Reader) -> Block:
    block_id = element.get("id")
    if not block_id:
        reader.report("error", "PARSING_FAILURE", "<bml> needs an id", reader.line_of(element))
        block_id = NO_ID
    reader.subject = block_id
    composition = (element.get("composition") or "MERGE").upper()
    extensions, older = {}, _OLDER_COMPOSITION.match(element.get("composition") or "")
    if older:  # the pre-1.0 APPEND-AFTER(b1,b2) / CHUNK-AFTER(…): BMLA's appendAfter / chunkAfter
        upgraded = f"{{{BMLA}}}{'appendAfter' if older.group(1).upper() == 'APPEND' else 'chunkAfter'}"
        column, line = reader.column(element, "composition")
        reader.report(
            "warning",
            "UPGRADED",
            f'composition="{element.get("composition")}" (before BML 1.0) read as '
            f'composition="MERGE" bmla:{upgraded.split("}")[1]}="{" ".join(ids(older.group(2)))}"',
            line,
            column,
        )
        composition = "MERGE"
    _enumerated(reader, element, "bml", "composition", composition)
    for name, value in element.attrib.items():
        if _namespace(name) in (BMLA, BMLT, PROJECT) or ":" in name:
            extensions[name] = value
            if _namespace(name) != PROJECT and name not in COMPOSING:
                column, line = reader.column(element, name)
                reader.report(
                    "warning",
                    "CUSTOM_ATTRIBUTE_NOT_SUPPORTED",
                    f"<bml> attribute '{_pretty(name, element)}' is kept but not realized (yet)",
                    line,
                    column,
                )
    if older:
        extensions[upgraded] = " ".join(ids(extensions.get(upgraded)) + ids(older.group(2)))
    behaviours, constraints = [], []
    seen: dict[str, int] = {}

    def visit(parent, required: bool) -> None:
        for child in parent:
            if not isinstance(child.tag, str):
                continue
            tag, namespace = _local(child.tag), _namespace(child.tag)
            if namespace in _CORE and tag == "required":
                visit(child, True)
            elif namespace in _CORE and tag == "constraint":
                constraints.extend(_constraints(child, reader, required))
            elif namespace in _CORE and tag in SYNCS:
                reader.subject = f"{block_id}:{child.get('id') or '?'}"
                behaviour = _behaviour(child, tag, reader, required)
                reader.subject = block_id
                if behaviour.id in seen:
                    reader.report(
                        "error",
                        "PARSING_FAILURE",
                        f"behaviour id '{behaviour.id}' is used twice (first on line {seen[behaviour.id]})",
                        reader.line_of(child),
                    )
                else:
                    seen[behaviour.id] = reader.line_of(child)
                    behaviours.append(behaviour)
            elif namespace in _CORE:
                suggestion = did_you_mean(tag, list(SYNCS) + ["constraint", "required"])
                reader.report(
                    "error", "PARSING_FAILURE", f"<{tag}> is not a BML 1.0 element{suggestion}", reader.line_of(child)
                )
            elif child.tag == inline.SCRIPT:
                reader.subject = f"{block_id}:{child.get('id') or '?'}"
                script = _inline_script(child, reader, required)
                reader.subject = block_id
                if script is not None and script.id in seen:
                    reader.report(
                        "error",
                        "PARSING_FAILURE",
                        f"behaviour id '{script.id}' is used twice "
                        f"(first on line {seen[script.id]}): this <embr:script> is left out",
                        reader.line_of(child),
                    )
                elif script is not None:
                    seen[script.id] = reader.line_of(child)
                    behaviours.append(script)
            elif child.tag in reader.elements:
                reader.subject = f"{block_id}:{child.get('id') or '?'}"
                behaviour = _behaviour(child, child.tag, reader, required)
                reader.subject = block_id
                seen.setdefault(behaviour.id, reader.line_of(child))
                behaviours.append(behaviour)
            else:
                what = "a known extension" if namespace in KNOWN_NAMESPACES else f"namespace {namespace or 'none'}"
                reader.subject = f"{block_id}:{child.get('id')}" if child.get("id") else block_id
                reader.report(
                    "warning",
                    "CUSTOM_BEHAVIOUR_NOT_SUPPORTED",
                    f"<{_pretty(child.tag, child)}> ({what}) is kept but not realized",
                    reader.line_of(child),
                )
                behaviours.append(
                    Behaviour(
                        f"{{{namespace}}}{tag}",
                        child.get("id") or f"_custom{len(behaviours)}",
                        dict(child.attrib),
                        {},
                        required=required,
                        location=reader.at(child),
                    )
                )
                reader.subject = block_id

    visit(element, False)
    reader.subject = ""
    return Block(
        block_id,
        element.get("characterId"),
        composition,
        tuple(behaviours),
        tuple(constraints),
        reader.source,
        reader.at(element),
        extensions,
    )


def _pretty(name: str, element=None) -> str:
    """``prefix:local`` as the file writes it (its own prefix for the namespace, else a usual one)."""
    namespace = _namespace(name)
    if not namespace:
        return name
    written = {uri: prefix for prefix, uri in (element.nsmap if element is not None else {}).items() if prefix}
    prefix = written.get(namespace) or {BMLA: "bmla", BMLT: "bmlt", CORE_EXTENSIONS: "ext", PROJECT: "embr"}.get(
        namespace, namespace
    )
    return f"{prefix}:{_local(name)}"


def _enumerated(reader: Reader, element, kind: str, attribute: str, value: str | None) -> None:
    allowed = ENUMERATIONS.get((kind, attribute))
    if allowed and value is not None and value.upper() not in allowed:
        column, line = reader.column(element, attribute)
        reader.report(
            "error",
            "PARSING_FAILURE",
            f'{attribute}="{value}" is not one of {", ".join(allowed)}{did_you_mean(value.upper(), allowed)}',
            line,
            column,
        )


def _behaviour(element, kind: str, reader: Reader, required: bool) -> Behaviour:
    handler = reader.elements.get(kind)
    shown = _pretty(kind, element) if kind.startswith("{") else kind
    behaviour_id = element.get("id")
    if not behaviour_id:
        reader.report("error", "PARSING_FAILURE", f"<{shown}> needs an id", reader.line_of(element))
        behaviour_id = f"_{_local(kind)}{reader.line_of(element)}"
    syncs = getattr(handler, "syncs", ("start", "end")) if handler is not None else SYNCS[kind]
    attributes, refs = {}, {}
    for name, value in element.attrib.items():
        namespace = _namespace(name)
        if namespace and namespace not in _CORE:
            column, line = reader.column(element, name)
            if namespace != PROJECT and not (kind == "gaze" and name == f"{{{BMLT}}}dynamic"):
                reader.report(
                    "warning",
                    "CUSTOM_ATTRIBUTE_NOT_SUPPORTED",
                    f"attribute '{_pretty(name, element)}' of <{shown}> is kept but not realized",
                    line,
                    column,
                )
            attributes[name] = value
            continue
        name = _local(name)
        if ":" in name:  # an undeclared prefix, already reported
            attributes[name] = value
        elif name in syncs or (kind == "speech" and name in ("start", "end")):
            ref = parse_ref(value, reader, element, name)
            if ref is not None:
                refs[name] = ref
        elif name != "id":
            attributes[name] = value
            _enumerated(reader, element, kind, name, value)
    _numbers(reader, element, attributes, NUMBERS)
    for needed in REQUIRED.get(kind, ()):
        if needed not in attributes:
            reader.report(
                "error",
                "PARSING_FAILURE",
                f'<{kind} id="{behaviour_id}"> needs the attribute {needed}',
                reader.line_of(element),
            )
    text = ""
    speech_syncs: tuple[SpeechSync, ...] = ()
    if kind == "speech":
        text, speech_syncs = _speech_text(element, reader)
    read_children: list[tuple[object, str, dict[str, str]]] = []  # (element, tag, attributes)
    for c in element:
        if not isinstance(c.tag, str) or _local(c.tag) == "text":
            continue
        values = {**dict(c.attrib), **{_local(g.tag): (g.text or "").strip() for g in c if isinstance(g.tag, str)}}
        if _local(c.tag) == "description":
            script_text = _script_text(c, reader)
            if script_text is None:  # a broken inline script: reported, and left out
                continue
            values["#text"] = script_text
        read_children.append((c, _local(c.tag), values))
    for child, tag, values in read_children:  # each kept child with its own element (numbers located there)
        if tag == "description" and values.get("type") == "gretabml":
            _numbers(reader, child, values, GRETA_NUMBERS)
    children = tuple((tag, values) for _, tag, values in read_children)
    for child in element:
        if isinstance(child.tag, str) and _local(child.tag) in ("stance", "pose"):
            for attribute in ("type", "part"):
                if child.get(attribute) is not None:
                    _enumerated(reader, child, _local(child.tag), attribute, child.get(attribute))
    return Behaviour(
        kind,
        behaviour_id,
        attributes,
        refs,
        text,
        speech_syncs,
        children,
        required,
        reader.at(element),
        tuple(syncs) if handler is not None else (),
    )


def _numbers(reader: Reader, element, values: dict, ranges: Mapping[str, tuple[float, float]]) -> None:
    """Check the numeric ``values`` against their ``ranges``: a bad one is an error and is not used."""
    for name, (low, high) in ranges.items():
        if name not in values:
            continue
        number = plain_number(str(values[name]).strip())
        if number is None or not low <= number <= high:
            column, line = reader.column(element, name)
            shown = _pretty(name, element) if name.startswith("{") else name
            reader.report(
                "error",
                "PARSING_FAILURE",
                f'{shown}="{str(values[name])[:40]}": a number from {low:g} to '
                f"{high:g} is expected (ASCII digits, sign, point, exponent): not used",
                line,
                column,
            )
            del values[name]


def _inline_errors(error, element, reader: Reader) -> None:
    """An inline script's diagnostics at their lines in the BML file."""
    base = reader.line_of(element)  # the script's first line is the start tag's
    for x in getattr(error, "diagnostics", ()):
        line = base + max(x.location.line, 1) - 1 if x.location else base
        reader.report(
            x.severity,
            "PARSING_FAILURE",
            f"inline EMBRScript: {x.message}",
            line,
            x.location.column if x.location else 1,
        )
    if not getattr(error, "diagnostics", ()):
        reader.report("error", "PARSING_FAILURE", f"inline EMBRScript: {error}", reader.line_of(element))


def _read_inline(element, reader: Reader, if_empty: str):
    """The inline EMBRScript of ``element``, read now: None (reported) if it is broken; an empty
    one is reported with ``if_empty``."""
    try:
        script = inline.parsed("".join(element.itertext()))
    except (ScriptError, LookupError) as error:
        _inline_errors(error, element, reader)
        return None
    if not script.sequences:
        reader.report("warning", "CUSTOM_BEHAVIOUR_NOT_SUPPORTED", f"{if_empty}", reader.line_of(element))
    return script


def _script_text(element, reader: Reader) -> str | None:
    """A ``<description>``'s text; an inline EMBRScript one is read now: None if it is broken or empty."""
    text = "".join(element.itertext())
    if (element.get("type") or "").strip().lower() not in inline.TYPES:
        return text
    script = _read_inline(
        element, reader, "this inline EMBRScript description has no K_POSE_SEQUENCE: the behaviour's core form is used"
    )
    return text if script is not None and script.sequences else None


def _inline_script(element, reader: Reader, required: bool) -> Behaviour | None:
    """``<embr:script>``: a behaviour of inline EMBRScript, its syncs its key poses' FEEDBACK_IDs
    (None, reported, if the script is broken)."""
    text = "".join(element.itertext())
    script = _read_inline(
        element, reader, "<embr:script> has no K_POSE_SEQUENCE: it moves nothing (its start and end are still reported)"
    )
    if script is None:
        return None
    syncs = inline.syncs_of(script)
    behaviour_id = element.get("id")
    if not behaviour_id:
        reader.report("error", "PARSING_FAILURE", "<embr:script> needs an id", reader.line_of(element))
        return None
    refs = {}
    for name, value in element.attrib.items():
        if name in syncs:
            ref = parse_ref(value, reader, element, name)
            if ref is not None:
                refs[name] = ref
        elif name != "id":
            column, line = reader.column(element, name)
            reader.report(
                "warning",
                "CUSTOM_ATTRIBUTE_NOT_SUPPORTED",
                f"attribute '{_pretty(name, element)}' of "
                f"<embr:script> is not one of its syncs ({', '.join(syncs)}): ignored",
                line,
                column,
            )
    return Behaviour(inline.SCRIPT, behaviour_id, {}, refs, text, (), (), required, reader.at(element), syncs)


def _speech_text(element, reader: Reader) -> tuple[str, tuple[SpeechSync, ...]]:
    text_element = next((c for c in element if isinstance(c.tag, str) and _local(c.tag) == "text"), None)
    if text_element is None:
        reader.report("error", "PARSING_FAILURE", "<speech> needs a <text>", reader.line_of(element))
        return "", ()
    parts, syncs, seen = [text_element.text or ""], [], set()
    for child in text_element:
        if isinstance(child.tag, str) and _local(child.tag) == "sync":
            sync_id = child.get("id")
            if not sync_id:
                reader.report("error", "PARSING_FAILURE", "<sync> needs an id", reader.line_of(child))
            elif sync_id in seen or sync_id in ("start", "end"):
                reader.report(
                    "error", "PARSING_FAILURE", f"speech sync id '{sync_id}' is used twice", reader.line_of(child)
                )
            else:
                seen.add(sync_id)
                syncs.append(SpeechSync(sync_id, len(_plain("".join(parts))), reader.at(child)))
        elif isinstance(child.tag, str):
            reader.report(
                "warning",
                "CUSTOM_BEHAVIOUR_NOT_SUPPORTED",
                f"<{_pretty(child.tag)}> inside a speech's text is read as its text",
                reader.line_of(child),
            )
            parts.append(child.xpath("string()"))
        parts.append(child.tail or "")
    return _plain("".join(parts)), tuple(syncs)


def _plain(text: str) -> str:
    return re.sub(r"\s+", " ", text).lstrip()


def _constraints(element, reader: Reader, required: bool) -> list[Constraint]:
    result = []
    for child in element:
        if not isinstance(child.tag, str):
            continue
        kind = _local(child.tag)
        if kind not in ("synchronize", "before", "after"):
            reader.report(
                "error",
                "PARSING_FAILURE",
                f"<{kind}> in a <constraint>: expected synchronize, before or "
                f"after{did_you_mean(kind, ('synchronize', 'before', 'after'))}",
                reader.line_of(child),
            )
            continue
        ref = parse_ref(child.get("ref"), reader, child, "ref") if child.get("ref") is not None else None
        if kind != "synchronize" and ref is None:
            reader.report("error", "PARSING_FAILURE", f"<{kind}> needs a ref", reader.line_of(child))
            continue
        syncs = []
        for sync in child:
            if isinstance(sync.tag, str) and _local(sync.tag) == "sync":
                parsed = parse_ref(sync.get("ref"), reader, sync, "ref")
                if parsed is not None:
                    syncs.append(parsed)
        result.append(Constraint(kind, ref, tuple(syncs), required, element.get("id"), reader.at(child)))
    return result


def parse_ref(value: str | None, reader: Reader, element, attribute: str) -> Ref | None:
    """``[block:]behaviour:sync[:n][±offset]`` or a number of seconds; None (and an error) if bad."""
    location = reader.at(element, attribute)
    if value is None:
        reader.report(
            "error", "PARSING_FAILURE", f"<{_local(element.tag)}> needs {attribute}", location.line, location.column
        )
        return None
    text = value.strip()
    seconds = plain_number(text, exponent=False)
    if seconds is not None or _signed_digits(text):
        if seconds is None or not 0.0 <= seconds <= MAX_SECONDS:
            reader.report(
                "error",
                "PARSING_FAILURE",
                f'{attribute}="{value}": a time from 0 to {MAX_SECONDS:g} s is expected',
                location.line,
                location.column,
            )
            return None
        return Ref(None, None, seconds, text=text, location=location)
    body, offset = _split_offset(text)
    if offset is not None and abs(offset) > MAX_SECONDS:
        reader.report(
            "error",
            "PARSING_FAILURE",
            f'{attribute}="{value}": an offset of at most {MAX_SECONDS:g} s is expected',
            location.line,
            location.column,
        )
        return None
    offset = offset or 0.0
    parts = [p.strip() for p in body.split(":")]
    occurrence, block = 1, None
    if len(parts) >= 3 and _digits(parts[-1]) and len(parts[-1]) <= 9:
        occurrence, parts = int(parts[-1]), parts[:-1]
    if len(parts) == 3:
        block, parts = parts[0], parts[1:]
    if len(parts) != 2 or not all(_NAME.match(p) for p in parts) or (block is not None and not _NAME.match(block)):
        reader.report(
            "error",
            "PARSING_FAILURE",
            f'{attribute}="{value}": expected a time in seconds or [block:]behaviour:sync[:n][+-offset]',
            location.line,
            location.column,
        )
        return None
    return Ref(parts[0], parts[1], offset, block, occurrence, text, location)


def plain_number(text: str, exponent: bool = True) -> float | None:
    """The finite number ``text`` writes in the plain grammar (:mod:`embr_kernel.core.numbers`: ASCII
    digits, sign, point and, if ``exponent``, an exponent), at most :data:`MAX_NUMBER_CHARS`
    characters — else None."""
    return numbers.plain_number(text, MAX_NUMBER_CHARS, exponent)


def _digits(text: str) -> bool:
    return text.isascii() and text.isdigit()


def _signed_digits(text: str) -> bool:
    """Whether ``text`` is meant as a number (a sign or digit first, no ``:``): an error, not a reference."""
    return text[:1] in ("+", "-", ".") or (text[:1].isdigit() and ":" not in text)


def _split_offset(text: str) -> tuple[str, float | None]:
    """``(reference, offset)`` of ``behaviour:sync ± seconds``, scanned from the end (linear); the offset
    is None where there is none."""
    number = text.rstrip("0123456789.")
    digits = text[len(number) :]
    rest = number.rstrip()
    magnitude = plain_number(digits, exponent=False) if digits and rest and rest[-1] in "+-" else None
    if magnitude is None:
        return text, None
    body = rest[:-1].rstrip()
    if ":" not in body:
        return text, None
    return body, magnitude * (-1.0 if rest[-1] == "-" else 1.0)
