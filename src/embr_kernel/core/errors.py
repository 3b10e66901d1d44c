"""The kernel's errors: one message a user can act on, and an exit code.

The CLI prints ``embr: error: <message>`` and exits with ``exit_code``; it never
shows a traceback for these (``--debug`` does).
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from typing import Any

from embr_kernel.core.numbers import MAX_INTEGER_DIGITS


class EmbrError(Exception):
    """An error the user caused and can fix; the message says how."""

    exit_code = 1


class ConfigError(EmbrError):
    """A configuration file or command-line option is wrong."""

    exit_code = 2


class UsageError(EmbrError, TypeError, ValueError):
    """An embedding API called with an argument of the wrong type or out of its range; the call
    changed nothing. A ``TypeError`` and a ``ValueError`` too, so callers catching those still do."""

    exit_code = 2


class PluginWarning(UserWarning):
    """A plugin broke its contract (it raised, or returned what it must not) and was skipped;
    the program goes on without it."""


class UnknownNameError(EmbrError, LookupError):
    """A name that no registry entry, joint, morph, … answers to."""

    exit_code = 2

    def __init__(self, kind: str, name: str, available: Iterable[str], hint: str = ""):
        self.kind, self.name = kind, name
        self.available = sorted(available)
        super().__init__(
            f"unknown {kind} '{name}'{did_you_mean(name, self.available)}; {listing(self.available, kind)}{hint}"
        )


class NameConflictError(EmbrError):
    """Two plugins claim the same name and the configuration picks neither."""

    exit_code = 2

    def __init__(self, kind: str, name: str, distributions: Iterable[str]):
        self.kind, self.name = kind, name
        self.distributions = sorted(distributions)
        kind_key = kind.replace(" ", "_")
        super().__init__(
            f"{kind} '{name}' is registered by {' and '.join(self.distributions)}; choose one in "
            f'embr.toml: [plugins.choose.{kind_key}] {name} = "{self.distributions[0]}"'
        )


def did_you_mean(name: str, candidates: Iterable[str]) -> str:
    """``" (did you mean 'x'?)"`` for the closest candidate, or ``""``."""
    close = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


def listing(names: Iterable[str], kind: str) -> str:
    names = sorted(names)
    if not names:
        return f"no {kind} is installed"
    return f"available: {', '.join(names)}"


class FileError(EmbrError):
    """A file cannot be read or written as asked (not a regular file, too large, a missing or
    read-only folder, a full disk): one line naming the path and the reason."""


class AssetError(EmbrError):
    """A character, configuration, BVH or glTF file is malformed. Each problem
    is one line ``file:line: message`` (``file: message`` where no line is known)."""

    exit_code = 2

    def __init__(self, source: str, message: str, line: int | None = None, more: Iterable[tuple[int | None, str]] = ()):
        self.source = source
        self.problems = [(line, message), *more]
        self.line = line
        super().__init__("\n".join(f"{source}:{n}: {m}" if n else f"{source}: {m}" for n, m in self.problems))


class ScriptError(EmbrError):
    """A script (EMBRScript, BML, …) has errors: it yields no description at all.
    ``diagnostics`` holds every error and warning found, each located."""

    def __init__(self, diagnostics):
        self.diagnostics = list(diagnostics)
        errors = [d for d in self.diagnostics if d.severity == "error"]
        super().__init__("\n".join(str(d) for d in errors) or "the script has errors")


def shown(value: Any, limit: int = 60) -> str:
    """``repr(value)``, shortened to ``limit`` characters for a one-line message."""
    text = (
        repr(value)
        if not isinstance(value, int) or abs(value) < 10**MAX_INTEGER_DIGITS
        else f"an integer of more than {MAX_INTEGER_DIGITS} digits"
    )
    return text if len(text) <= limit else f"{text[: limit - 1]}… ({len(text)} characters)"
