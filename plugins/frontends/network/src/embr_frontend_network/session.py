"""One client's input: its own EMBRScript reader (an element may arrive over many messages or
lines, and takes effect at its ``END``), and what each submission did — the *ack*.

A session is fed on the runner's job thread only (:mod:`.runner`), so its reader and the engine
are never touched by two threads at once. Each accepted top-level element is scheduled on its
own (``Engine.submit_description``): an element the engine refuses (an unknown character, a
speech without a voice) changes nothing and the next one goes on.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any

from embr_kernel.core import description as d
from embr_kernel.core.errors import EmbrError, ScriptError
from embr_kernel.engine import Engine

#: The languages a submission may be in: EMBRScript always, BML where its front-end is installed.
LANGUAGES = ("embrscript", "bml")


def bml_installed() -> bool:
    try:
        import embr_frontend_bml  # noqa: F401
    except ImportError:
        return False
    return True


def diagnostic(x: d.Diagnostic) -> dict[str, Any]:
    """A diagnostic as the protocol sends it."""
    return {
        "severity": x.severity,
        "source": x.location.source,
        "line": x.location.line,
        "col": x.location.column,
        "code": "script",
        "message": x.message,
    }


class Session:
    """What one connection has submitted: its reader's state and the sequences it owns."""

    def __init__(
        self,
        engine: Engine,
        name: str,
        max_line_chars: int = 65_536,
        deny_time_reset: bool = False,
        media_dir: str | None = None,
    ):
        """``media_dir``: the only folder its scripts' files (``AUDIO:``, ``PHONEMES:``) may come
        from, or below it (None: no files)."""
        from embr_frontend_embrscript import IncrementalParser

        self.engine, self.name, self.deny_time_reset = engine, name, deny_time_reset
        files: Path | bool = Path(media_dir) if media_dir else False
        self.parser = IncrementalParser(name, max_line_chars=max_line_chars, files=files)
        self.owned: set[int] = set()  # the engine's numbers of the sequences it submitted
        self.active: set[int] = set()  # … of those not ended yet (the server drops them as they end)
        self._bml: Any = None  # its BMLRealizer, once it sends BML

    def read(self, text: str | None) -> tuple[list, bool]:
        """Read ``text`` (EMBRScript, any chunk of it; None: the end of this client's input, where a
        last line without its newline is read and an element still open is rejected): the elements
        it completed, and whether it ended inside a line. No engine is touched (the reading thread)."""
        if text is not None:
            return self.parser.feed(text), False
        partial = self.parser.partial
        return self.parser.finish(), partial

    def take(self, read: tuple[list, bool]) -> dict[str, Any]:
        """Schedule what :meth:`read` completed (on the engine's thread): the ack says what was
        scheduled or rejected (``open``: an element is still being read)."""
        events, partial = read
        ack = self._ack(events)
        if partial:
            where = {"source": self.name, "line": self.parser.line, "col": 1, "code": "partial_line"}
            ack["warnings"].append({"severity": "warning", **where, "message": "the last line had no newline"})
        return ack

    def submit_bml(self, text: str) -> dict[str, Any]:
        """A BML document (whole): through the BML realizer (composition among this client's blocks)."""
        from embr_frontend_bml import BMLRealizer

        if self._bml is None:
            self._bml = BMLRealizer(self.engine)
        ack = _empty()
        first = self.engine.sequences()
        try:
            warnings = self._bml.submit(text, self.name)
        except ScriptError as error:
            ack["errors"] += [diagnostic(x) for x in error.diagnostics if x.severity == "error"]
            ack["warnings"] += [diagnostic(x) for x in error.diagnostics if x.severity != "error"]
            return ack
        ack["warnings"] += [diagnostic(x) for x in warnings]
        ack["accepted"] += self._scheduled(range(first, self.engine.sequences()), "bml")
        return ack

    def _ack(self, events: Iterable) -> dict[str, Any]:
        from embr_frontend_embrscript import Accepted

        ack = _empty()
        for event in events:
            if not isinstance(event, Accepted):
                ack["errors"] += [diagnostic(x) for x in event.diagnostics if x.severity == "error"]
                continue
            item = event.item
            if isinstance(item, d.TimeReset) and self.deny_time_reset:
                where = item.location or d.Location(self.name, self.parser.line)
                ack["errors"].append(
                    diagnostic(d.Diagnostic("error", where, "TIME_RESET is refused by this server (--deny-time-reset)"))
                )
                continue
            first = self.engine.sequences()
            try:
                self.engine.submit_description(d.Script((item,), source=self.name, warnings=event.warnings))
            except ScriptError as error:
                ack["errors"] += [diagnostic(x) for x in error.diagnostics if x.severity == "error"]
                continue
            except EmbrError as error:  # e.g. a usage limit: this element only
                where = getattr(item, "location", None) or d.Location(self.name, self.parser.line)
                ack["errors"].append(diagnostic(d.Diagnostic("error", where, str(error))))
                continue
            ack["warnings"] += [diagnostic(x) for x in event.warnings]
            ack["accepted"] += self._scheduled(range(first, self.engine.sequences()), type(item).__name__)
        ack["open"] = self.parser.open
        return ack

    def _scheduled(self, numbers: range, kind: str) -> list[dict[str, Any]]:
        self.owned.update(numbers)
        self.active.update(numbers)
        pending = {(e.sequence, e.kind): e for e in self.engine.scheduled() if e.sequence in numbers}
        found = []
        for n in numbers:
            start, end = pending.get((n, "sequence-start")), pending.get((n, "sequence-end"))
            either = start or end
            character = either.character if either is not None else None
            found.append(
                {
                    "ref": n,
                    "kind": kind,
                    "character": character,
                    "start_ms": round(start.scheduled * 1000, 3) if start else None,
                    "end_ms": round(end.scheduled * 1000, 3) if end else None,
                }
            )
        return found or [{"ref": None, "kind": kind}]


def _empty() -> dict[str, Any]:
    return {"accepted": [], "errors": [], "warnings": [], "open": False}
