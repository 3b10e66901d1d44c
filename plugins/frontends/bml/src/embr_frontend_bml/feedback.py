"""BML feedback, in the standard's XML, from the engine's own events.

Every sync of a compiled block is a key pose with ``FEEDBACK_ID:block:behaviour:sync``, so its
``key`` event says when it was scheduled (the prediction) and when a frame actually reached it.
From the event log alone, per block: ``<predictionFeedback>`` (the block's predicted start and end),
``<blockProgress id="block:start">``, a ``<syncPointProgress>`` per sync in time order (``time``
from the block's start, ``globalTime`` on the engine's clock), ``<blockProgress id="block:end">``
once its last sequence has ended; and a ``<warningFeedback>`` per diagnostic. ``bmla:status`` and
``bmla:posixTime`` ride along as custom attributes.
"""

from __future__ import annotations

import re
import time as clock
from collections.abc import Iterable, Sequence

from lxml import etree

from embr_kernel import description as d

from .model import BML, BMLA

_TYPE = re.compile(r"^\[([A-Z_]+)\]\s*")


def _element(tag: str, **attributes) -> etree._Element:
    element = etree.Element(f"{{{BML}}}{tag}", nsmap={None: BML, "bmla": BMLA})
    for name, value in attributes.items():
        if value is not None:
            key = f"{{{BMLA}}}{name[5:]}" if name.startswith("bmla_") else name
            element.set(key, f"{value:.4f}" if isinstance(value, float) else str(value))
    return element


def messages(events: Iterable, diagnostics: Sequence[d.Diagnostic] = (), script: d.Script | None = None,
             character: str | None = None) -> list[str]:
    """The BML feedback messages of a run of ``script`` (compiled BML), in the order a realizer
    would send them. A block starts when it was submitted: its sequences start at their solved
    offsets (``START:+ms``) from then."""
    events = list(events)
    keys = [e for e in events if e.kind == "key" and e.feedback_ids]
    blocks: dict[str, dict] = {}
    for e in keys:
        for fid in e.feedback_ids:
            block = fid.split(":", 1)[0]
            info = blocks.setdefault(block, {"sequences": set(), "syncs": [], "character": e.character})
            info["sequences"].add(e.sequence)
            info["syncs"].append((e, fid))
    behaviour_of = {e.sequence: fid.rsplit(":", 1)[0] for e in keys for fid in e.feedback_ids}
    reported = {fid for e in keys for fid in e.feedback_ids}
    for e in events:  # a behaviour's start is its sequence's start, unless a key pose reports it
        if e.kind == "sequence-start" and e.sequence in behaviour_of and \
                f"{behaviour_of[e.sequence]}:start" not in reported:
            block = behaviour_of[e.sequence].split(":", 1)[0]
            blocks[block]["syncs"].append((e, f"{behaviour_of[e.sequence]}:start"))
    ends = {e.sequence: e for e in events if e.kind == "sequence-end"}
    starts = {e.sequence: e for e in events if e.kind == "sequence-start"}
    offsets = {}  # sequence number → its START offset (s) from its block's submission
    if script is not None and starts:
        first = min(starts)
        for k, sequence in enumerate(script.sequences):
            if sequence.start.kind == "relative":
                offsets[first + k] = sequence.start.value / 1000.0
    out: list[tuple[float, int, str]] = []
    for n, x in enumerate(diagnostics):
        found = _TYPE.match(x.message)
        warning = _element("warningFeedback", id=str(x.location), type=found.group(1) if found else "WARNING",
                           characterId=character)
        warning.text = _TYPE.sub("", x.message)
        out.append((-1.0, n, etree.tostring(warning, encoding="unicode")))
    for block, info in blocks.items():
        sequences = sorted(info["sequences"])
        zero = min((starts[s].scheduled - offsets.get(s, 0.0) for s in sequences if s in starts), default=0.0)
        begin = zero
        planned_end = max((ends[s].scheduled for s in sequences if s in ends), default=begin)
        who = info["character"] or character
        prediction = _element("predictionFeedback", characterId=who)
        prediction.append(_element("bml", id=block, globalStart=zero, globalEnd=planned_end))
        out.append((zero - 2e-9, 0, etree.tostring(prediction, encoding="unicode")))
        out.append((zero - 1e-9, 0, etree.tostring(_element(
            "blockProgress", id=f"{block}:start", globalTime=zero, characterId=who, bmla_status="IN_EXEC",
            bmla_posixTime=int(clock.time() * 1000)), encoding="unicode")))
        for e, fid in sorted(info["syncs"], key=lambda item: (item[0].actual, item[1])):
            out.append((e.actual, 1, etree.tostring(_element(
                "syncPointProgress", id=fid, time=e.actual - zero, globalTime=e.actual, characterId=who),
                encoding="unicode")))
        finished = [ends[s].actual for s in sequences if s in ends]
        if len(finished) == len(sequences):
            out.append((max(finished) + 1e-9, 2, etree.tostring(_element(
                "blockProgress", id=f"{block}:end", globalTime=max(finished), characterId=who, bmla_status="DONE",
                bmla_posixTime=int(clock.time() * 1000)), encoding="unicode")))
    return [text for _, _, text in sorted(out, key=lambda item: (item[0], item[1]))]


def document(events: Iterable, diagnostics: Sequence[d.Diagnostic] = (), script: d.Script | None = None) -> str:
    """The messages of a bake as one XML document (``OUT.bmlfeedback.xml``)."""
    body = "\n".join(f"  {m}" for m in messages(events, diagnostics, script))
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<feedback xmlns="urn:embr-python:bml:1" '
            f'xmlns:bml="{BML}">\n{body}\n</feedback>\n')
