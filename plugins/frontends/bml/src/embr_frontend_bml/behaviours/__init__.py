"""One compiler per element, by behaviour family: :mod:`.gesture`, :mod:`.head`, :mod:`.gaze`,
:mod:`.face`, :mod:`.pointing`, :mod:`.posture` (posture and locomotion), :mod:`.speech`.

:func:`registry` is the one lookup the compiler uses: the built-in compilers (:data:`COMPILERS`,
keyed by the core element's name) and, keyed by their ``element``, the extension handlers that
plugins register through ``register_frontend_extensions`` (:mod:`..extensions`; their
``keys(behaviour, times)`` are the key poses, none for a handler that only acts). A behaviour with
an inline EMBRScript description is realized by it whatever its element (:mod:`..inline`).
"""

from __future__ import annotations

from collections.abc import Mapping

from .. import inline
from ..context import CompileContext, Compiler, Keys
from ..model import Behaviour
from . import face, gaze, gesture, head, pointing, posture, speech


def _still(b: Behaviour, times: Mapping[str, float], context: CompileContext) -> Keys:
    """A ``<wait>`` is its timing: nothing moves."""
    return []


COMPILERS: dict[str, Compiler] = {
    **gesture.COMPILERS,
    **head.COMPILERS,
    **gaze.COMPILERS,
    **face.COMPILERS,
    **pointing.COMPILERS,
    **posture.COMPILERS,
    **speech.COMPILERS,
    "wait": Compiler(_still),
}


def registry(elements: Mapping[str, object]) -> dict[str, Compiler]:
    """``{element: compiler}``: the built-in ones, then the extension handlers ``elements`` (later win)."""
    found = dict(COMPILERS)
    for element, handler in elements.items():
        found[element] = Compiler(_extension_keys(handler))
    return found


def _extension_keys(handler):
    made = getattr(handler, "keys", None)
    return lambda b, times, context: made(b, times) if made else []


def keys_of(
    b: Behaviour, times: Mapping[str, float], context: CompileContext, compilers: Mapping[str, Compiler]
) -> Keys | None:
    """The behaviour's key poses (its inline EMBRScript's, where it has one); None if nothing
    compiles its element."""
    if inline.script_of(b) is not None:  # inline EMBRScript, as written (its targets are the script's)
        return inline.keys(b, times, b.syncs)
    compiler = compilers.get(b.kind)
    return None if compiler is None else compiler.keys(b, times, context)
