"""The front-end contract: an input language's text → the motion description.

A front-end plugin (EMBRScript, BML, …) registers a :class:`Frontend`. The
kernel picks the one that claims a file (by content first, then extension)
unless the user names one with ``--frontend``.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable


@runtime_checkable
class Frontend(Protocol):
    name: str
    #: File extensions this language usually comes in, e.g. ``(".embr",)``.
    extensions: tuple[str, ...]

    def claims(self, text: str) -> bool:
        """Whether ``text`` looks like this language (cheap; no full parse)."""
        ...

    def parse(self, text: str, source: str) -> Any:
        """The motion description of ``text``; ``source`` names it in errors
        (``file:line:col``). Raises the project's own error for bad input."""
        ...
