"""Feedback: what the engine tells the world about a script's progress.

Every :class:`Event` carries the time it was scheduled for and the engine time it was delivered
at (the frame that reached it: ``actual − scheduled`` is at most one frame). Kinds:

``sequence-start`` / ``sequence-end``
    a sequence began, or its last key's hold (and fade-out) ended;
``key``
    a key pose was reached, on every constraint kind, with the ``FEEDBACK_ID``\\ s it carries;
``mark``
    a marker set with :meth:`~embr_kernel.engine.Engine.mark` was reached (feedback ids, no motion);
``message``
    a script's ``FEEDBACK_MESSAGE`` was read;
``cancelled``
    a ``TIME_RESET`` removed a sequence before its end;
``rejected`` / ``warning``
    a script was refused (nothing of it runs) or read with warnings; ``message`` says why;
``sound``
    a sound (a speech's voice) plays from ``scheduled`` on ``character`` (:meth:`Engine.play`):
    ``sound`` holds it, ``message`` its name; a later one of the same name replaces it (a cut).

Subscribers are Python callables (:meth:`embr_kernel.engine.Engine.subscribe`) and plugins'
:class:`FeedbackListener`\\ s (hook ``register_feedback_listeners``); a bake writes the events next
to its track as JSON lines.
"""

from __future__ import annotations

import json
import warnings
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Protocol, runtime_checkable

import attrs

from embr_kernel.core import description as d
from embr_kernel.core.audio import Sound
from embr_kernel.core.errors import shown

KINDS = (
    "sequence-start",
    "sequence-end",
    "key",
    "mark",
    "message",
    "cancelled",
    "interrupted",
    "rejected",
    "warning",
    "sound",
)


@attrs.frozen
class Event:
    kind: str
    scheduled: float  # engine seconds
    actual: float
    character: str | None = None  # the instance
    sequence: int | None = None  # the engine's number for the sequence (in order of arrival)
    key: int | None = None  # the key pose's index in its sequence
    feedback_ids: tuple[str, ...] = ()
    message: str = ""
    location: str = ""  # file:line
    hold: float = 0.0  # a key pose's HOLD, seconds
    #: A key pose's IK residual (metres; orientations weighed as a 10 cm lever), as the original's
    #: ``error value``: what the joint limits or the reach left unmet. None: nothing solved.
    error: float | None = None
    sound: Sound | None = attrs.field(default=None, eq=False)  # a ``sound`` event's (not in its JSON)

    def to_json(self) -> str:
        data = {
            k: v
            for k, v in attrs.asdict(self, recurse=False).items()
            if k != "sound" and v not in (None, "", ()) and not (k == "hold" and not v)
        }
        data["scheduled"], data["actual"] = round(self.scheduled, 6), round(self.actual, 6)
        if self.error is not None:
            data["error"] = round(self.error, 6)
        return json.dumps(data, sort_keys=True)

    @classmethod
    def rejection(cls, diagnostics: Iterable[d.Diagnostic], at: float) -> Event:
        """The ``rejected`` event of a script refused with these diagnostics (its errors, located)."""
        errors = [x for x in diagnostics if x.severity == "error"]
        message = "; ".join(f"{x.location}: {x.message}" for x in errors)
        return cls("rejected", at, at, message=message, location=str(errors[0].location) if errors else "")


@runtime_checkable
class FeedbackListener(Protocol):
    name: str

    def receive(self, event: Event) -> None:
        """Called once per event, in order; must not raise (a raising listener is reported)."""
        ...


class EventLog:
    """Events collected in order, writable as JSON lines."""

    def __init__(self) -> None:
        self.events: list[Event] = []

    def __call__(self, event: Event) -> None:
        self.events.append(event)

    def write(self, path: str | Path) -> None:
        Path(path).write_text("".join(e.to_json() + "\n" for e in self.events), encoding="utf-8")


def read_events(path: str | Path) -> list[Event]:
    """Events from a JSON-lines file written by :meth:`EventLog.write`."""
    events = []
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        if line.strip():
            data = json.loads(line)
            data["feedback_ids"] = tuple(data.get("feedback_ids", ()))
            events.append(Event(**data))
    return events


Subscriber = Callable[[Event], None]


def deliver(event: Event, subscribers: Iterable[Subscriber], listeners: Iterable[tuple[str, FeedbackListener]]) -> None:
    """Give ``event`` to every subscriber, then every plugin's listener; one that raises is reported
    (a Python warning) and the rest still hear it, so what the engine changed stays whole."""
    for subscriber in list(subscribers):
        try:
            subscriber(event)
        except Exception as error:  # the caller's bug: reported
            warnings.warn(
                f"feedback subscriber {shown(subscriber)} failed on a '{event.kind}' event: {error!r}", stacklevel=3
            )
    for name, listener in listeners:
        try:
            listener.receive(event)
        except Exception as error:  # a plugin's listener: reported, never fatal
            warnings.warn(f"feedback listener '{name}' failed: {error!r}", stacklevel=3)
