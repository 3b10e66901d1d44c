"""Coarticulation: a plan's phonemes → viseme curves, by a registry of models.

``dominance`` (the default) is Cohen & Massaro's (1993) model: each target i has a weight Tᵢ and a
dominance Dᵢ(t) = αᵢ·exp(−θᵢ·|t − cᵢ|), with its own θ before and after the centre cᵢ (a pause
dominates its whole interval, and the mouth rests before and after the speech); viseme v weighs
Σ_{vᵢ=v} Tᵢ·Dᵢ(t) / Σⱼ Dⱼ(t), the sums over the targets within :data:`REACH` of t. Strong,
narrow targets (bilabials, labiodentals) win even when short; weak ones (/h/, schwa) take their
neighbours' shape; rounding with a slow θ before anticipates. ``ramps`` (overlapping trapezoids,
the strongest wins) is the simple reference. Curves are sampled at 100 Hz, in [0, 1], scaled by ``articulation``.
"""

from __future__ import annotations

import attrs
import numpy as np

from embr_kernel.contracts.speech import PAUSE, SpeechPlan, VisemeCurves

from .amplitude import amplitude
from .tables import VISEMES, PhoneSet, Target, phone_set

RATE = 100.0  # curve samples a second
TAIL = 0.3  # seconds after the last phoneme the curves run on (to the neutral mouth)
REST = 2.0  # dominance of the resting mouth before and after the speech
#: Seconds beyond which a target is left out of the blend: its dominance has fallen below e⁻¹⁸ of
#: its strength there (θ ≥ 6/s), so the model costs linear time in the speech's length.
REACH = 3.0
BLOCK = 2.0  # seconds of curve computed at a time


@attrs.frozen
class Span:
    target: Target
    low: float  # where it dominates fully (a point for a phone, the interval for a pause)
    high: float
    start: float  # the phone's own interval
    end: float


def spans(plan: SpeechPlan, table: PhoneSet, language: str | None) -> list[Span]:
    found = []
    for p in plan.phonemes:
        targets = table.targets(p.symbol, language)
        step = (p.end - p.start) / len(targets)
        for k, target in enumerate(targets):
            start = p.start + k * step
            if target.pause or p.symbol == PAUSE:
                found.append(Span(target, start, start + step, start, start + step))
            else:
                centre = start + target.dominance.centre * step
                found.append(Span(target, centre, centre, start, start + step))
    return found


def _grid(plan: SpeechPlan) -> np.ndarray:
    end = (plan.phonemes[-1].end if plan.phonemes else plan.duration) + TAIL
    return np.arange(0.0, end + 0.5 / RATE, 1.0 / RATE)


def _curves(times: np.ndarray, weights: dict[str, np.ndarray], articulation: float) -> VisemeCurves:
    morphs = tuple(v for v in VISEMES if v in weights)
    table = np.stack([weights[m] for m in morphs], axis=1) if morphs else np.zeros((len(times), 0))
    table = np.clip(table * articulation, 0.0, 1.0)
    table[-1] = 0.0  # the curves end on the neutral mouth
    return VisemeCurves(times, morphs, table)


def dominance(plan: SpeechPlan, language: str | None = None, articulation: float = 1.0) -> VisemeCurves:
    table = phone_set(plan.phone_set)
    times, found = _grid(plan), spans(plan, table, language)
    if found:
        rest = table.targets(PAUSE)[0]
        first, last = found[0].start, found[-1].end
        found += [Span(rest, -1e9, first, -1e9, first), Span(rest, last, 1e9, last, 1e9)]
    low, high = np.array([s.low for s in found]), np.array([s.high for s in found])
    alpha = np.array([REST if s.low < -1e8 or s.high > 1e8 else s.target.dominance.alpha for s in found])
    before = np.array([s.target.dominance.before for s in found])
    after = np.array([s.target.dominance.after for s in found])
    visemes = [v for v in VISEMES if any(s.target.viseme == v and s.target.weight > 0 for s in found)]
    targets = np.zeros((len(found), len(visemes)))  # span × viseme: its target weight
    for k, s in enumerate(found):
        if s.target.viseme in visemes and s.target.weight > 0:
            targets[k, visemes.index(s.target.viseme)] = s.target.weight
    out = np.zeros((len(times), len(visemes)))
    step = int(BLOCK * RATE)
    for a in range(0, len(times), step):  # a block of times against the targets that reach it
        t = times[a : a + step][None, :]
        near = np.flatnonzero((high >= t[0, 0] - REACH) & (low <= t[0, -1] + REACH))
        lo, hi = low[near, None], high[near, None]
        distance = np.where(t < lo, lo - t, np.where(t > hi, t - hi, 0.0))
        theta = np.where(t < lo, before[near, None], after[near, None])
        strength = alpha[near, None] * np.exp(-theta * distance)  # (spans, times)
        out[a : a + step] = (strength / (strength.sum(axis=0) + 1e-12)).T @ targets[near]
    return _curves(times, {v: out[:, i] for i, v in enumerate(visemes)}, articulation)


def ramps(plan: SpeechPlan, language: str | None = None, articulation: float = 1.0) -> VisemeCurves:
    """Each target a trapezoid over its phone, ramping over a third of it on each side (at least
    40 ms) into its neighbours; where they overlap the strongest wins."""
    table = phone_set(plan.phone_set)
    times, weights = _grid(plan), dict[str, np.ndarray]()
    for s in spans(plan, table, language):
        if not s.target.viseme or s.target.pause:
            continue
        ramp = max((s.end - s.start) / 3.0, 0.04)
        lo, hi = np.searchsorted(times, [s.start - ramp, s.end + ramp])  # where it is above 0: linear time
        t = times[lo:hi]
        rise = np.clip((t - (s.start - ramp)) / (2 * ramp), 0.0, 1.0)
        fall = np.clip(((s.end + ramp) - t) / (2 * ramp), 0.0, 1.0)
        curve = weights.setdefault(s.target.viseme, np.zeros(len(times)))
        curve[lo:hi] = np.maximum(curve[lo:hi], s.target.weight * np.minimum(rise, fall))
    return _curves(times, weights, articulation)


@attrs.frozen
class Model:
    """A coarticulation model as the kernel registers it (``register_lipsync_models``)."""

    name: str
    function: object  # (plan, language, articulation) -> VisemeCurves

    def curves(self, plan: SpeechPlan, language: str | None = None, articulation: float = 1.0) -> VisemeCurves:
        return self.function(plan, language, articulation)  # type: ignore[operator]

    def unknown(self, plan: SpeechPlan, language: str | None = None) -> tuple[int, ...]:
        """The indices of ``plan``'s phonemes (pauses aside) its phone set has no viseme for."""
        table = phone_set(plan.phone_set)
        return tuple(
            i for i, p in enumerate(plan.phonemes) if p.symbol != PAUSE and table.lookup(p.symbol, language) is None
        )


MODELS = (Model("dominance", dominance), Model("ramps", ramps), Model("amplitude", amplitude))
