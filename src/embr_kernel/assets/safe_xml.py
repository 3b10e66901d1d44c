"""The one safe XML reader of the kernel and every plugin (BML, character configurations, …).

Entity expansion (XXE, "billion laughs") and outside fetches are ruled out by what the parser
is allowed to do — lxml with no network, no DTD loading, no entity resolution and libxml2's normal
resource limits (``huge_tree=False``: text and attribute values up to 10 MB, 256 levels) — and by
what the *parsed* document holds: one whose internal DTD subset declares an entity, general or
parameter, or that still holds an entity reference, is refused. The decision is never taken on
the text, which a DOCTYPE can disguise (an ``ATTLIST`` default value holding ``]>``).

Encodings as XML specifies (Appendix F): a byte-order mark, else the XML declaration's
``encoding``, else UTF-8. Read: UTF-8, UTF-16 (LE/BE), US-ASCII and ISO-8859-1; anything else, or
bytes that do not decode, is a located error. Text given as ``str`` is already decoded: its
declaration's encoding is ignored.

Every refusal is an :class:`XMLError` naming ``file:line:col``; nothing is half read.
"""

from __future__ import annotations

import bisect
import codecs
import re

import attrs
from lxml import etree

from embr_kernel.core.errors import AssetError

#: Largest document read, in bytes (before decoding); callers may pass a smaller one.
MAX_BYTES = 16 * 1024 * 1024
#: Deepest element nesting read (libxml2's own limit without ``huge_tree``); callers may pass less.
MAX_DEPTH = 256
#: Encodings read, by their normalised name (what :func:`codecs.lookup` calls them).
ENCODINGS = ("utf-8", "utf-16", "utf-16-le", "utf-16-be", "ascii", "iso8859-1")

_BOMS = ((codecs.BOM_UTF8, "utf-8"), (codecs.BOM_UTF16_LE, "utf-16-le"), (codecs.BOM_UTF16_BE, "utf-16-be"))
_OPTIONS = dict(
    resolve_entities=False,
    load_dtd=False,
    no_network=True,
    dtd_validation=False,
    huge_tree=False,
    remove_comments=True,
    remove_pis=True,
    encoding="utf-8",
)


class XMLError(AssetError):
    """An XML document refused: too large, unsafe, undecodable, not well-formed or too deep."""

    def __init__(self, source: str, message: str, line: int = 1, column: int = 1):
        super().__init__(source, message, line)
        self.reason, self.column = message, column
        self.args = (f"{source}:{line}:{column}: {message}",)


@attrs.frozen
class Problem:
    """A located problem the document was read despite (an undeclared namespace prefix)."""

    line: int
    column: int
    message: str


@attrs.frozen
class Document:
    """A parsed document: its root, its text as decoded, and what was read despite a problem."""

    root: etree._Element
    text: str
    undeclared_prefixes: tuple[Problem, ...] = ()


def lines(text: str) -> list[str]:
    """The lines of ``text`` as XML counts them: LF, CR LF and a lone CR each end a line."""
    return text.replace("\r\n", "\n").replace("\r", "\n").split("\n")


def decode(data: bytes, source: str) -> str:
    """``data`` decoded as XML specifies (byte-order mark, else the declaration, else UTF-8)."""
    encoding, skip = _encoding(data, source)
    try:
        return codecs.decode(data[skip:], encoding)
    except UnicodeDecodeError as error:
        text = codecs.decode(data[skip : skip + error.start], encoding)
        line, column = _position(text, len(text))
        raise XMLError(
            source, f"invalid {encoding.upper()} at byte {skip + error.start} ({error.reason})", line, column
        ) from None


def parse(
    document: str | bytes,
    source: str,
    *,
    max_bytes: int = MAX_BYTES,
    max_depth: int = MAX_DEPTH,
    undeclared_prefixes: bool = False,
) -> Document:
    """``document`` parsed safely. ``undeclared_prefixes``: read a document whose only problems are
    undeclared namespace prefixes (each one returned, located) instead of refusing it."""
    if len(document) > max_bytes:
        raise XMLError(source, f"the document is {len(document):,} bytes: more than the {max_bytes:,} read")
    text = decode(document, source) if isinstance(document, bytes) else document
    data = text.encode("utf-8", errors="surrogatepass")
    if len(data) > max_bytes:
        raise XMLError(source, f"the document is {len(data):,} bytes in UTF-8: more than the {max_bytes:,} read")
    if not data:
        raise XMLError(source, "the document is empty: expected an XML element")
    root, problems = _parsed(data, text, source, undeclared_prefixes)
    _refuse_entities(root, text, source)
    if max_depth < MAX_DEPTH:
        _refuse_depth(root, source, max_depth)
    return Document(root, text, problems)


def _encoding(data: bytes, source: str) -> tuple[str, int]:
    """The codec and the byte-order mark's length."""
    for bom, encoding in _BOMS:
        if data.startswith(bom):
            declared = _declared(codecs.decode(data[len(bom) : len(bom) + 400], encoding, errors="replace"))
            if declared and _codec(declared).split("-")[:2] != encoding.split("-")[:2]:
                raise XMLError(
                    source,
                    f'the byte-order mark says {encoding.upper()} but the declaration says encoding="{declared}"',
                )
            return encoding, len(bom)
    if data.startswith(b"\x3c\x00\x3f\x00"):
        return "utf-16-le", 0
    if data.startswith(b"\x00\x3c\x00\x3f"):
        return "utf-16-be", 0
    declared = _declared(data[:400].decode("latin-1"))
    if declared is None:
        return "utf-8", 0
    name = _codec(declared)
    if name not in ENCODINGS:
        column = data[:400].decode("latin-1").find(declared) + 1
        raise XMLError(
            source, f'encoding="{declared}" is not read (read: UTF-8, UTF-16, US-ASCII, ISO-8859-1)', 1, column
        )
    if name.startswith("utf-16"):
        raise XMLError(
            source, "encoding=\"UTF-16\" in a document that is not UTF-16 (no byte-order mark, single-byte '<?xml')"
        )
    return name, 0


def _codec(name: str) -> str:
    """The normalised codec name of an encoding's name ("" if Python knows none)."""
    try:
        return codecs.lookup(name).name
    except LookupError:
        return ""


def _declared(head: str) -> str | None:
    """The ``encoding`` of an XML declaration at the very start of ``head`` (a linear scan)."""
    if not head.startswith("<?xml"):
        return None
    declaration = head[: head.find("?>")] if "?>" in head else head
    at = declaration.find("encoding")
    if at < 0:
        return None
    rest = declaration[at + len("encoding") :].lstrip(" \t\r\n")
    if not rest.startswith("="):
        return None
    rest = rest[1:].lstrip(" \t\r\n")
    if not rest or rest[0] not in "\"'":
        return None
    end = rest.find(rest[0], 1)
    return rest[1:end] if end > 0 else None


def _position(text: str, offset: int) -> tuple[int, int]:
    """(line, column) of character ``offset`` of ``text``, lines as XML counts them."""
    before = text[:offset].replace("\r\n", "\n").replace("\r", "\n")
    return before.count("\n") + 1, offset - max(text.rfind("\n", 0, offset), text.rfind("\r", 0, offset))


def _parsed(
    data: bytes, text: str, source: str, undeclared_prefixes: bool
) -> tuple[etree._Element, tuple[Problem, ...]]:
    strict = etree.XMLParser(**_OPTIONS)
    try:
        return etree.fromstring(data, strict), ()
    except etree.XMLSyntaxError as error:
        problems = [p for p in strict.error_log if p.level_name in ("ERROR", "FATAL")]
        if not undeclared_prefixes or not problems or any(p.domain_name != "NAMESPACE" for p in problems):
            _refuse_entities(_recovered(data), text, source)
            line, column = error.position if error.position else (1, 1)
            message = (error.msg or str(error)).splitlines()[0].split(", line ")[0]
            message = message.split(", use XML_PARSE_HUGE")[0].split(", try XML_PARSE_HUGE")[0]  # not ours to set
            raise XMLError(source, f"not well-formed XML: {message}", line or 1, column or 1) from None
    lenient = etree.XMLParser(recover=True, **_OPTIONS)  # the same document: only prefixes were undeclared
    root = etree.fromstring(data, lenient)
    found = tuple(Problem(p.line, p.column, p.message) for p in lenient.error_log if p.domain_name == "NAMESPACE")
    return root, found


def _recovered(data: bytes) -> etree._Element | None:
    """What a lenient parser makes of a broken document (None where even it finds no element)."""
    try:
        return etree.fromstring(data, etree.XMLParser(recover=True, **_OPTIONS))
    except etree.XMLSyntaxError:
        return None


def _refuse_entities(root: etree._Element | None, text: str, source: str) -> None:
    """Refuse a parsed document that declares an entity or refers to one (a broken one is read leniently
    for this alone, to say why it is refused: it is refused either way)."""
    if root is None:
        return
    dtd = root.getroottree().docinfo.internalDTD
    declared = next(iter(dtd.entities()), None) if dtd is not None else None
    if declared is not None:
        line, column = _position(text, _declaration(text, declared.name))
        raise XMLError(
            source,
            f"the document declares entities (<!ENTITY {declared.name} …>): refused, entity "
            "expansion is a known attack (XXE, 'billion laughs')",
            line,
            column,
        )
    reference = next(root.iter(etree.Entity), None)
    if reference is not None:
        raise XMLError(
            source, f"the document refers to the undeclared entity {reference.text}: refused", reference.sourceline or 1
        )


def _declaration(text: str, name: str) -> int:
    """Where ``<!ENTITY [%] name`` is written (the first ``<!ENTITY`` if not found)."""
    first = at = text.find("<!ENTITY")
    while at >= 0:
        rest = text[at + 8 : at + 8 + len(name) + 64].lstrip(" \t\r\n%").lstrip(" \t\r\n")
        if rest.startswith(name) and rest[len(name) : len(name) + 1] in (" ", "\t", "\r", "\n", '"', "'"):
            return at
        at = text.find("<!ENTITY", at + 8)
    return max(first, 0)


def _refuse_depth(root: etree._Element, source: str, limit: int) -> None:
    depth = 0
    for event, element in etree.iterwalk(root, events=("start", "end")):
        depth += 1 if event == "start" else -1
        if depth > limit:
            raise XMLError(source, f"elements nested more than {limit} deep", element.sourceline or 1)


class Locator:
    """Where each element's start tag and attributes are written in a parsed document's text, found
    by one linear scan (no regular expression): the i-th start tag is the i-th element of
    ``root.iter()`` (comments and processing instructions are not read; entities never are)."""

    def __init__(self, text: str, root: etree._Element):
        self._starts = [0]  # the offset of each line's first character
        at = 0
        for line in lines(text)[:-1]:
            at += len(line) + (2 if text.startswith("\r\n", at + len(line)) else 1)
            self._starts.append(at)
        self._tags = _start_tags(text)
        elements = list(root.getroottree().getroot().iter(etree.Element))
        self._index = {e: n for n, e in enumerate(elements)} if len(elements) == len(self._tags) else {}

    def position(self, offset: int) -> tuple[int, int]:
        """(line, column) of a character offset."""
        line = bisect.bisect_right(self._starts, offset)
        return line, offset - self._starts[line - 1] + 1

    def tag(self, element: etree._Element) -> tuple[int, int] | None:
        """(line, column) of the element's ``<``; None where the scan did not find it."""
        n = self._index.get(element)
        return self.position(self._tags[n][0]) if n is not None else None

    def attribute(self, element: etree._Element, name: str) -> tuple[int, int] | None:
        """(line, column) of attribute ``name`` (``local``, ``prefix:local`` or ``{namespace}local``)."""
        n = self._index.get(element)
        if n is None:
            return None
        _, written, local = self._tags[n]
        offset = written.get(name) if not name.startswith("{") else local.get(name.split("}")[-1])
        offset = offset if offset is not None else local.get(name.split("}")[-1].split(":")[-1])
        return self.position(offset) if offset is not None else None


#: One attribute of a start tag, or its end: every part is a run of one character class that the next
#: part cannot start with, so a match never backtracks (time linear in what it reads).
_NAME = re.compile(r"[^\s/>]*")
_ATTRIBUTE = re.compile(r"""\s*(?:([^\s=/>]+)\s*(?:=\s*(?:"[^"]*"|'[^']*'|[^\s/>]*))?|(/?>|/|$))""")


def _start_tags(text: str) -> list[tuple[int, dict[str, int], dict[str, int]]]:
    """Every start tag in document order: its offset, its attributes' offsets by the name written, and
    those of prefixed attributes by their local name."""
    tags: list[tuple[int, dict[str, int], dict[str, int]]] = []
    n, i = len(text), 0
    while True:
        i = text.find("<", i)
        if i < 0 or i + 1 >= n:
            return tags
        following = text[i + 1]
        if text.startswith("<!--", i):
            i = _after(text, "-->", i + 4)
        elif text.startswith("<![CDATA[", i):
            i = _after(text, "]]>", i + 9)
        elif following == "?":
            i = _after(text, "?>", i + 2)
        elif following == "!":
            i = _after_declaration(text, i + 2)
        elif following == "/":
            i = _after(text, ">", i + 2)
        else:
            written: dict[str, int] = {}
            local: dict[str, int] = {}
            element_name = _NAME.match(text, i + 1)
            j = element_name.end() if element_name is not None else i + 1  # (never None: a name may be empty)
            while j < n:
                found = _ATTRIBUTE.match(text, j)
                if found is None:  # a character no attribute starts with: not well-formed, not parsed this far
                    j += 1
                    continue
                if found.group(1) is None:  # the tag's end (or the text's)
                    j = max(found.end(), j + 1)
                    break
                name = found.group(1)
                written.setdefault(name, found.start(1))
                if ":" in name:
                    local.setdefault(name.split(":", 1)[1], found.start(1))
                j = found.end()
            tags.append((i, written, local))
            i = j


def _after(text: str, end: str, start: int) -> int:
    found = text.find(end, start)
    return len(text) if found < 0 else found + len(end)


def _after_declaration(text: str, i: int) -> int:
    """Past a ``<!DOCTYPE …>`` (its internal subset, quoted strings and comments included)."""
    depth, n = 0, len(text)
    while i < n:
        c = text[i]
        if c in "\"'":
            i = _after(text, c, i + 1)
            continue
        if text.startswith("<!--", i):
            i = _after(text, "-->", i + 4)
            continue
        if c == "[":
            depth += 1
        elif c == "]":
            depth -= 1
        elif c == ">" and depth <= 0:
            return i + 1
        i += 1
    return n
