"""Inline EMBRScript in BML (this project's extension): a behaviour written as key poses.

``<embr:script id="s1" start="speech1:w2">…EMBRScript…</embr:script>`` (namespace
``urn:embr-python:bml:1``) is a behaviour whose syncs are ``start``, the ``FEEDBACK_ID`` of each of
its key poses in time order, and ``end`` (its last key pose and hold): other behaviours reference
them (``s1:peak``) and its own attributes reference theirs (``peak="speech1:w3"``); ``start`` and
``end`` are the behaviour's own bounds (0, and its last key pose's end) whatever keys name them. A core behaviour
with a ``<description type="application/x-embrscript">`` is realized by that script instead of its
core form (the highest-priority description understood); its key poses whose ``FEEDBACK_ID`` is one
of the behaviour's standard syncs (``stroke`` …) are pinned to that sync.

The script's times are nominal: each sequence's ``START`` (``+ms`` or ``ms``, both from the
behaviour's start; ``asap`` is 0) and ``TIME_POINT`` (``+ms`` from that START, ``ms`` from the
behaviour's start); the solved syncs warp them piecewise-linearly, as the lexicon's key poses are.
Only ``K_POSE_SEQUENCE`` s of ``K_POSE`` s are taken (their CHARACTER is the block's).
"""

from __future__ import annotations

import functools

import attrs
import numpy as np

from embr_kernel.core import description as d
from embr_kernel.core.numbers import plain_number

from .model import PROJECT

SCRIPT = f"{{{PROJECT}}}script"
TYPES = ("application/x-embrscript", "text/x-embrscript", "embrscript")


@functools.lru_cache(maxsize=256)
def parsed(text: str) -> d.Script:
    """The inline script's description; raises ScriptError with located diagnostics (lines of the
    script text) and LookupError for what an inline script may not hold."""
    from embr_frontend_embrscript import parse

    script = parse(text, "<inline EMBRScript>")
    for item in script.items:
        other = (
            item.__class__.__name__
            if not isinstance(item, d.Sequence)
            else next((e.__class__.__name__ for e in item.elements if not isinstance(e, d.KeyPose)), None)
        )
        if other:
            raise LookupError(f"inline EMBRScript holds K_POSE_SEQUENCEs of K_POSEs only (found {other})")
    return script


UNDERSTOOD = (*TYPES, "gretabml")  # the description types this front-end reads


def _priority(a) -> float:
    return plain_number(str(a.get("priority") or 0).strip()) or 0.0


def description_of(b) -> str | None:
    """A core behaviour's inline EMBRScript ``<description>``, if that is the highest-priority
    description understood (a higher ``gretabml`` one means the core form, with its qualities)."""
    understood = [
        a for tag, a in b.children if tag == "description" and (a.get("type") or "").strip().lower() in UNDERSTOOD
    ]
    if not understood:
        return None
    best = max(understood, key=_priority)  # the first of equals, as written
    return best.get("#text", "") if best.get("type", "").strip().lower() in TYPES else None


def script_of(b) -> d.Script | None:
    text = b.text if b.kind == SCRIPT else description_of(b)
    return None if text is None else parsed(text)


def timeline(script: d.Script) -> list[tuple[float, float, tuple[str, ...], tuple]]:
    """Each key pose as (seconds from the behaviour's start, hold seconds, feedback ids,
    constraints without their feedback ids), in time order."""
    keys = []
    for sequence in script.sequences:
        start = 0.0 if sequence.start.kind == "asap" else sequence.start.value / 1000.0
        for key in sequence.elements:
            assert isinstance(key, d.KeyPose)  # parsed() lets only key poses through
            at = (start if key.time_point.relative else 0.0) + key.time_point.value / 1000.0
            ids = tuple(dict.fromkeys(c.feedback_id for c in key.constraints if c.feedback_id))
            constraints = tuple(attrs.evolve(c, feedback_id=None) for c in key.constraints)
            keys.append((at, key.hold / 1000.0, ids, constraints))
    keys.sort(key=lambda k: k[0])
    return keys


def syncs_of(script: d.Script) -> tuple[str, ...]:
    """An ``<embr:script>``'s syncs: start, its key poses' feedback ids in time order, end."""
    ids = [i for _, _, found, _ in timeline(script) for i in found if i not in ("start", "end")]
    return ("start", *dict.fromkeys(ids), "end")


def nominal(script: d.Script, syncs: tuple[str, ...]) -> dict[str, float]:
    """Nominal sync times (seconds from start): the key poses that name them; the rest spread
    evenly between their named neighbours; end at the last key pose's end."""
    keys = timeline(script)
    known = {"start": 0.0}
    for at, _, ids, _ in keys:
        for i in ids:
            if i in syncs:
                known.setdefault(i, at)
    known["end"] = max([known.get("end", 0.0)] + [at + hold for at, hold, _, _ in keys])
    times, last = {}, 0.0
    for n, sync in enumerate(syncs):
        if sync in known:
            times[sync] = last = max(known[sync], last)
            continue
        later = next((m for m in range(n + 1, len(syncs)) if syncs[m] in known), len(syncs) - 1)
        previous = next(m for m in range(n - 1, -1, -1) if syncs[m] in times)
        target = max(known.get(syncs[later], last), last)
        times[sync] = last = last + (target - last) * (n - previous) / max(later - previous, 1)
    return times


def keys(b, times, syncs: tuple[str, ...]) -> list:
    """The key poses at their warped times: ``[(seconds, sync or None, constraints), …]``."""
    script = script_of(b)
    assert script is not None  # keys_of asks only for a behaviour with an inline script
    planned = nominal(script, syncs)
    pairs = sorted((planned[s], times[s]) for s in syncs if s in times)
    xs: list[float] = []  # the nominal times, rising
    ys: list[float] = []  # the solved times they go to, never falling
    for x, y in pairs:
        if not xs or x > xs[-1] + 1e-9:
            xs.append(x)
            ys.append(max(y, ys[-1]) if ys else y)

    def warp(t: float) -> float:
        if len(xs) == 1:
            return ys[0] + t - xs[0]
        return float(np.interp(t, xs, ys, left=ys[0] + t - xs[0], right=ys[-1] + t - xs[-1]))

    made, used = [], {"start", "end"}  # those two are the behaviour's own bounds (engine markers)
    for at, hold, ids, constraints in timeline(script):
        labels = [i for i in ids if i in syncs and i not in used]
        used.update(labels)
        made.append((warp(at), labels[0] if labels else None, constraints))
        made += [(warp(at), label, constraints[:1]) for label in labels[1:]]
        if hold > 0:
            made.append((warp(at + hold), None, constraints))
    return made
