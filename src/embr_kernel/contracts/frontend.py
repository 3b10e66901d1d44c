"""The front-end contract: an input language's text → the motion description.

A front-end plugin (EMBRScript, BML, …) registers a :class:`Frontend`. The
kernel picks the one that claims a file (by content first, then extension)
unless the user names one with ``--frontend``. A front-end whose ``claims``
raises or answers other than ``True``/``False`` is skipped with a
:class:`~embr_kernel.core.errors.PluginWarning`: one broken plugin never stops
every other language from being read.
"""

from __future__ import annotations

import warnings
from typing import Any, Protocol, runtime_checkable

import numpy as np

from embr_kernel.core.errors import EmbrError, PluginWarning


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


def choose_frontend(frontends, source: str, text: str, name: str | None = None, default: str | None = None) -> Frontend:
    """The front-end named, else the one claiming ``text``, else the one whose extensions
    ``source`` has, else ``default`` if installed; an error when none or several qualify."""
    if name:
        return frontends.get(name)
    installed = frontends.implementations()
    claims = {n: _claims(frontends, n, f, text) for n, f in installed.items()}
    installed = {n: f for n, f in installed.items() if claims[n] is not None}
    by_content = [f for n, f in installed.items() if claims[n]]
    by_extension = [f for f in installed.values() if any(source.lower().endswith(e) for e in f.extensions)]
    candidates = by_content or by_extension or ([installed[default]] if default in installed else [])
    if len(candidates) == 1:
        return candidates[0]
    if not candidates:
        hint = "; install embr-frontend-embrscript" if not installed else ""
        raise EmbrError(f"{source}: no front-end reads this (installed: {', '.join(installed) or 'none'}){hint}")
    raise EmbrError(
        f"{source}: more than one front-end claims it ({', '.join(f.name for f in candidates)}); "
        "pick one with --frontend"
    )


def _claims(frontends, name: str, frontend: Frontend, text: str) -> bool | None:
    """Whether ``frontend`` claims ``text``; None, with a warning naming its plugin, where its
    ``claims`` raises or answers neither True nor False."""
    try:
        answer = frontend.claims(text)
    except Exception as error:  # a plugin's bug: skipped, never fatal
        problem = f"raised {error!r}"
    else:
        if isinstance(answer, (bool, np.bool_)):
            return bool(answer)
        problem = f"returned {type(answer).__name__} {answer!r:.60}, not True or False"
    entry = frontends.resolve(name)
    message = (
        f"front-end '{name}' was skipped: its claims() {problem}; from plugin '{entry.plugin}' ({entry.distribution})"
    )
    code = getattr(getattr(frontend.claims, "__func__", None), "__code__", None)
    if code is None:
        warnings.warn(message, PluginWarning, stacklevel=3)
    else:  # located at the plugin's own claims(), shown once there as Python shows warnings
        warnings.warn_explicit(message, PluginWarning, code.co_filename, code.co_firstlineno, registry=_WARNED)
    return None


_WARNED: dict = {}  # what warn_explicit has shown, as a module's __warningregistry__
