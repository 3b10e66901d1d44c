"""Blinking: both eyelids close and reopen at random intervals.

As the original engine: a blink lasts 200 ms and the gap before the next is
uniform in [0, ``blinkProbability``] ms; ``blinkIntensity`` scales how far the
lids close. The lids close in 80 ms and reopen in 120 ms (opening is the
slower phase of a human blink), with smooth starts and stops. The lids' layer yields: a
script driving ``ModBlinkLeft``/``Right`` wins while it runs, and blinking resumes after.
"""

from __future__ import annotations

from collections.abc import Mapping

import attrs
import numpy as np

import embr_kernel as embr
from embr_kernel import Channel, Parameter
from embr_kernel.contracts.behaviour import BehaviourFrame, Layer

MORPHS = ("ModBlinkLeft", "ModBlinkRight")
CLOSING, OPENING = 0.08, 0.12  # seconds
DURATION = CLOSING + OPENING


def lid_closure(dt: float) -> float:
    """How closed the lids are ``dt`` seconds after a blink starts (0..1)."""
    if dt <= 0.0 or dt >= DURATION:
        return 0.0
    x = dt / CLOSING if dt < CLOSING else (DURATION - dt) / OPENING
    return x * x * (3.0 - 2.0 * x)  # smoothstep


@attrs.define
class Blink:
    """Blinking on one character."""

    indices: np.ndarray
    rng: np.random.Generator
    next_start: float | None = None
    last_time: float = -np.inf

    def update(self, frame: BehaviourFrame) -> list[Layer]:
        time, parameters = frame.time, frame.parameters
        if self.next_start is None or time < self.last_time:  # first frame, or the clock was reset
            self.next_start = time + self._gap(parameters)
        self.last_time = time
        while time >= self.next_start + DURATION:
            self.next_start += DURATION + self._gap(parameters)
        closure = lid_closure(time - self.next_start) * parameters["blinkIntensity"]
        if closure <= 0.0:
            return []
        return [Layer(Channel.MORPH, self.indices, np.full(len(self.indices), closure), yields=True)]

    def _gap(self, parameters: Mapping[str, float]) -> float:
        return self.rng.uniform(0.0, parameters["blinkProbability"] / 1000.0)


@attrs.frozen
class Blinking:
    name: str = "blinking"
    parameters: tuple[Parameter, ...] = (
        Parameter(
            "blinkProbability",
            4000.0,
            0.0,
            unit="ms",
            description="longest gap between blinks; gaps are uniform in [0, this]",
        ),
        Parameter("blinkIntensity", 1.0, 0.0, 1.0, description="how far the lids close"),
    )

    def create(self, character, rng: np.random.Generator, options: Mapping) -> Blink:
        return Blink(character.layout.indices(Channel.MORPH, MORPHS), rng)


@embr.hookimpl
def register_behaviours(register):
    register(Blinking())
