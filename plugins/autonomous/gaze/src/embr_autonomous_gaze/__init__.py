"""Gaze reflexes: the vestibulo-ocular reflex (VOR) and smooth pursuit.

The behaviour keeps a **fixation point** in agent space: where the eyes' lines of sight cross
(their vergence; :data:`DEFAULT_DISTANCE` ahead when they are parallel).

* While a script moves the eyes (a look-at shifting, following a moving target key by key, or
  returning), the script decides where they look: the fixation point follows the scripted gaze,
  and whatever offset the reflex held is let go of smoothly (time constant :data:`RELEASE`). That
  is **smooth pursuit**: the eyes follow the look-at's path frame by frame, without saccadic
  jumps (the saccades behaviour holds off while the eyes are moved).
* While the eyes are still in the head and the head moves (a nod, a turn, idle sway, breathing),
  the **VOR** counter-rotates them to keep the fixation point, scaled by ``vorGain``. Past the
  eyes' range (:data:`RANGE`) the fixation is given up (the eyes re-centre with the head, at
  saccadic speed: the reflex's quick phase).

The layer yields to a script that drives the eyes itself.
"""

from __future__ import annotations

from collections.abc import Mapping

import attrs
import numpy as np

import embr_kernel as embr
from embr_kernel import Channel, Parameter
from embr_kernel.contracts.behaviour import BehaviourFrame, Layer, eyes, world_offsets
from embr_kernel.core import quaternion

DEFAULT_DISTANCE = 1.5  # metres ahead when the eyes are parallel
NEAREST, FARTHEST = 0.1, 10.0  # vergence distances taken as a fixation
RANGE = np.radians(35.0)  # how far the reflex turns an eye from where the script points it
RELEASE = 0.15  # seconds: how fast a held offset is let go when the script moves the eyes
QUICK = np.radians(500.0)  # rad/s: how fast the eyes re-centre past the range
IDENTITY = np.tile([0.0, 0.0, 0.0, 1.0], (8, 1))
IDENTITY.flags.writeable = False
STILL = 1e-7  # the scripted eye rotations change less than this between frames: the eyes are still


def vergence(positions: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Where the lines of sight (two eyes' positions and unit directions) come closest, or
    :data:`DEFAULT_DISTANCE` ahead of their midpoint when they do not cross in front."""
    middle, ahead = positions.mean(axis=0), directions.mean(axis=0)
    ahead /= np.linalg.norm(ahead)
    if len(positions) == 2:
        (p, q), (u, v) = positions, directions
        w, b = p - q, float(u @ v)
        denominator = 1.0 - b * b
        if denominator > 1e-8:
            s, t = (b * (v @ w) - (u @ w)) / denominator, ((v @ w) - b * (u @ w)) / denominator
            if NEAREST < min(s, t) and max(s, t) < FARTHEST:
                return (p + s * u + q + t * v) / 2.0
    return middle + DEFAULT_DISTANCE * ahead


@attrs.define(eq=False)
class Reflexes:
    stage = "gaze"  # runs on the finished pose: sees look-ats and what the body layers do to the head
    joints: np.ndarray  # the eyes
    axes: np.ndarray  # (K, 3) their local gaze axes
    fixation: np.ndarray | None = None
    held: np.ndarray | None = None  # (K, 4) the local offsets laid last frame

    def update(self, frame: BehaviourFrame) -> list[Layer]:
        position, world = frame.world()
        p, w = position[self.joints], world[self.joints]
        gaze = quaternion.rotate(w, self.axes)
        held = self.held if self.held is not None else IDENTITY[: len(self.joints)]
        moved = np.abs(frame.pose.rotation[self.joints] - frame.previous.rotation[self.joints]).max() > STILL
        if self.fixation is None or moved:
            self.fixation = vergence(p, gaze)  # the script points the eyes: pursuit, or a new fixation
            keep = np.exp(-frame.dt / RELEASE) if frame.dt > 0 else 1.0
            offset = quaternion.slerp(IDENTITY[: len(held)], held, keep)
        else:
            wanted = self.fixation - p
            wanted /= np.linalg.norm(wanted, axis=-1, keepdims=True)
            turn = quaternion.between(gaze, wanted)  # agent space, per eye
            if 2.0 * np.arccos(min(np.abs(turn[:, 3]).min(), 1.0)) > RANGE:  # the quick phase: re-centre
                self.fixation = vergence(p, gaze)
                target = IDENTITY[: len(held)]
            else:
                gain = min(max(frame.parameters["vorGain"], 0.0), 1.0)
                if gain < 1.0:
                    turn = quaternion.slerp(IDENTITY[: len(turn)], turn, gain)
                target = world_offsets(w, turn)
            offset = _towards(held, target, QUICK * frame.dt)
        self.held = offset
        if np.abs(offset[:, 3]).min() > 1.0 - 1e-15:
            return []
        return [Layer(Channel.ROTATION, self.joints, offset, yields=True)]


def _towards(current: np.ndarray, target: np.ndarray, step: float) -> np.ndarray:
    """``current`` turned toward ``target`` by at most ``step`` radians (each row)."""
    angle = 2.0 * np.arccos(np.minimum(np.abs(np.sum(current * target, axis=-1)), 1.0))
    if angle.max() <= step:
        return target
    return quaternion.slerp(current, target, np.minimum(step / np.maximum(angle, 1e-12), 1.0))


@attrs.frozen
class GazeReflexes:
    name: str = "gaze"
    parameters: tuple[Parameter, ...] = (
        Parameter("vorGain", 1.0, 0.0, 1.0, description="how fully the eyes counter the head's motion"),
    )
    options: Mapping[str, object] = attrs.field(factory=lambda: {"eyes": ["leye", "reye"]})

    def create(self, character, rng: np.random.Generator, options: Mapping) -> Reflexes:
        joints, axes = eyes(character, tuple(options["eyes"]))
        return Reflexes(joints, axes)


@embr.hookimpl
def register_behaviours(register):
    register(GazeReflexes())
