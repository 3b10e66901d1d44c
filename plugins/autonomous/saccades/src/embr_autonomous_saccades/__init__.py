"""Saccades: small rapid eye movements between fixations, after published gaze statistics.

The model (``docs/behaviours.md`` states it with its sources):

* **Alternation.** The eyes alternate between the primary gaze (where the script, or the rest
  pose, points them) and a gaze-away fixation; each away saccade has amplitude A, and the one
  back covers the same A.
* **Amplitude** (Lee, Badler & Badler, "Eyes Alive", SIGGRAPH 2002, fitted to recorded
  conversation): A = −6.9 · ln(P / 15.7) degrees with P uniform in (0, 15], times
  ``saccadeAmplitude``; A is drawn again while above :data:`MAX_AMPLITUDE` (15°: larger gaze
  shifts recruit the head, which is the scripts' business).
* **Direction**: one of eight, every 45°, with the weights :data:`DIRECTIONS` (horizontal
  saccades the most common, as Lee et al. observe).
* **Duration** (the main sequence, Carpenter, *Movements of the Eyes*, 1988):
  D = 21 ms + 2.2 ms/° · A, along a minimum-jerk profile.
* **Fixation**: the time from one saccade's end to the next's start is gamma-distributed, shape
  :data:`INTERVAL_SHAPE`, with mean ``saccadeInterval`` ms (default 1000).

While a look-at (any script) is moving the eyes, no saccade starts: the next waits until they
have been still for one fixation. The offsets are turns about the head's own up and left axes,
added to the scripted eye rotations, so they combine with a look-at.
"""

from __future__ import annotations

from collections.abc import Mapping

import attrs
import numpy as np

import embr_kernel as embr
from embr_kernel import Channel, Parameter
from embr_kernel.contracts.behaviour import BehaviourFrame, Layer, axis_angle, eyes, rest_axes
from embr_kernel.core import quaternion
from embr_kernel.core.conventions import LEFT, UP

MAX_AMPLITUDE = 15.0  # degrees
INTERVAL_SHAPE = 4.0
#: (direction in degrees, counter-clockwise from the character's left as seen by it; weight)
DIRECTIONS = (
    (0.0, 0.25),
    (45.0, 0.05),
    (90.0, 0.15),
    (135.0, 0.05),
    (180.0, 0.25),
    (225.0, 0.05),
    (270.0, 0.15),
    (315.0, 0.05),
)
MOVING = np.radians(2.0)  # scripted eye speed (rad/s) above which a look-at is moving the eyes


def amplitude(rng: np.random.Generator, scale: float = 1.0) -> float:
    """One saccade amplitude in degrees (Lee et al.'s fit, truncated at MAX_AMPLITUDE)."""
    if scale <= 0.0:
        return 0.0
    while True:
        a = -6.9 * np.log(rng.uniform(np.nextafter(0.0, 1.0), 15.0) / 15.7) * scale
        if a <= MAX_AMPLITUDE:
            return float(a)


def duration(a: float) -> float:
    """Seconds a saccade of ``a`` degrees takes (main sequence)."""
    return 0.021 + 0.0022 * a


def minimum_jerk(x: float) -> float:
    x = min(max(x, 0.0), 1.0)
    return x * x * x * (10.0 + x * (-15.0 + 6.0 * x))


@attrs.define(eq=False)
class Saccade:
    """One saccade: from offset ``start`` to ``end`` (yaw, pitch degrees) from ``time``."""

    time: float
    start: np.ndarray
    end: np.ndarray
    length: float

    @property
    def amplitude(self) -> float:
        return float(np.linalg.norm(self.end - self.start))

    def at(self, t: float) -> np.ndarray:
        return self.start + (self.end - self.start) * minimum_jerk((t - self.time) / self.length)


@attrs.define(eq=False)
class Saccades:
    """Saccades on one character."""

    stage = "gaze"  # runs on the finished pose: it must see a look-at moving the eyes

    joints: np.ndarray  # the eyes
    up: np.ndarray  # (3,) the character's up in the head's frame, at rest
    left: np.ndarray  # (3,) its left
    rng: np.random.Generator
    offset: np.ndarray = attrs.field(factory=lambda: np.zeros(2))  # yaw (left +), pitch (up +), degrees
    current: Saccade | None = None
    next_time: float | None = None
    history: list[Saccade] = attrs.field(factory=list)  # every saccade made (for inspection and tests)
    keep: int = 10_000  # how many saccades the history keeps

    def update(self, frame: BehaviourFrame) -> list[Layer]:
        t, p = frame.time, frame.parameters
        if self.next_time is None:
            self.next_time = t + self._interval(p)
        if self.current is not None and t >= self.current.time + self.current.length:
            self.offset, self.current = self.current.end, None
            self.next_time = t + self._interval(p)
        if self.current is None:
            if self._eyes_moving(frame):
                self.next_time = max(self.next_time, t + self._interval(p))
            elif t >= self.next_time:
                self._start(t, p)
        offset = self.current.at(t) if self.current is not None else self.offset
        if not offset.any():
            return []
        yaw, pitch = np.radians(offset)
        turn = quaternion.multiply(axis_angle(self.up, yaw), axis_angle(self.left, -pitch))  # in the head's frame
        local = frame.pose.rotation[self.joints]  # the eyes' rotations in the head: turn them in its frame
        return [
            Layer(
                Channel.ROTATION,
                self.joints,
                quaternion.multiply(quaternion.multiply(quaternion.conjugate(local), turn), local),
            )
        ]

    def _start(self, t: float, p: Mapping[str, float]) -> None:
        if self.offset.any():  # back to the primary gaze
            end = np.zeros(2)
        else:
            a = amplitude(self.rng, p["saccadeAmplitude"])
            angles, weights = zip(*DIRECTIONS, strict=True)
            direction = np.radians(self.rng.choice(angles, p=np.array(weights)))
            end = a * np.array([np.cos(direction), np.sin(direction)])
        saccade = Saccade(t, self.offset.copy(), end, duration(float(np.linalg.norm(end - self.offset))))
        self.current = saccade
        self.history.append(saccade)
        del self.history[: -self.keep]

    def _interval(self, p: Mapping[str, float]) -> float:
        mean = max(p["saccadeInterval"], 1.0) / 1000.0
        return float(self.rng.gamma(INTERVAL_SHAPE, mean / INTERVAL_SHAPE))

    def _eyes_moving(self, frame: BehaviourFrame) -> bool:
        if frame.dt <= 0.0:
            return False
        now, before = frame.pose.rotation[self.joints], frame.previous.rotation[self.joints]
        dot = np.abs(np.sum(now * before, axis=-1)).clip(0.0, 1.0)
        return bool((2.0 * np.arccos(dot)).max() / frame.dt > MOVING)


@attrs.frozen
class SaccadeBehaviour:
    name: str = "saccades"
    parameters: tuple[Parameter, ...] = (
        Parameter("saccadeInterval", 1000.0, 50.0, 60_000.0, unit="ms", description="mean fixation time"),
        Parameter("saccadeAmplitude", 1.0, 0.0, 2.0, description="scales the amplitudes"),
    )
    options: Mapping[str, object] = attrs.field(factory=lambda: {"eyes": ["leye", "reye"]})

    def create(self, character, rng: np.random.Generator, options: Mapping) -> Saccades:
        joints, _ = eyes(character, tuple(options["eyes"]))
        head = int(character.skeleton.parents[joints[0]])
        up, left = rest_axes(character, [head, head], np.array([UP, LEFT]))
        return Saccades(joints, up, left, rng)


@embr.hookimpl
def register_behaviours(register):
    register(SaccadeBehaviour())
