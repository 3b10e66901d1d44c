"""Structure-aware mutations: of text by lines and tokens, of XML by elements and attributes, of
JSON by values — each a function of the input and a ``random.Random``, so a case is its seed.

The values are what users' typos, broken generators and attackers produce: far-future and
non-finite numbers, other numeral systems, long digit runs, deep nesting, long lines, control
characters, other line ends, entity declarations, truncation.
"""

from __future__ import annotations

import json
import random

NUMBERS = (
    "1e308",
    "-1e308",
    "1e-400",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "+10000000",
    "1000000000000",
    "1e12",
    "-0",
    "-3",
    "0",
    "1_0",
    "\u0663",
    "\uff11",
    "0x10",
    "1,5",
    "9" * 400,
    "1e",
    ".",
    "--1",
    "",
)
WORDS = (
    "BEGIN",
    "END",
    ":",
    "::",
    ";",
    "#",
    "<",
    ">",
    '"',
    "'",
    "&amp;",
    "&e;",
    "\x00",
    "\r",
    "\u202e",
    "\ufeff",
    "../../x",
    "/dev/zero",
    "a" * 300,
)
XML_SAFE = tuple(w for w in NUMBERS + WORDS if not any(ord(c) < 0x20 for c in w))  # what lxml lets one set
ENTITY = (
    '<!DOCTYPE bml [<!ATTLIST bml q CDATA "]>"><!ENTITY e "expanded">]>',
    '<!DOCTYPE bml [<!ENTITY e SYSTEM "file:///etc/passwd">]>',
    '<!DOCTYPE bml [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;">]>',
)


def text(source: str, rng: random.Random) -> str:
    """A few line- and token-level changes to ``source``."""
    lines = source.split("\n")
    for _ in range(rng.randint(1, 6)):
        i = rng.randrange(len(lines) + 1)
        kind = rng.choice(
            (
                "drop",
                "duplicate",
                "swap",
                "number",
                "word",
                "token",
                "nest",
                "long",
                "bytes",
                "ends",
                "truncate",
                "repeat",
            )
        )
        if kind == "drop" and i < len(lines):
            del lines[i]
        elif kind == "duplicate" and i < len(lines):
            lines.insert(i, lines[i])
        elif kind == "swap" and len(lines) > 1:
            j = rng.randrange(len(lines))
            k = min(i, len(lines) - 1)
            lines[k], lines[j] = lines[j], lines[k]
        elif kind in ("number", "word", "token") and i < len(lines):
            lines[i] = _token(lines[i], rng, NUMBERS if kind == "number" else WORDS if kind == "word" else None)
        elif kind == "nest":
            lines.insert(
                i,
                "\n".join(
                    [rng.choice(("BEGIN K_POSE_SEQUENCE", "BEGIN K_POSE", "BEGIN POSE_TARGET"))]
                    * rng.choice((2, 50, 2000))
                ),
            )
        elif kind == "long":
            lines.insert(
                i,
                rng.choice(("TARGET:", "BEGIN ", "#", "x"))
                + rng.choice(("1;", "Z", "é")) * rng.choice((100, 20_000, 200_000)),
            )
        elif kind == "bytes":
            lines.insert(
                i,
                "".join(
                    chr(rng.randrange(0x20 if rng.random() < 0.5 else 0, 0x3000)) for _ in range(rng.randint(1, 40))
                ),
            )
        elif kind == "ends":
            return rng.choice(("\r", "\r\n")).join(lines)
        elif kind == "truncate":
            joined = "\n".join(lines)
            return joined[: rng.randrange(len(joined) + 1)]
        elif kind == "repeat" and i < len(lines):  # within MAX_REPEAT_CHARS (a 2 MB line repeated: 119 MB)
            lines[i : i + 1] = [lines[i]] * max(1, min(rng.choice((10, 1000)), MAX_REPEAT_CHARS // (len(lines[i]) + 1)))
    return "\n".join(lines)


def _token(line: str, rng: random.Random, pool) -> str:
    """One token of ``line`` (split at spaces, colons, semicolons, quotes) replaced."""
    import re

    parts = re.split(r"([\s:;=\"'<>])", line)
    words = [k for k, p in enumerate(parts) if p and not re.fullmatch(r"[\s:;=\"'<>]", p)]
    if not words:
        return line + (rng.choice(pool) if pool else "")
    k = rng.choice(words)
    parts[k] = rng.choice(pool) if pool else rng.choice([parts[w] for w in words])
    return "".join(parts)


def xml(source: str, rng: random.Random) -> str:
    """Element- and attribute-level changes to an XML document (text-level when it does not parse)."""
    from lxml import etree

    try:
        root = etree.fromstring(source.encode("utf-8"), etree.XMLParser(resolve_entities=False, no_network=True))
    except etree.XMLSyntaxError:
        return text(source, rng)
    elements = _elements(root)
    for _ in range(rng.randint(1, 5)):
        element = rng.choice(elements)
        kind = rng.choice(
            ("attribute", "attribute", "drop", "duplicate", "nest", "text", "rename", "entity", "truncate", "many")
        )
        if kind == "attribute":
            names = list(element.attrib) or ["id"]
            element.set(rng.choice(names), rng.choice(XML_SAFE))
        elif kind == "drop" and element is not root and element.getparent() is not None:
            element.getparent().remove(element)
            elements = _elements(root)
        elif kind == "duplicate" and element is not root and element.getparent() is not None:
            if len(etree.tostring(element, encoding="unicode")) <= MAX_REPEAT_CHARS:
                element.addnext(_copy(element))
                elements = _elements(root)
        elif kind == "nest":
            inner = element
            for _ in range(rng.choice((5, 300, 3000))):
                inner = etree.SubElement(inner, element.tag if isinstance(element.tag, str) else "x")
        elif kind == "text":
            element.text = rng.choice(XML_SAFE) * rng.choice((1, 1000))
        elif kind == "rename" and isinstance(element.tag, str):
            element.tag = (
                element.tag.rsplit("}", 1)[0] + "}" + rng.choice(("gesture", "speech", "sync", "bml", "x"))
                if element.tag.startswith("{")
                else rng.choice(("gesture", "speech", "x"))
            )
        elif kind == "many" and element is not root and element.getparent() is not None:
            # copies within MAX_REPEAT_CHARS: 3000 copies of a 400 KB text made one case 1.2 GB
            size = len(etree.tostring(element, encoding="unicode"))
            for _ in range(max(1, min(rng.choice((100, 3000)), MAX_REPEAT_CHARS // (size + 1)))):
                element.addnext(_copy(element))
            elements = _elements(root)
    written = etree.tostring(root, encoding="unicode")
    roll = rng.random()
    if roll < 0.1:
        return rng.choice(ENTITY) + written.replace(">", ">&e;", 1)
    if roll < 0.2:
        return written[: rng.randrange(len(written) + 1)]
    if roll < 0.3:
        return text(written, rng)  # raw damage: control characters, other line ends, long runs
    return written


def _elements(root) -> list:
    return [e for e in root.iter() if isinstance(e.tag, str)]  # not comments or processing instructions


def _copy(element):
    from copy import deepcopy

    made = deepcopy(element)
    made.tail = element.tail
    return made


def json_values(source: str, rng: random.Random) -> str:
    """Value-level changes to a JSON document: numbers, strings, lists, deep nesting."""
    try:
        data = json.loads(source)
    except ValueError:
        return text(source, rng)
    for _ in range(rng.randint(1, 4)):
        data = _json_change(data, rng, depth=0)
    if rng.random() < 0.1:
        return "[" * 100_000 + "]" * 100_000
    return json.dumps(data)


MAX_REPEAT_CHARS = 2_000_000  # the most a repeated JSON value, XML element or line grows to (as text)
_REPEAT = object()  # the change that repeats a value


def _repeated(value) -> list:
    """``value`` up to 1,000 times, as copies (a later change inside one stays in it) and within
    MAX_REPEAT_CHARS: aliased repeats of repeats grew one case past 24 GB."""
    from copy import deepcopy

    count = max(1, min(1000, MAX_REPEAT_CHARS // (len(json.dumps(value)) + 1)))
    return [deepcopy(value) for _ in range(count)]


def _json_change(value, rng: random.Random, depth: int):
    if isinstance(value, dict) and value and depth < 12 and rng.random() < 0.8:
        key = rng.choice(list(value))
        value[key] = _json_change(value[key], rng, depth + 1)
        return value
    if isinstance(value, list) and value and depth < 12 and rng.random() < 0.8:
        k = rng.randrange(len(value))
        value[k] = _json_change(value[k], rng, depth + 1)
        return value
    chosen = rng.choice(
        (
            -1,
            0,
            1e308,
            -1e308,
            2**70,
            "x" * 1000,
            "",
            None,
            [],
            {},
            _REPEAT,
            True,
            3.5,
            "../../etc",
            float(rng.choice((1, -1))) * 1e-320,
        )
    )
    return _repeated(value) if chosen is _REPEAT else chosen


def binary(data: bytes, rng: random.Random) -> bytes:
    """Byte-level changes: flips, cuts, repeats."""
    buffer = bytearray(data)
    for _ in range(rng.randint(1, 8)):
        if not buffer:
            break
        kind = rng.choice(("flip", "cut", "repeat", "zero"))
        i = rng.randrange(len(buffer))
        if kind == "flip":
            buffer[i] = rng.randrange(256)
        elif kind == "cut":
            del buffer[i : i + rng.randint(1, 64)]
        elif kind == "repeat":
            buffer[i:i] = buffer[i : i + 16] * rng.randint(2, 100)
        else:
            buffer[i : i + 4] = b"\x00\x00\x00\x00"
    return bytes(buffer)
