"""Older encodings of BML, upgraded to BML 1.0 with a located warning per construct.

* **EMBOTS** (EMBR's own front-end, pre-1.0): ``stroke_start``/``stroke_end`` → ``strokeStart``/
  ``strokeEnd``; ``type="lexicalized"`` dropped; ``<face type="happy">`` → ``<faceLexeme>``; a gesture
  lexeme NOD/SHAKE/TILT → ``<head>``; per-behaviour ``agent`` → the project's ``embr:character``
  (kept, not realized yet); ``wait`` reported.
* **SmartBody** (``<act><bml>``): ``<head type="nod" repeats>`` → ``lexeme``/``repetition``; an SSML
  speech's ``<mark name>`` → ``<sync id>`` (``<break>`` reported); ``sbm:`` elements reported: no BML 1.0
  equivalent.
* **Greta** (``mindmakers.org/projects/BML``, ``fml-apml``): ``<tm id>`` marks → ``<sync id>``;
  ``composition`` ``blend|append|replace`` → MERGE/APPEND/REPLACE; ``<face><lexeme>`` →
  ``<faceLexeme>``; ``character`` → ``characterId``; ``gretabml`` descriptions kept (their
  expressivity is read); ``pitchaccent``, ``boundary`` and FML reported.
* **JSON BML** (Performs): a list of behaviour objects → one block; sign-language attributes
  (``handshape``, ``palmor`` …) reported: no BML 1.0 equivalent.

Every upgrade is a warning at the construct's line; the result is read by the BML 1.0 parser.
"""

from __future__ import annotations

import json
import re

from lxml import etree

from embr_kernel.assets import safe_xml
from embr_kernel.core import description as d
from embr_kernel.core.errors import ScriptError

from .model import BML, MAX_BYTES, MAX_DEPTH, PROJECT

GRETA = "http://www.mindmakers.org/projects/BML"
SIGN_ATTRIBUTES = {
    "handshape",
    "locationBodyArm",
    "distance",
    "srcContact",
    "extfidir",
    "secondExtfidir",
    "palmor",
    "secondPalmor",
    "dstContact",
    "motion",
    "hand",
    "mainHand",
    "thumbshape",
    "locationBodyHand",
    "side",
    "secondHandshape",
    "shift",
    "direction",
    "curve",
    "nose",
}
RENAMED = {"stroke_start": "strokeStart", "stroke_end": "strokeEnd", "repeats": "repetition"}
HEAD_LEXEMES = {"NOD", "SHAKE", "TILT", "TOSS"}
LINE = f"{{{PROJECT}}}line"  # on an upgraded element: its line in the original file
#: Deepest nesting of arrays and objects in a JSON BML document.
MAX_JSON_DEPTH = 32
_JSON_MARKS = re.compile(r'[\[\]{}"\\]')


class Upgrade:
    def __init__(self, source: str, lines: list[str]):
        self.source, self.lines = source, lines
        self.diagnostics: list[d.Diagnostic] = []

    def note(self, line: int, message: str, kind: str = "UPGRADED") -> None:
        text = self.lines[line - 1] if 0 < line <= len(self.lines) else ""
        self.diagnostics.append(d.Diagnostic("warning", d.Location(self.source, line), f"[{kind}] {message}", text))

    def fail(self, line: int, column: int, message: str) -> ScriptError:
        """The refusal of the document: one located ``PARSING_FAILURE`` (after the notes so far)."""
        text = self.lines[line - 1] if 0 < line <= len(self.lines) else ""
        return ScriptError(
            self.diagnostics
            + [d.Diagnostic("error", d.Location(self.source, line, column), f"[PARSING_FAILURE] {message}", text)]
        )


def needed(text: str) -> bool:
    """Whether ``text`` is BML in an older encoding (not BML 1.0)."""
    head = text.lstrip()[:4000]
    return head[:1] in ("[", "{") or (("<bml" in head or "<act" in head or "<fml-apml" in head) and BML not in head)


def upgrade(text: str, source: str) -> tuple[str, list[d.Diagnostic]]:
    """BML 1.0 text for an older encoding, and a warning per construct upgraded or left out."""
    up = Upgrade(source, safe_xml.lines(text))
    if text.lstrip()[:1] in ("[", "{"):
        return _from_json(text, up), up.diagnostics
    root = _parse(text, up)
    blocks = [root] if _local(root.tag) == "bml" else [e for e in root.iter() if _local(e.tag) == "bml"]
    if not blocks:
        return text, up.diagnostics
    for element in root.iter():
        if isinstance(element.tag, str) and _local(element.tag) in ("fml",) and len(element):
            up.note(element.sourceline, "FML has no BML 1.0 equivalent: left out", "CUSTOM_BEHAVIOUR_NOT_SUPPORTED")
    dialect = (
        "SmartBody"
        if _local(root.tag) == "act"
        else "Greta"
        if (_local(root.tag) == "fml-apml" or _namespace(blocks[0].tag) == GRETA)
        else "EMBOTS"
    )
    up.note(blocks[0].sourceline, f"pre-1.0 BML ({dialect}): upgraded to BML 1.0")
    out = []
    for number, block in enumerate(blocks):
        out.append(_block(block, number, up))
    return "\n".join(out), up.diagnostics


def _parse(text: str, up: Upgrade):
    """The older document's root, read by the kernel's safe reader like BML 1.0 (no recovery: broken
    XML is a located error); undeclared prefixes are noted."""
    try:
        document = safe_xml.parse(text, up.source, max_bytes=MAX_BYTES, max_depth=MAX_DEPTH, undeclared_prefixes=True)
    except safe_xml.XMLError as error:
        raise up.fail(error.line or 1, error.column or 1, error.reason) from None
    for problem in document.undeclared_prefixes:
        words = problem.message.split()
        what = f"{words[2]}:{words[4]}" if len(words) >= 5 and words[:2] == ["Namespace", "prefix"] else "an element"
        up.note(
            problem.line,
            f"undeclared prefix in '{what}': no BML 1.0 equivalent, left out",
            "CUSTOM_BEHAVIOUR_NOT_SUPPORTED",
        )
    return document.root


def _local(tag) -> str:
    return tag.split("}")[-1] if isinstance(tag, str) else ""


def _namespace(tag) -> str:
    return tag[1:].split("}")[0] if isinstance(tag, str) and tag.startswith("{") else ""


def _block(block, number: int, up: Upgrade) -> str:
    new = etree.Element(f"{{{BML}}}bml", nsmap={None: BML, "embr": PROJECT})
    new.set("id", block.get("id") or f"bml{number + 1}")
    new.set(LINE, str(block.sourceline))
    if not block.get("id"):
        up.note(block.sourceline, f"<bml> without an id: '{new.get('id')}'")
    composition = (block.get("composition") or "").lower()
    if re.match(r"^\s*(append|chunk)-after\s*\(", composition):
        new.set("composition", block.get("composition"))  # the parser reads it as BMLA's appendAfter / chunkAfter
    elif composition:
        new.set(
            "composition",
            {"blend": "MERGE", "merge": "MERGE", "append": "APPEND", "replace": "REPLACE"}.get(composition, "MERGE"),
        )
        up.note(block.sourceline, f'composition="{block.get("composition")}" read as {new.get("composition")}')
    for old, name in (("character", "characterId"), ("agent", "characterId"), ("characterId", "characterId")):
        if block.get(old):
            new.set(name, block.get(old))
            up.note(block.sourceline, f'{old}="{block.get(old)}" read as characterId')
    for child in block:
        if not isinstance(child.tag, str):
            continue
        made = _behaviour(child, up)
        if made is not None:
            new.append(made)
    return etree.tostring(new, encoding="unicode")


CORE = {
    "speech",
    "gesture",
    "pointing",
    "head",
    "headDirectionShift",
    "gaze",
    "gazeShift",
    "faceLexeme",
    "faceFacs",
    "faceShift",
    "posture",
    "postureShift",
    "locomotion",
    "wait",
    "face",
    "constraint",
    "required",
}
HANDS = {"_LH": "LEFT_HAND", "_RH": "RIGHT_HAND", "_2H": "BOTH_HANDS"}


def _behaviour(element, up: Upgrade):
    tag, line = _local(element.tag), element.sourceline
    if tag not in CORE:
        up.note(line, f"<{tag}> has no BML 1.0 equivalent: left out", "CUSTOM_BEHAVIOUR_NOT_SUPPORTED")
        return None
    if (
        ":" in (element.prefix or "")
        or (element.prefix and element.prefix != "embr")
        or ":" in element.tag.split("}")[-1]
    ):
        up.note(line, f"<{element.prefix}:{tag}> has no BML 1.0 equivalent: left out", "CUSTOM_BEHAVIOUR_NOT_SUPPORTED")
        return None
    attributes = {}
    for name, value in element.attrib.items():
        local = _local(name)
        if ":" in local or (_namespace(name) and _namespace(name) not in (GRETA, BML)):
            up.note(line, f"attribute '{local}' of another namespace: left out", "CUSTOM_ATTRIBUTE_NOT_SUPPORTED")
            continue
        if local in ("type",) and value == "lexicalized":
            continue
        if local in RENAMED:
            up.note(line, f"{local} → {RENAMED[local]}")
            local = RENAMED[local]
        if local in ("agent", "character"):
            attributes[f"{{{PROJECT}}}character"] = value
            up.note(
                line,
                f'per-behaviour {local}="{value}": kept as embr:character (that character performs it)',
                "CUSTOM_ATTRIBUTE_NOT_SUPPORTED",
            )
            continue
        if local == "wait":
            up.note(line, f'wait="{value}" has no BML 1.0 equivalent: left out', "CUSTOM_ATTRIBUTE_NOT_SUPPORTED")
            continue
        for old_sync, new_sync in (("stroke_start", "strokeStart"), ("stroke_end", "strokeEnd")):
            value = re.sub(rf":{old_sync}\b", f":{new_sync}", value)
        attributes[local] = value
    if tag == "face" and attributes.get("type", "").lower() == "facs":
        attributes.pop("type")
        tag = "faceFacs"
        up.note(line, '<face type="facs"> → <faceFacs>')
    if tag == "gesture" and attributes.get("lexeme", "")[-3:].upper() in HANDS and "mode" not in attributes:
        attributes["mode"] = HANDS[attributes["lexeme"][-3:].upper()]
        attributes["lexeme"] = attributes["lexeme"][:-3]
        up.note(line, f'lexeme suffix → mode="{attributes["mode"]}"')
    if tag == "face":
        lexeme = attributes.pop("type", None) or next(
            (c.get("lexeme") for c in element if _local(c.tag) == "lexeme"), None
        )
        tag = "faceLexeme"
        attributes["lexeme"] = lexeme or "neutral"
        up.note(line, f'<face> → <faceLexeme lexeme="{attributes["lexeme"]}">')
    if tag == "head" and "lexeme" not in attributes and "type" in attributes:
        attributes["lexeme"] = attributes.pop("type").upper()
        up.note(line, f'<head type> → lexeme="{attributes["lexeme"]}"')
    if tag == "gesture" and attributes.get("lexeme", "").upper() in HEAD_LEXEMES:
        tag = "head"
        up.note(line, f"gesture lexeme {attributes['lexeme']} → <head>")
    if tag not in ("constraint", "required") and "id" not in attributes:
        attributes["id"] = f"{tag}{line}"
    new = etree.Element(f"{{{BML}}}{tag}")
    new.set(LINE, str(line))
    for name, value in attributes.items():
        if name in ("text", "language", "voice", "type") and tag == "speech":
            continue
        new.set(name, value)
    if tag == "speech":
        new.append(_speech_text(element, up))
    else:
        for child in element:
            if isinstance(child.tag, str) and _local(child.tag) == "description":
                new.append(_copy(child))
    return new


def _speech_text(element, up: Upgrade):
    """The speech's words and marks as a BML 1.0 ``<text>``: EMBOTS' own ``<text>``, SSML's
    ``<mark name>``, Greta's ``<tm id>``."""
    source = next((c for c in element if isinstance(c.tag, str) and _local(c.tag) == "text"), element)
    text = etree.Element(f"{{{BML}}}text")
    text.text = source.text or ""
    last = None
    for child in source:
        if not isinstance(child.tag, str):
            continue
        tag = _local(child.tag)
        if tag in ("sync", "mark", "tm"):
            mark = etree.SubElement(text, f"{{{BML}}}sync")
            mark.set("id", child.get("id") or child.get("name") or f"m{child.sourceline}")
            mark.set(LINE, str(child.sourceline))
            if tag != "sync":
                up.note(child.sourceline, f'<{tag}> → <sync id="{mark.get("id")}">')
            mark.tail = child.tail or ""
            last = mark
        else:
            if tag not in ("description",):
                up.note(
                    child.sourceline,
                    f"<{tag}> in a speech has no BML 1.0 equivalent: left out",
                    "CUSTOM_BEHAVIOUR_NOT_SUPPORTED",
                )
            if last is not None:
                last.tail = (last.tail or "") + (child.tail or "")
            else:
                text.text = (text.text or "") + (child.tail or "")
    return text


def _copy(element):
    new = etree.Element(f"{{{BML}}}{_local(element.tag)}", {k: v for k, v in element.attrib.items()})
    new.text = element.text
    for child in element:
        if isinstance(child.tag, str):
            new.append(_copy(child))
            new[-1].tail = child.tail
    return new


def _from_json(text: str, up: Upgrade) -> str:
    if len(text) > MAX_BYTES:
        raise up.fail(1, 1, f"the document is {len(text):,} characters: more than the {MAX_BYTES:,} read")
    deep = _too_deep(text)
    if deep is not None:
        line = text.count("\n", 0, deep) + 1
        raise up.fail(line, deep - text.rfind("\n", 0, deep), f"JSON BML nested more than {MAX_JSON_DEPTH} deep")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as error:
        raise up.fail(error.lineno, error.colno, f"JSON BML: {error.msg}") from None
    items = data if isinstance(data, list) else data.get("behaviours", data.get("bml", [data]))
    block = etree.Element(f"{{{BML}}}bml", nsmap={None: BML})
    block.set("id", "json1")
    up.note(1, "JSON BML (Performs): read as one BML 1.0 block")
    for number, item in enumerate(items if isinstance(items, list) else []):
        if not isinstance(item, dict) or "type" not in item:
            up.note(1, f"item {number}: a behaviour object needs a type")
            continue
        if not re.fullmatch(r"[A-Za-z_][\w.-]*", str(item["type"])):
            up.note(1, f"item {number}: type '{item['type']}' is not a behaviour name")
            continue
        element = etree.SubElement(block, f"{{{BML}}}{item['type']}")
        if not _set(element, "id", item.get("id", f"j{number}"), number, up):
            element.set("id", f"j{number}")
        for name, value in item.items():
            if name in ("type", "id") or not re.fullmatch(r"[A-Za-z_][\w.-]*", str(name)):
                continue
            if name in SIGN_ATTRIBUTES:
                up.note(
                    1,
                    f"item {number}: sign-language attribute '{name}' has no BML 1.0 equivalent",
                    "CUSTOM_ATTRIBUTE_NOT_SUPPORTED",
                )
                continue
            _set(element, name, value, number, up)
        if item["type"] == "gesture" and "lexeme" not in item:
            element.set("lexeme", "BEAT")
            up.note(
                1, f"item {number}: a gesture without a lexeme (a sign) is shown as a BEAT", "CANNOT_CREATE_BEHAVIOR"
            )
    return etree.tostring(block, encoding="unicode")


def _set(element, name: str, value, number: int, up: Upgrade) -> bool:
    """Set a JSON item's attribute; one that XML cannot hold (control characters) is noted and left out."""
    try:
        element.set(name, str(value))
        return True
    except ValueError:
        up.note(1, f"item {number}: '{name}' holds characters XML cannot: left out", "CUSTOM_ATTRIBUTE_NOT_SUPPORTED")
        return False


def _too_deep(text: str) -> int | None:
    """The offset where JSON ``text`` nests arrays and objects deeper than :data:`MAX_JSON_DEPTH`, else
    None: one pass over its brackets, quotes and backslashes (strings skipped), no recursion."""
    depth, quoted, skip = 0, False, -1
    for found in _JSON_MARKS.finditer(text):
        at, mark = found.start(), found.group()
        if at < skip:
            continue
        if quoted:
            if mark == "\\":
                skip = at + 2  # the escaped character
            elif mark == '"':
                quoted = False
        elif mark == '"':
            quoted = True
        elif mark in "[{":
            depth += 1
            if depth > MAX_JSON_DEPTH:
                return at
        elif mark in "]}":
            depth -= 1
    return None
