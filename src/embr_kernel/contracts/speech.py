"""Speech planning: text in, timing (and sound) out, before anything is scheduled.

A speech plugin registers a :class:`SpeechPlanner` (hook ``register_speech_planners``):
``plan(SpeechRequest) -> SpeechPlan``, deterministic and cacheable by request, asked for every
speech before its timing is solved, and ``voices()``. The request and plan are the vocabulary's
(:mod:`embr_kernel.core.speech`, re-exported here).

Without a planner, :func:`estimate` (:mod:`embr_kernel.core.speech_estimate`) gives a plan from
the text alone: words timed by their letter count, pauses at punctuation, coarse visemes from the
letters, no phonemes, no audio.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, runtime_checkable

import attrs

from embr_kernel.core.errors import EmbrError
from embr_kernel.core.speech import (
    FACTOR_RANGE,
    PAUSE,
    RATE_RANGE,
    Phoneme,
    SpeechPlan,
    SpeechRequest,
    Viseme,
    VisemeCurves,
    Voice,
    Word,
)
from embr_kernel.core.speech_estimate import estimate

__all__ = ["FACTOR_RANGE", "PAUSE", "RATE_RANGE", "Phoneme", "SpeechError", "SpeechPlan", "SpeechPlanner"]
__all__ += ["SpeechRequest", "Viseme", "VisemeCurves", "Voice", "Word", "estimate", "LipsyncModel", "Voiced"]


class SpeechError(EmbrError):
    """A planner cannot say this request (an unknown voice, language or variant; the message names
    the closest ones). Front-ends report it at the speech's location; nothing is scheduled."""


@runtime_checkable
class SpeechPlanner(Protocol):
    name: str

    def plan(self, request: SpeechRequest) -> SpeechPlan: ...

    def voices(self) -> tuple[Voice, ...]: ...


@runtime_checkable
class LipsyncModel(Protocol):
    name: str

    def curves(self, plan: SpeechPlan, language: str | None = None, articulation: float = 1.0) -> VisemeCurves: ...


@attrs.frozen
class Voiced:
    """A planner whose plans with phonemes (and no curves yet) get viseme curves from ``model``;
    hashable, so plans stay cached by (planner, request)."""

    planner: Callable[[SpeechRequest], SpeechPlan]
    model: LipsyncModel | None = None

    def __call__(self, request: SpeechRequest) -> SpeechPlan:
        plan = self.planner(request)
        if self.model is None or plan.curves is not None or not plan.phonemes:
            return plan
        return attrs.evolve(plan, curves=self.model.curves(plan, request.language))
