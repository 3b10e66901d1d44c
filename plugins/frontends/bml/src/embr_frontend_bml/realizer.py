"""BML blocks on a running engine: composition, interruption and live feedback in BML's XML.

::

    realizer = BMLRealizer(engine)
    realizer.on_feedback(print)               # each message as the standard's XML
    realizer.submit(text, "dialogue.xml")     # diagnostics; ScriptError (nothing changes) if refused
    realizer.interrupt("bml1")                # what runs fades out, what is pending is dropped

Per character, a block's ``composition`` says when it starts: ``MERGE`` (the default) now, beside
what runs; ``APPEND`` when the character's current and pending blocks are predicted to end;
``REPLACE`` now, after interrupting the character's running and pending blocks. BMLA's attributes:
``bmla:interrupt="b1 b2"`` interrupts those blocks first; ``bmla:appendAfter`` (and ``chunkAfter``,
read the same way) starts when those are predicted to end, ``bmla:onStart`` when they start; an
unknown block id is a warning and counts as finished. Feedback:
``predictionFeedback`` when a block is accepted, ``blockProgress :start`` when its first sequence
starts, a ``syncPointProgress`` per sync when a frame reaches it, ``blockProgress :end`` (``bmla:status``
``DONE``, or ``INTERRUPTED`` at once when interrupted).
"""

from __future__ import annotations

import time as clock
from collections.abc import Callable

import attrs
from lxml import etree

from embr_kernel import description as d

from .compile import compile_block
from .feedback import _TYPE, _element
from .lexicon import Lexicon, default_lexicon
from .model import BMLA
from .parser import read
from .timing import BlockFailed, schedule


@attrs.define(eq=False)
class BlockState:
    id: str
    character: str
    sequences: tuple[int, ...]
    start: float  # engine time: its time 0
    end: float  # predicted
    status: str = "PENDING"  # PENDING, IN_EXEC, DONE, INTERRUPTED
    ended: set = attrs.field(factory=set)


class BMLRealizer:
    def __init__(self, engine, lexicon: Lexicon | None = None, fade: float = 0.3, planner=None):
        """``planner``: a speech planner's ``plan`` (default: the first the engine's kernel has
        registered, else the text estimate)."""
        from embr_kernel.speech import estimate
        self.engine, self.lexicon, self.fade = engine, lexicon or default_lexicon(), fade
        installed = list(engine.kernel.speech_planners.implementations().values())
        self.planner = planner or (installed[0].plan if installed else estimate)
        self.blocks: dict[str, BlockState] = {}
        self.sent: list[str] = []  # every message, in order (``feedback()``)
        self._listeners: list[Callable[[str], None]] = []
        self._by_sequence: dict[int, BlockState] = {}
        engine.subscribe(self._event)

    def on_feedback(self, listener: Callable[[str], None]) -> None:
        """Call ``listener(xml)`` for every feedback message from now on."""
        self._listeners.append(listener)

    def submit(self, text: str, source: str = "<bml>") -> list[d.Diagnostic]:
        """Read, solve, compose and schedule every block of ``text``; its diagnostics (each also
        sent as ``warningFeedback``). Raises ``ScriptError`` — and changes nothing — if a block is
        refused."""
        from embr_kernel.errors import ScriptError
        blocks, diagnostics = read(text, source)
        solved = []
        for block in blocks:
            try:
                solved.append(schedule(block, self.lexicon, self.planner))
            except BlockFailed as failure:
                raise ScriptError(diagnostics + list(failure.diagnostics)) from None
            diagnostics += solved[-1].diagnostics
        for result in solved:
            script, problems = compile_block(result, self.lexicon)
            diagnostics += problems + self._start(result, script)
        for x in diagnostics:
            found = _TYPE.match(x.message)
            warning = _element("warningFeedback", id=str(x.location), type=found.group(1) if found else "WARNING")
            warning.text = _TYPE.sub("", x.message)
            self._send(warning)
        return diagnostics

    def _start(self, result, script: d.Script) -> None:
        block, engine = result.block, self.engine
        character = engine.instance(block.character).name if block.character else next(iter(engine.instances))
        now = engine.time
        offset = 0.0
        notes = []
        for target in _ids(block.extensions.get(f"{{{BMLA}}}interrupt")):
            if target in self.blocks:
                self.interrupt(target)
        after = _ids(block.extensions.get(f"{{{BMLA}}}appendAfter")) + _ids(block.extensions.get(f"{{{BMLA}}}chunkAfter"))
        starting = _ids(block.extensions.get(f"{{{BMLA}}}onStart"))
        for target in after + starting:
            if target not in self.blocks:
                notes.append(d.Diagnostic("warning", block.location or d.Location(block.source, 1),
                                          f"[CUSTOM_ATTRIBUTE_NOT_SUPPORTED] no block '{target}' is known: "
                                          "counted as finished"))
        waits = [self.blocks[t].end for t in after if t in self.blocks and
                 self.blocks[t].status in ("PENDING", "IN_EXEC")]
        waits += [self.blocks[t].start for t in starting if t in self.blocks and self.blocks[t].status == "PENDING"]
        if waits:
            offset = max(max(waits) - now, 0.0)
        if block.composition == "REPLACE":
            for state in list(self.blocks.values()):
                if state.character == character and state.status in ("PENDING", "IN_EXEC"):
                    self.interrupt(state.id)
        elif block.composition == "APPEND":
            previous = [s.end for s in self.blocks.values() if s.character == character and
                        s.status in ("PENDING", "IN_EXEC")]
            offset = max(previous + [now + offset]) - now
        items = tuple(attrs.evolve(item, character=character, start=d.Start(
            "relative", item.start.value + offset * 1000.0)) if isinstance(item, d.Sequence) else item
            for item in script.items)
        if block.id in self.blocks and self.blocks[block.id].status in ("PENDING", "IN_EXEC"):
            self.interrupt(block.id)  # a block id sent again replaces its earlier block
        first = engine.sequences()
        engine.submit_description(attrs.evolve(script, items=items))
        numbers = tuple(range(first, engine.sequences()))
        length = max(result.times.values(), default=0.0)
        state = BlockState(block.id, character, numbers, now + offset, now + offset + length)
        self.blocks[block.id] = state
        for number in numbers:
            self._by_sequence[number] = state
        prediction = _element("predictionFeedback", characterId=character)
        prediction.append(_element("bml", id=block.id, globalStart=state.start, globalEnd=state.end))
        self._send(prediction)
        if not numbers:  # nothing to move (a block that only interrupts): it starts and ends at once
            state.status = "IN_EXEC"
            self._send(_element("blockProgress", id=f"{state.id}:start", globalTime=now, characterId=character,
                                bmla_status="IN_EXEC", bmla_posixTime=int(clock.time() * 1000)))
            self._finish(state, "DONE", now)
        return notes

    def interrupt(self, block_id: str) -> None:
        """Stop a block gracefully: its motion fades out, its pending syncs report nothing."""
        state = self.blocks.get(block_id)
        if state is None or state.status in ("DONE", "INTERRUPTED"):
            return
        self.engine.stop(state.sequences, self.fade)
        self._finish(state, "INTERRUPTED", self.engine.time)

    def _finish(self, state: BlockState, status: str, at: float) -> None:
        state.status = status
        self._send(_element("blockProgress", id=f"{state.id}:end", globalTime=at, characterId=state.character,
                            bmla_status=status, bmla_posixTime=int(clock.time() * 1000)))

    def _event(self, event) -> None:
        state = self._by_sequence.get(event.sequence) if event.sequence is not None else None
        if state is None or state.status in ("DONE", "INTERRUPTED"):
            return
        if event.kind == "sequence-start" and state.status == "PENDING":
            state.status = "IN_EXEC"
            self._send(_element("blockProgress", id=f"{state.id}:start", globalTime=state.start,
                                characterId=state.character, bmla_status="IN_EXEC",
                                bmla_posixTime=int(clock.time() * 1000)))
        elif event.kind == "key":
            for fid in event.feedback_ids:
                if fid.startswith(f"{state.id}:"):
                    self._send(_element("syncPointProgress", id=fid, time=event.actual - state.start,
                                        globalTime=event.actual, characterId=state.character))
        elif event.kind == "sequence-end":
            state.ended.add(event.sequence)
            if state.ended >= set(state.sequences):
                self._finish(state, "DONE", event.actual)

    def feedback(self) -> tuple[str, str]:
        """Every message sent so far as one document (``OUT.bmlfeedback.xml`` of a bake)."""
        body = "\n".join(f"  {m}" for m in self.sent)
        return ".bmlfeedback.xml", (f'<?xml version="1.0" encoding="UTF-8"?>\n<feedback xmlns="urn:embr-python:bml:1">'
                                    f"\n{body}\n</feedback>\n")

    def _send(self, element) -> None:
        text = etree.tostring(element, encoding="unicode")
        self.sent.append(text)
        for listener in list(self._listeners):
            listener(text)


def _ids(value: str | None) -> list[str]:
    return [v for v in (value or "").replace(",", " ").split() if v]
