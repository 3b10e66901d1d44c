"""``<speech>``: the speech plan's mouth, with a key pose at each sync mark to carry its feedback.

A plan with viseme curves (a voice's phonemes through a lip-sync model) is sampled every frame by
the lip-sync actuator (``LIPSYNC``, as EMBRScript's ``SPEECH`` is), cut into one span per sync —
or, compiled for EMBRScript text (``CompileContext.mouth``), keyed where the curves bend so that
the morphs' linear ramps stay within :data:`TOLERANCE` of them; a
plan with viseme peaks only (the text estimate) gives viseme morph keys that open on each peak and
nearly close between two, and a channel-holding key at each sync (the viseme curve's own value
there; the body's resting viseme where the plan has none)."""

from __future__ import annotations

from collections.abc import Mapping

from embr_kernel.core import description as d
from embr_kernel.core.mouth import TOLERANCE, mouth_keys
from embr_kernel.core.speech import VisemeCurves

from ..context import CompileContext, Compiler, Keys
from ..model import Behaviour

FIRST = 0.001  # seconds: a block's key poses start 1 ms after their behaviour (the start sync's)


def speech(b: Behaviour, times: Mapping[str, float], context: CompileContext) -> Keys:
    plan, resting = context.schedule.speech[b.id], context.body.viseme
    start = times["start"]
    if plan.curves is not None and context.mouth == "lipsync":
        return _sampled(b, plan.curves, times)
    if plan.curves is not None:
        return _keyed(b, plan.curves, times, resting)
    keys: Keys = []
    previous: str | None = None  # the morph of the viseme before
    visemes = list(plan.visemes)
    for n, viseme in enumerate(visemes):  # open on each viseme, nearly closed between two
        constraints = [d.MorphTarget(viseme.morph, viseme.weight)]
        if previous and previous != viseme.morph:
            constraints.append(d.MorphTarget(previous, 0.0))
        keys.append((start + viseme.time, None, tuple(constraints)))
        if n + 1 < len(visemes):
            keys.append((start + (viseme.time + visemes[n + 1].time) / 2, None, (d.MorphTarget(viseme.morph, 0.1),)))
        previous = viseme.morph
    if previous:
        keys.append((start + plan.duration, "end", (d.MorphTarget(previous, 0.0),)))
    viseme_keys = list(keys)  # the viseme keys alone
    for sync in b.syncs:  # a channel-holding key at each mark: the viseme curve's own value there
        if sync == "end" or sync not in times:
            continue
        before = [k for k in viseme_keys if k[0] <= times[sync]]
        morph = before[-1][2][0].morph if before else (plan.visemes[0].morph if plan.visemes else resting)
        if morph is not None:
            keys.append((times[sync], sync, (d.MorphTarget(morph, _curve(viseme_keys, times[sync], morph)),)))
    if "end" in times and resting is not None and not any(k[1] == "end" for k in keys):
        keys.append((times["end"], "end", (d.MorphTarget(resting, 0.0),)))
    return keys


def _sampled(b: Behaviour, curves: VisemeCurves, times: Mapping[str, float]) -> Keys:
    """The curves sampled every frame (``LIPSYNC``), cut at each sync so that the key pose ending
    there carries the sync's feedback: one key per sync time, and one where the curves end."""
    start = times["start"]
    syncs: dict[float, list[str]] = {}
    for s in dict.fromkeys((*b.syncs, "end")):
        if s in times:
            syncs.setdefault(max(round(times[s] - start, 3), FIRST), []).append(s)
    cuts = sorted({*syncs, round(float(curves.times[-1]), 3)})
    keys: Keys = []
    for before, t in zip([0.0, *cuts], cuts, strict=False):
        mouth = (d.Lipsync(curves.between(before, t)),)
        keys += [(start + t, sync, mouth) for sync in syncs.get(t, [None])]
    return keys


def _keyed(b: Behaviour, curves: VisemeCurves, times: Mapping[str, float], resting: str | None) -> Keys:
    """Keys where the curves bend and at each sync (:func:`embr_kernel.core.mouth.mouth_keys`);
    the heaviest viseme at a sync comes first (it carries the sync's feedback)."""
    start = times["start"]
    syncs = {round(times[s] - start, 3): s for s in dict.fromkeys((*b.syncs, "end")) if s in times}
    keys: Keys = []
    for t, morphs in mouth_keys(curves, TOLERANCE, also=syncs):
        constraints = [d.MorphTarget(m, w) for m, w in morphs.items()]
        sync = syncs.get(t)
        if sync is not None:
            weights = curves.at(t)
            if len(curves.morphs):
                heaviest = d.MorphTarget(curves.morphs[int(weights.argmax())], round(float(weights.max()), 4))
                constraints = [heaviest] + [c for c in constraints if c.morph != heaviest.morph]
            elif resting is not None:
                constraints = [d.MorphTarget(resting, 0.0)]
        if constraints:
            keys.append((start + t, sync, tuple(constraints)))
    return keys


def _curve(keys: Keys, t: float, morph: str) -> float:
    """The value the morph ramps have for ``morph`` at ``t`` (linear between its keys, 0 before)."""
    points = sorted(
        (time, c.value)
        for time, _, constraints in keys
        for c in constraints
        if isinstance(c, d.MorphTarget) and c.morph == morph
    )
    value, last_t = 0.0, None
    for time, v in points:
        if time >= t:
            return value if last_t is None else value + (v - value) * (t - last_t) / max(time - last_t, 1e-9)
        value, last_t = v, time
    return value


COMPILERS = {"speech": Compiler(speech)}
