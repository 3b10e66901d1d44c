"""Behaviours the character configuration defines (``<autonomousBehavior>``), run like any plugin's.

One run of such a behaviour moves a cursor c from 0 to 1 and plays its actuators at c:

* ``actuatorMorphAnimation value="α"``: each morph's ``morphKey``s (relativeKey = c, value),
  linearly interpolated and held past the first and last key, times the parameter α;
* ``actuatorSkelAnimation animation jointGroup value="α"``: the clip (a BVH clip or a compound of
  the paper's ``parallel``/``sequential``/``reverse``) at c × its duration, on the group's joints,
  as offsets from the clip's first frame, scaled by α (the original always read the clip as
  frame-to-frame deltas, then overwrote the joints with them: its skeletal breathing was broken).

What starts a run is the behaviour's ``type`` (the paper's three triggers):

``periodic``
    always running; c advances at ``frequency`` (a parameter, Hz) and wraps. The phase is integrated
    frame by frame, so a frequency change keeps it continuous (the original's jumped).
``random``
    a run of 200 ms (c at 5 per second), then a gap uniform in [0, ``frequency``] ms (the parameter),
    as the original's blinking.
``event``
    a run each time the event named by ``frequency`` fires (``Engine.trigger``, a key pose's
    ``FEEDBACK_ID``, or a feedback kind such as ``sequence-end``), lasting ``embr:duration`` ms
    (default: the longest clip, else one second); a new event restarts it.

Morph layers yield to scripts that drive the same morphs; skeletal layers add to scripted motion.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import attrs
import numpy as np

from embr_kernel.contracts.behaviour import BehaviourFrame, Layer
from embr_kernel.core import quaternion
from embr_kernel.core.animation import Clip
from embr_kernel.core.character import BehaviourDefinition, Character, SkeletalAnimation
from embr_kernel.core.errors import EmbrError
from embr_kernel.core.pose import Channel

RANDOM_RUN = 0.2  # seconds: the original's 5 cycles per second


@attrs.define(eq=False)
class _MorphPart:
    weight: str  # the parameter scaling it
    indices: np.ndarray  # (M,) morph entries
    times: list[np.ndarray]  # per morph: key cursors
    values: list[np.ndarray]  # per morph: key values

    def layer(self, cursor: float, parameters: Mapping[str, float]) -> Layer:
        alpha = parameters.get(self.weight, 1.0)
        values = np.array([np.interp(cursor, t, v) for t, v in zip(self.times, self.values, strict=True)]) * alpha
        return Layer(Channel.MORPH, self.indices, values, yields=True)


@attrs.define(eq=False)
class _SkeletalPart:
    weight: str
    clip: Clip
    joints: np.ndarray  # skeleton indices driven
    columns: np.ndarray  # their columns in the clip
    first: np.ndarray  # (K, 4) the clip's first frame on those joints, inverted

    def layer(self, cursor: float, parameters: Mapping[str, float]) -> Layer:
        rotation, _, _ = self.clip.sample(cursor * self.clip.duration)
        offset = quaternion.multiply(self.first, rotation[self.columns])
        return Layer(Channel.ROTATION, self.joints, offset, weight=max(parameters.get(self.weight, 1.0), 0.0))


class ConfiguredBehaviour:
    """A running ``<autonomousBehavior>`` of one character."""

    def __init__(self, definition: BehaviourDefinition, character: Character, rng: np.random.Generator):
        self.definition, self.rng = definition, rng
        self.notes: list[str] = []  # what could not be played (reported once as warnings)
        self.parts: list[_MorphPart | _SkeletalPart] = []
        for morphs in definition.morph_animations:
            by_morph: dict[str, list[tuple[float, float]]] = {}
            for morph, at, value in morphs.keys:
                by_morph.setdefault(morph, []).append((at, value))
            known = [m for m in by_morph if m in character.layout.morph_names]
            self.notes += [
                f"behaviour '{definition.name}': the character has no morph '{m}'" for m in by_morph if m not in known
            ]
            if known:
                keys = [sorted(by_morph[m]) for m in known]
                self.parts.append(
                    _MorphPart(
                        morphs.weight,
                        character.layout.indices(Channel.MORPH, known),
                        [np.array([k[0] for k in ks]) for ks in keys],
                        [np.array([k[1] for k in ks]) for ks in keys],
                    )
                )
        durations: list[float] = []
        for skeletal in definition.skeletal_animations:
            part = self._skeletal(skeletal, character)
            if part is not None:
                self.parts.append(part)
                durations.append(part.clip.duration)
        self.duration = definition.duration or max(durations, default=1.0) or 1.0
        self.phase = 0.0
        self.run_start: float | None = None  # random and event: when the current run began
        self.next_start: float | None = None  # random: when the next run begins

    def _skeletal(self, animation: SkeletalAnimation, character: Character) -> _SkeletalPart | None:
        name = self.definition.name
        if animation.clip not in character.clips:
            self.notes.append(f"behaviour '{name}': no clip '{animation.clip}' (its skeletal part is left out)")
            return None
        try:
            clip = character.clips[animation.clip]
            group = set(character.group(animation.group).joints)
        except (EmbrError, OSError, KeyError) as error:
            self.notes.append(f"behaviour '{name}': {error} (its skeletal part is left out)")
            return None
        if clip.rotation is None or clip.duration <= 0.0:
            self.notes.append(f"behaviour '{name}': clip '{animation.clip}' has no joint motion")
            return None
        joints: list[int] = []
        columns: list[int] = []
        for column, joint_name in enumerate(clip.joint_names):
            joint = character.skeleton._index.get(joint_name)
            if joint is not None and joint in group:
                joints.append(joint)
                columns.append(column)
        if not joints:
            self.notes.append(
                f"behaviour '{name}': clip '{animation.clip}' moves no joint of group '{animation.group}'"
            )
            return None
        first = quaternion.conjugate(clip.rotation[0][columns])
        return _SkeletalPart(animation.weight, clip, np.array(joints), np.array(columns), first)

    def update(self, frame: BehaviourFrame) -> Sequence[Layer]:
        cursor = self._cursor(frame)
        if cursor is None:
            return ()
        return [part.layer(cursor, frame.parameters) for part in self.parts]

    def _cursor(self, frame: BehaviourFrame) -> float | None:
        definition, t = self.definition, frame.time
        if definition.trigger == "periodic":
            self.phase = (self.phase + frame.dt * max(frame.parameters.get(definition.frequency, 0.0), 0.0)) % 1.0
            return self.phase
        if definition.trigger == "event":
            if definition.frequency in frame.events:
                self.run_start = t - frame.dt  # the event came after the previous frame
            if self.run_start is None or t - self.run_start > self.duration:
                self.run_start = None
                return None
            return (t - self.run_start) / self.duration
        gap = max(frame.parameters.get(definition.frequency, 0.0), 0.0) / 1000.0
        if self.next_start is None:
            self.next_start = t + self.rng.uniform(0.0, gap)
        while t >= self.next_start + RANDOM_RUN:
            self.next_start += RANDOM_RUN + self.rng.uniform(0.0, gap)
        if t < self.next_start:
            return None
        return (t - self.next_start) / RANDOM_RUN


def configured_behaviours(
    character: Character, rng_for: Callable[[str], np.random.Generator]
) -> dict[str, ConfiguredBehaviour]:
    """The character's own behaviours by name; ``rng_for(name)`` gives each its generator."""
    return {b.name: ConfiguredBehaviour(b, character, rng_for(b.name)) for b in character.behaviours}
