"""BML extensions: what an element of another namespace means, and lexicon files from plugins.

An extension is an object a plugin registers through the kernel's ``register_frontend_extensions``
hook with ``frontend = "bml"`` (this front-end's own BMLA/BMLT handlers are registered the same
way). It may have:

- ``element``: the ``{namespace}tag`` it handles. Such an element is read like a core behaviour:
  its ``syncs`` (default ``start``, ``end``) take sync references and are solved with the block,
  ``nominal`` gives their nominal times (seconds from its start), and it is not reported as
  unsupported. Then ``keys(behaviour, times)`` may return key poses as the compiler's core
  behaviours do — ``[(seconds, sync or None, (constraint, …)), …]`` — found by element in the one
  registry of compilers (:func:`.behaviours.registry`); a ``keys`` that raises ``LookupError`` is
  reported as a warning with its message. ``act(behaviour, realizer, block_id)`` is called by a
  running :class:`~.realizer.BMLRealizer` when its start is reached (interrupt a block, activate
  one, change a running behaviour).
- ``lexicons``: paths of lexicon files (the format of ``lexicon/*.toml``) added after the built-in
  ones and before embr.toml's.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import attrs

from embr_kernel.core import description as d
from embr_kernel.core.numbers import plain_number

from .model import BMLA, BMLT, Behaviour


@attrs.frozen
class Element:
    """A namespaced element handled by this front-end (the plain record the built-ins use)."""

    name: str
    element: str
    keys: object = None  # (behaviour, times) -> key list
    act: object = None  # (behaviour, realizer, block_id) -> None
    syncs: tuple[str, ...] = ("start", "end")
    nominal: Mapping[str, float] = attrs.field(factory=lambda: {"end": 0.0})
    notes: str = ""
    frontend: str = "bml"


def handlers(extensions=()) -> dict[str, object]:
    """``{element: handler}``: the built-in ones, then those of ``extensions`` (later win)."""
    found: dict[str, object] = {e.element: e for e in BUILT_IN}
    for extension in extensions:
        if getattr(extension, "element", None):
            found[extension.element] = extension
    return found


def lexicon_files(extensions=()) -> list[Path]:
    return [Path(p) for e in extensions for p in getattr(e, "lexicons", ())]


def ids(value: str | None) -> list[str]:
    """Block ids in an attribute (``"b1 b2"``, commas allowed)."""
    return [v for v in (value or "").replace(",", " ").split() if v]


def _number(b: Behaviour, name: str, default: float | None = None) -> float:
    value = b.attributes.get(name)
    if value in (None, ""):
        if default is None:
            raise LookupError(f'[CUSTOM_ATTRIBUTE_NOT_SUPPORTED] <{_short(b)} id="{b.id}"> needs {name}')
        return default
    number = plain_number(str(value).strip())
    if number is None:
        raise LookupError(
            f"[CUSTOM_ATTRIBUTE_NOT_SUPPORTED] {name}=\"{str(value)[:40]}\" of '{b.id}' is not a number "
            "(ASCII digits, sign, point, exponent)"
        )
    return number


def _short(b: Behaviour) -> str:
    namespace, _, tag = b.kind[1:].partition("}")
    return f"{ {BMLA: 'bmla', BMLT: 'bmlt'}.get(namespace, namespace) }:{tag}"


# -- BMLT emitters: the autonomous behaviours' parameters -------------------------------------------


def _blink_emitter(b: Behaviour, times):
    """``avgwaitingtime`` (s between blinks) → ``blinkProbability`` (the mean interval, ms)."""
    waiting = _number(b, "avgwaitingtime", 4.0)
    return [(times["start"], "start", (d.AutonomousTarget("blinkProbability", max(waiting, 0.0) * 1000.0),))]


def _breathing_emitter(b: Behaviour, times):
    """``avgwaitingtime`` (s from one breath to the next) → ``breathingFrequency`` (Hz)."""
    waiting = _number(b, "avgwaitingtime", 1 / 0.35)
    return [(times["start"], "start", (d.AutonomousTarget("breathingFrequency", 1.0 / max(waiting, 1e-3)),))]


# -- BMLA: interrupt, activate, parametervaluechange ------------------------------------------------


def _interrupt(b: Behaviour, realizer, block_id: str) -> None:
    """``<bmla:interrupt target include exclude>``: the target blocks, or only their behaviours
    ``include`` less ``exclude`` (ids the target does not have: one warning naming them)."""
    include, exclude = ids(b.attributes.get("include")) or None, ids(b.attributes.get("exclude")) or None
    for target in ids(b.attributes.get("target")):
        if target not in realizer.blocks:
            realizer.warn(
                f"[CUSTOM_ATTRIBUTE_NOT_SUPPORTED] interrupt '{b.id}': no block '{target}' is known: "
                "nothing to interrupt",
                b.location,
                f"{block_id}:{b.id}",
            )
            continue
        unknown = realizer.interrupt(target, include, exclude)
        if unknown:
            realizer.warn(
                f"[CUSTOM_ATTRIBUTE_NOT_SUPPORTED] interrupt '{b.id}': block '{target}' has no behaviour "
                f"{', '.join(repr(u) for u in unknown)}: left alone",
                b.location,
                f"{block_id}:{b.id}",
            )


def _activate(b: Behaviour, realizer, block_id: str) -> None:
    for target in ids(b.attributes.get("target")):
        if target not in realizer.blocks:
            realizer.warn(
                f"[CUSTOM_ATTRIBUTE_NOT_SUPPORTED] activate '{b.id}': no block '{target}' is known: "
                "nothing to activate",
                b.location,
                f"{block_id}:{b.id}",
            )
        realizer.activate(target)


def trajectory(b: Behaviour) -> tuple[str, float, float | None]:
    """A parametervaluechange's ``<bmla:trajectory>``: (type, targetValue, initialValue or None)."""
    found = next((a for tag, a in b.children if tag == "trajectory"), None)
    if found is None:
        raise LookupError(f"[CUSTOM_BEHAVIOUR_NOT_SUPPORTED] parametervaluechange '{b.id}' needs a <bmla:trajectory>")
    kind = (found.get("type") or "linear").lower()
    if kind not in ("linear", "instant"):
        raise LookupError(f"[CUSTOM_ATTRIBUTE_NOT_SUPPORTED] trajectory type=\"{kind}\" of '{b.id}': linear or instant")
    target = plain_number(str(found.get("targetValue", "")).strip())
    given = found.get("initialValue")
    initial = plain_number(str(given).strip()) if given not in (None, "") else None
    if target is None or (given not in (None, "") and initial is None):
        raise LookupError(
            f"[CUSTOM_ATTRIBUTE_NOT_SUPPORTED] trajectory of '{b.id}' needs a numeric "
            "targetValue (and initialValue, where given)"
        )
    return kind, target, initial


def _parameter_change(b: Behaviour, times):
    """A change of a declared (autonomous) parameter, ``target`` empty or a character: a ramp from
    where it is to ``targetValue`` over start–end (``instant``: at start), no jump. A change of a
    behaviour's ``amount`` (``target="block:behaviour"``) is done by the realizer (:func:`_change_amount`)."""
    if ":" in (b.attributes.get("target") or ""):
        return []
    name = b.attributes.get("paramId", "")
    kind, target, initial = trajectory(b)
    keys = []
    if initial is not None:
        keys.append((times["start"], "start", (d.AutonomousTarget(name, initial),)))
    at = times["start"] if kind == "instant" else times["end"]
    keys.append((max(at, times["start"] + 1e-3), "end", (d.AutonomousTarget(name, target),)))
    return keys


def _change_amount(b: Behaviour, realizer, block_id: str) -> None:
    if ":" in (b.attributes.get("target") or ""):
        realizer.change_amount(b, block_id)


BUILT_IN = (
    Element(
        "bmlt-blinkemitter",
        f"{{{BMLT}}}blinkemitter",
        keys=_blink_emitter,
        notes="avgwaitingtime → blinkProbability (range: the blinking behaviour's own spread)",
    ),
    Element(
        "bmlt-breathingemitter",
        f"{{{BMLT}}}breathingemitter",
        keys=_breathing_emitter,
        notes="avgwaitingtime → breathingFrequency",
    ),
    Element(
        "bmla-interrupt",
        f"{{{BMLA}}}interrupt",
        act=_interrupt,
        notes="interrupts `target` (or its behaviours `include` less `exclude`) at its start",
    ),
    Element(
        "bmla-activate", f"{{{BMLA}}}activate", act=_activate, notes="activates a preplanned `target` at its start"
    ),
    Element(
        "bmla-parametervaluechange",
        f"{{{BMLA}}}parametervaluechange",
        keys=_parameter_change,
        act=_change_amount,
        nominal={"end": 1.0},
        notes="a declared parameter, or `amount` of a running face behaviour, along its trajectory",
    ),
)
