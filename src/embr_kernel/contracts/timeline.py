"""A sequence's key poses on the engine's clock, by the original's timing model: what the nucleus
transformation (:mod:`.expressivity`) changes and the factory turns into segments."""

from __future__ import annotations

import attrs

from embr_kernel.core import description as d

MINIMUM_SPAN = 0.04  # seconds: what the original gives a key pose that would take no time


@attrs.define(eq=False)
class TimedKey:
    """One element of a sequence on the engine's clock: its motion begins at ``begin``, lasts
    ``duration`` and its values hold for ``hold`` seconds; ``gap`` is how far its motion begins after
    the previous key pose's hold ends (0 but for the original's clamping). ``tcb`` is the spline's
    tension, continuity and bias at it (None: the sequence's). ``added`` names keys the
    transformation made (``preparation``, ``settle``), which report no feedback; ``original`` is a
    script key's (time point, hold, element) before any change."""

    element: d.KeyPose | d.Animation
    begin: float
    duration: float
    hold: float
    gap: float = 0.0
    tcb: tuple[float, float, float] | None = None
    added: str | None = None
    original: tuple | None = None

    @property
    def stop(self) -> float:
        return self.begin + self.duration

    @property
    def end(self) -> float:
        return self.stop + self.hold


def timeline(sequence: d.Sequence, now: float, offset: float) -> tuple[float, list[TimedKey]]:
    """The sequence's start and its elements' times by the original's timing model (factory.py)."""
    start = {"asap": now, "relative": now + sequence.start.value / 1000.0}.get(
        sequence.start.kind, offset + sequence.start.value / 1000.0
    )
    keys, last = [], start
    for element in sequence.elements:
        tp = element.time_point
        stop = (start if tp.relative else offset) + tp.value / 1000.0
        begin = last
        if stop == begin:
            stop += MINIMUM_SPAN
        elif begin > stop:
            begin = stop - MINIMUM_SPAN
        key = TimedKey(element, begin, stop - begin, element.hold / 1000.0, begin - last)
        key.original = (key.stop, key.hold, element)  # targets are read only if a nucleus changes it
        keys.append(key)
        if isinstance(element, d.KeyPose):
            last = stop + element.hold / 1000.0
    return start, keys
