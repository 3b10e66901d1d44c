"""Lip-sync for EMBR: phone-set tables and coarticulation models that turn any planner's phonemes
into viseme curves (``register_lipsync_models``: ``dominance``, the default, and ``ramps``), and a
recording without them into a jaw (``amplitude``)."""

from __future__ import annotations

import embr_kernel as embr

from .amplitude import amplitude
from .model import MODELS, Model, dominance, ramps
from .tables import VISEMES, LipsyncWarning, PhoneSet, phone_set

__all__ = ["MODELS", "VISEMES", "LipsyncWarning", "Model", "PhoneSet", "amplitude", "dominance", "phone_set", "ramps"]


@embr.hookimpl
def register_lipsync_models(register):
    for model in MODELS:
        register(model)
