"""A voice for EMBR: espeak-ng as a speech planner (``register_speech_planners``).

GPL-3.0-or-later, like libespeak-ng, which it loads (from the ``espeakng-loader`` wheel, else the
system's); nothing else of EMBR imports this package, so leaving it out leaves the rest as it is.
Importing the package is light (the voice process imports it too): the planner loads on first use.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import pluggy

if TYPE_CHECKING:
    from .planner import EspeakPlanner

__all__ = ["EspeakPlanner"]

hookimpl = pluggy.HookimplMarker("embr")  # the kernel's marker, without importing the kernel


@hookimpl
def register_speech_planners(register):
    from .planner import EspeakPlanner

    register(EspeakPlanner())


def __getattr__(name: str):
    if name == "EspeakPlanner":
        from .planner import EspeakPlanner

        return EspeakPlanner
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
