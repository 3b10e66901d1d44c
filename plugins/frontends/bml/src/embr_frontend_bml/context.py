"""What compiling a block knows besides the block: one frozen record handed to every behaviour's
compiler (:mod:`.behaviours`) instead of a parameter list, and the compiler's own record."""

from __future__ import annotations

from collections.abc import Callable, Mapping

import attrs

from .body import Body, Point
from .extensions import handlers
from .lexicon import Lexicon
from .model import Behaviour
from .targets import BUILT_IN as TARGETS
from .timing import Schedule

#: Key poses: ``[(seconds from the block's start, sync or None, (constraint, …)), …]``.
Keys = list[tuple[float, str | None, tuple]]


@attrs.frozen
class Attention:
    """Where the character looks by default: the last ``gazeShift``'s point (a gaze returns there)
    and the last ``headDirectionShift``'s (head movements are made around it); None: straight ahead."""

    gaze: Point | None = None
    head: Point | None = None


#: Looking straight ahead (no gaze or head direction set yet).
AHEAD = Attention()


@attrs.frozen
class CompileContext:
    """A block to compile and whom for. ``instance``: the scene's name of the character (each
    sequence's CHARACTER); ``body``: its body (:mod:`.body`); ``targets``: gaze and pointing targets
    by name (:mod:`.targets`); ``elements``: the extension handlers (:mod:`.extensions`); ``tracking``:
    a BMLRealizer follows dynamic gazes' targets (else they look where the target is now);
    ``looking``: the gaze and head defaults the block starts with (earlier blocks' shifts);
    ``mouth``: how a voiced speech moves the mouth — ``"lipsync"``, its viseme curves sampled
    every frame, or ``"keys"``, morph key poses where they bend (what EMBRScript text can hold). A
    behaviour's compiler gets it with ``body`` and ``looking`` as they are when that behaviour starts."""

    schedule: Schedule
    lexicon: Lexicon
    instance: str
    body: Body
    targets: Mapping[str, Point] = TARGETS
    elements: Mapping[str, object] = attrs.field(factory=handlers)
    tracking: bool = False
    looking: Attention = AHEAD
    mouth: str = attrs.field(default="lipsync", validator=attrs.validators.in_(("lipsync", "keys")))


@attrs.frozen
class Compiler:
    """How one element is realized: ``keys(behaviour, times, context)`` its key poses (``times``:
    its solved syncs, seconds from the block's start; a ``LookupError`` is reported as a warning and
    the behaviour left out); ``problems(behaviour, context)`` what of it cannot be realized while
    the rest is (warnings)."""

    keys: Callable[[Behaviour, Mapping[str, float], CompileContext], Keys]
    problems: Callable[[Behaviour, CompileContext], list[str]] | None = None
