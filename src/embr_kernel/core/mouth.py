"""A speech's mouth: its viseme curves sampled every frame (:func:`speech_mouth`), or as key poses,
viseme morph keys where the curves bend (:func:`mouth_sequence`).

A key pose's morphs ramp linearly from the key pose before it, whichever morphs that one held, so
each morph still on its way between two of its own bends is keyed, at its own ramp's value, at
every key time in between: each morph then follows the line through its own bends, within the
tolerance of its curve. What any engine that knows EMBR's ``Phon*`` morphs can play (the
original's EMBOTS made one such key per phoneme, one viseme at a time).
"""

from __future__ import annotations

from collections.abc import Iterable

import attrs
import numpy as np

from embr_kernel.core import description as d
from embr_kernel.core.character import Character
from embr_kernel.core.speech import SpeechPlan, VisemeCurves
from embr_kernel.core.visemes import OPENING, viseme_map

TOLERANCE = 0.03  # the most a ramp between two keys departs from the curves
AT_ZERO = d.Start("absolute", 0.0)  # a speech at the script's time 0


def mouth_keys(
    curves: VisemeCurves, tolerance: float = TOLERANCE, also: Iterable[float] = ()
) -> list[tuple[float, dict[str, float]]]:
    """(time, {morph: weight}) in time order (ms-rounded seconds from the speech's start): the
    times the curves bend, and ``also`` (e.g. sync marks, keyed with every morph on its way)."""
    bends = curves.bends(tolerance)
    grid = np.unique(np.round([t for points in bends.values() for t, _ in points] + list(also), 3))
    keyed: dict[float, dict[str, float]] = {float(t): {} for t in grid}
    for morph, points in bends.items():
        ts, ws = np.array(points).T
        values = np.interp(grid, ts, ws)
        i = np.clip(np.searchsorted(ts, grid, side="right") - 1, 0, len(ts) - 2)
        wanted = np.isin(grid, np.round(ts, 3)) | ((ws[i] != ws[i + 1]) & (grid > ts[i]) & (grid < ts[i + 1]))
        for t, w in zip(grid[wanted], values[wanted], strict=True):
            keyed[float(t)][morph] = round(float(w), 4)
    return list(keyed.items())


def mouth_sequence(
    plan: SpeechPlan, character: str, start: d.Start = AT_ZERO, tolerance: float = TOLERANCE
) -> d.Sequence:
    """The plan's mouth as a ``K_POSE_SEQUENCE`` from ``start`` (the speech's start):
    ``MORPH_TARGET`` key poses where its curves bend (a plan without curves: its viseme peaks,
    each opening and closing again)."""
    if plan.curves is not None:
        keys = mouth_keys(plan.curves, tolerance)
    else:
        keys = [(round(v.time, 3), {v.morph: v.weight}) for v in plan.visemes]
        keys = [*keys, (round(plan.duration, 3), {k: 0.0 for _, m in keys for k in m})]
    poses, last = [], 0.0
    for t, morphs in keys:
        at = max(round(t * 1000.0, 3), last + 1.0)  # key poses strictly after each other, from 1 ms on
        if morphs:
            poses.append(
                d.KeyPose(d.TimePoint(at, relative=True), tuple(d.MorphTarget(m, w) for m, w in morphs.items()))
            )
            last = at
    return d.Sequence(character, start, tuple(poses))


def speech_mouth(
    speech: d.Speech, plan: SpeechPlan, at: d.Start, character: Character
) -> tuple[d.Sequence | None, list[str]]:
    """A ``SPEECH``'s mouth from ``at`` (its start) on ``character``'s face, and the warnings to give:
    its plan's viseme curves sampled every frame (one ``LIPSYNC`` key pose over their length),
    else its viseme peaks as keys; its ``LIPSYNC`` (``jaw``: their opening alone) and
    ``ARTICULATION`` applied; None where the face has nothing to say visemes with."""
    kind, face = viseme_map(character.layout.morph_names, character.visemes)
    if speech.lipsync == "off":
        return None, []
    if kind == "none":
        return None, [
            f"{speech.character}'s face has no morphs to say visemes with (Phon*, ARKit or VRM names): "
            f"SPEECH '{speech.id}' is said without lip-sync"
        ]
    jaw = {m for moves in face.values() for m in moves} == {"jawOpen"}
    jaw_only = f"{speech.character}'s face has only jawOpen of a mouth: SPEECH '{speech.id}' moves its jaw"
    warned = [jaw_only] if jaw else []
    curves = plan.curves
    if curves is not None and speech.lipsync == "jaw":  # one shape, opening as far as the visemes would
        opening = np.array([OPENING.get(m, 0.0) for m in curves.morphs])
        opened = np.clip(curves.weights @ opening, 0.0, 1.0)[:, None] if len(opening) else curves.weights[:, :0]
        curves = VisemeCurves(curves.times, ("Phonaah",) if len(opening) else (), opened)
    if curves is not None and len(curves.times) > 1 and face.keys() & set(curves.morphs):
        if speech.articulation != 1.0:
            curves = attrs.evolve(curves, weights=(curves.weights * speech.articulation).clip(0.0, 1.0))
        return lipsync_sequence(curves, speech.character, at, speech.location), warned
    keyed = {v for v, moves in face.items() if v in moves}  # keys name the face's own Phon* only
    sequence = mouth_sequence(attrs.evolve(plan, curves=None), speech.character, at)
    poses = [
        attrs.evolve(k, constraints=tuple(c for c in k.constraints if getattr(c, "morph", None) in keyed))
        for k in sequence.elements
        if isinstance(k, d.KeyPose)
    ]
    elements = tuple(k for k in poses if k.constraints)
    return (attrs.evolve(sequence, elements=elements, location=speech.location) if elements else None), warned


def lipsync_sequence(curves: VisemeCurves, character: str, at: d.Start, location: d.Location | None = None):
    """A sequence from ``at`` whose one key pose samples ``curves`` every frame, over their length."""
    key = d.KeyPose(d.TimePoint(round(float(curves.times[-1]) * 1000.0, 3), relative=True), (d.Lipsync(curves),))
    return d.Sequence(character, at, (key,), location=location)
