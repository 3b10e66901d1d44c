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

    # Optional: ``feedback(script, events) -> (suffix, text) | None``, the language's own feedback
    # of a run (``embr bake`` writes it beside the track: BML's ``.bmlfeedback.xml``); and
    # ``session(engine)``, an object whose ``submit(text, source)`` schedules scripts among each
    # other (BML's composition), whose ``feedback()`` gives that run's feedback and whose optional
    # ``outputs()`` gives more files of the run, ``[(suffix, bytes), …]`` (BML: speech audio).


def choose_frontend(frontends, source: str, text: str, name: str | None = None,
                    default: str | None = None) -> Frontend:
    """The front-end named, else the one claiming ``text``, else the one whose extensions
    ``source`` has, else ``default`` if installed; an error when none or several qualify."""
    from .errors import EmbrError
    if name:
        return frontends.get(name)
    installed = frontends.implementations()
    by_content = [f for f in installed.values() if f.claims(text)]
    by_extension = [f for f in installed.values() if any(source.lower().endswith(e) for e in f.extensions)]
    candidates = by_content or by_extension or ([installed[default]] if default in installed else [])
    if len(candidates) == 1:
        return candidates[0]
    if not candidates:
        hint = "; install embr-frontend-embrscript" if not installed else ""
        raise EmbrError(f"{source}: no front-end reads this (installed: {', '.join(installed) or 'none'}){hint}")
    raise EmbrError(f"{source}: more than one front-end claims it ({', '.join(f.name for f in candidates)}); "
                    "pick one with --frontend")
