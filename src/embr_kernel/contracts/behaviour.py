"""Autonomous behaviours: breathing, blinking, saccades, idle motion … that run by themselves.

A behaviour plugin registers a :class:`BehaviourType`: a name, the parameters it declares
(scripts ramp them with ``AUTONOMOUS_BEHAVIOR`` / ``BEHAVIOR_KEY``; these declarations are what
such names are checked against), optional ``options`` (its ``[behaviours.<name>]`` table in
embr.toml) and ``create``, which gives a running :class:`Behaviour` for one character with its own
seeded random generator.

Each frame the scheduler hands every running behaviour a :class:`BehaviourFrame` (time, parameter
values, the scripted pose, named events) and lays the :class:`Layer` objects it returns **on
top**: rotations are post-multiplied onto the joints' local rotations, translations and scalars
added. So breathing goes on under a gesture, and saccades combine with a look-at. A layer that
``yields`` gives way to scripted motion on its entries (scaled by one minus the weight a script
drives them with): a script driving the eyelids wins over blinking while it runs, and blinking
resumes after. Every layer is scaled by the character's ``idleIntensity`` (0 gives a perfectly
still character) and by the behaviour's enable weight (it fades over :data:`ENABLE_FADE` seconds
when switched on or off).

Behaviours run in one of two **stages**, named by the running behaviour's ``stage`` attribute:

``"body"`` (the default)
    before inverse kinematics: the IK solves see the body as breathing and sway move it, so a hand
    on its target or a look-at stays there;
``"gaze"``
    last, on the finished pose (look-ats solved, the body layered): for the eyes, which must see
    what a look-at or the head does (saccades, the vestibulo-ocular reflex).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, Protocol, runtime_checkable

import attrs
import numpy as np

from embr_kernel.contracts.blending import entries_problem
from embr_kernel.core import kernels, quaternion
from embr_kernel.core.conventions import FORWARD
from embr_kernel.core.errors import UnknownNameError
from embr_kernel.core.pose import Channel, Pose, PoseLayout

#: Seconds a behaviour takes to fade in or out when it is enabled or disabled at run time.
ENABLE_FADE = 0.3


@attrs.frozen
class Parameter:
    """A behaviour parameter a script may set, with its default and range."""

    name: str
    default: float
    minimum: float = -math.inf
    maximum: float = math.inf
    unit: str = ""
    description: str = ""

    def __attrs_post_init__(self) -> None:
        if not self.minimum <= self.default <= self.maximum:
            raise ValueError(
                f"parameter {self.name}: default {self.default} is outside [{self.minimum}, {self.maximum}]"
            )

    def clamp(self, value: float) -> float:
        return min(max(value, self.minimum), self.maximum)


#: The kernel's own parameter, which scales every behaviour of a character ("stillness" at 0).
IDLE_INTENSITY = Parameter(
    "idleIntensity", 1.0, 0.0, 1.0, description="scales every autonomous behaviour; 0 is a perfectly still character"
)


def _indices(value) -> np.ndarray:
    return np.asarray(value, dtype=np.intp).reshape(-1)


@attrs.frozen(eq=False)
class Layer:
    """What a behaviour adds to entries ``indices`` of ``channel``: local rotation offsets (K, 4)
    post-multiplied onto the joints' rotations, translations (K, 3) or scalars (K,) added.
    ``weight`` in [0, 1] scales it (rotations from the identity); a layer that ``yields`` is also
    scaled by one minus the weight with which scripted motion drives its entries."""

    channel: Channel
    indices: np.ndarray = attrs.field(converter=_indices)
    values: np.ndarray = attrs.field(converter=lambda v: np.asarray(v, dtype=float))
    weight: float = 1.0
    yields: bool = False

    def __attrs_post_init__(self) -> None:
        self.channel.check_values(self.indices, self.values, "layer")


@attrs.define(eq=False)
class BehaviourFrame:
    """What a behaviour sees of one frame of its character."""

    time: float  # engine seconds, never decreasing
    dt: float  # since the previous frame (0 on the first)
    parameters: Mapping[str, float]  # every autonomous parameter's value now (scripts ramp them)
    pose: Pose  # the scripted pose of this frame, before any behaviour's layer
    previous: Pose  # the scripted pose of the previous frame (the same on the first)
    character: Any  # embr_kernel.core.character.Character
    events: tuple[str, ...] = ()  # named events since the previous frame (engine.trigger, feedback)
    driven: Mapping[Channel, np.ndarray] = attrs.field(factory=dict)  # scripted weight per entry
    _world: tuple[np.ndarray, np.ndarray] | None = None

    def world(self) -> tuple[np.ndarray, np.ndarray]:
        """Agent-space joint positions (J, 3) and rotations (J, 4) of :attr:`pose`, computed once
        per frame however many behaviours ask."""
        if self._world is None:
            self._world = self.character.skeleton.world(self.pose.rotation, self.pose.translation)
        return self._world

    def driven_weight(self, channel: Channel, indices) -> np.ndarray:
        """How strongly scripted motion drives these entries this frame (0: not at all, 1: fully)."""
        weights = self.driven.get(channel)
        return np.zeros(len(_indices(indices))) if weights is None else weights[_indices(indices)]


def layers_problem(made: object, layout: PoseLayout) -> str | None:
    """What is wrong with what a behaviour's ``update`` returned, or None: it must be a sequence
    of :class:`Layer` within ``layout``, with weights in
    [0, 1] and values fit for a pose (:func:`~embr_kernel.contracts.blending.entries_problem`)."""
    if not isinstance(made, (list, tuple)) and (not isinstance(made, Sequence) or isinstance(made, (str, bytes))):
        return f"update returned {_shown(made)}, not a sequence of Layer"
    for k, layer in enumerate(made):
        if not isinstance(layer, Layer):
            return f"update returned {_shown(layer)} as item {k}, not a Layer"
        if not (isinstance(layer.weight, _NUMBERS) and 0.0 <= layer.weight <= 1.0):
            return f"layer {k} has weight {layer.weight!r}, outside [0, 1]"
        problem = entries_problem(layer.channel, layer.indices, layer.values, layout.size(layer.channel))
        if problem:
            return f"layer {k} has {problem}"
    return None


_NUMBERS = (int, float, np.integer, np.floating)  # concrete types: numbers.Real's check is slow per frame


def _shown(value: object) -> str:
    return f"{type(value).__name__} {value!r:.60}"


@runtime_checkable
class Behaviour(Protocol):
    """One behaviour running on one character (optionally with ``stage = "gaze"``)."""

    def update(self, frame: BehaviourFrame) -> Sequence[Layer]:
        """What the behaviour adds to this frame. Raising, or returning anything else
        (:func:`layers_problem`), stops the behaviour on that character for the run, reported."""
        ...


@runtime_checkable
class BehaviourType(Protocol):
    name: str
    parameters: Sequence[Parameter]
    # optional: options (Mapping: the [behaviours.<name>] defaults)

    def create(self, character, rng: np.random.Generator, options: Mapping[str, Any]) -> Behaviour:
        """A running behaviour for ``character`` (:class:`~embr_kernel.core.character.Character`), with
        its ``[behaviours.<name>]`` options; raise :class:`~embr_kernel.core.errors.UnknownNameError`
        if the character lacks what it moves (the behaviour is then left out for that character)."""
        ...


#: The stages a running behaviour may declare (``stage``; ``"body"`` when it declares none).
STAGES = ("body", "gaze")


def stage_of(behaviour: Behaviour) -> str:
    """The stage ``behaviour`` runs in: its ``stage`` attribute, optional by the contract."""
    return getattr(behaviour, "stage", "body")


def parameter_defaults(behaviour: BehaviourType) -> dict[str, float]:
    return {p.name: p.default for p in behaviour.parameters}


def world_offsets(world_rotation: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """Local rotation offsets (K, 4) that turn joints whose world rotations are ``world_rotation``
    (K, 4) by the agent-space rotations ``offset`` (K, 4) or (4,): for a layer whose motion is
    easiest said in the character's space (a chest lifting, eyes moving up)."""
    inverse = quaternion.conjugate(world_rotation)
    return quaternion.normalize(quaternion.multiply(quaternion.multiply(inverse, offset), world_rotation))


def rest_axes(character, joints, axis) -> np.ndarray:
    """The agent-space ``axis`` (3,) in the local frame of each joint (K, 3) at the rest pose: a
    rotation about it, post-multiplied, turns the joint about that axis of the standing body."""
    rest = character.rest_pose()
    _, world = character.skeleton.world(rest.rotation, rest.translation)
    inverse = quaternion.conjugate(world[np.asarray(joints, dtype=int)])
    return quaternion.rotate(inverse, np.broadcast_to(np.asarray(axis, dtype=float), (len(inverse), 3)))


def eyes(character, groups=("leye", "reye")) -> tuple[np.ndarray, np.ndarray]:
    """The eye joints (the first joint of each eye group the character has) and each one's local
    gaze axis (K, 3): what it looks along, taken as agent forward at the rest pose."""
    present = [g for g in groups if g in character.groups]
    if not present:
        raise UnknownNameError("body group", groups[0], character.groups, " (no eye groups)")
    joints = np.array([character.group(g).joints[0] for g in present])
    return joints, rest_axes(character, joints, FORWARD)


def axis_angle(axis, angle) -> np.ndarray:
    """Quaternions (…, 4) for rotations by ``angle`` radians (…) about unit ``axis`` (…, 3)."""
    angle = np.asarray(angle, dtype=float)[..., None]
    return np.concatenate([np.asarray(axis, dtype=float) * np.sin(angle / 2), np.cos(angle / 2)], axis=-1)


def apply_layers(
    pose: Pose,
    layers: Sequence[tuple[Layer, float]],
    driven: Mapping[Channel, np.ndarray],
    ranges: Mapping[Channel, tuple[np.ndarray, np.ndarray]],
    solved: Mapping[Channel, np.ndarray] | None = None,
) -> Pose:
    """``pose`` with each ``(layer, scale)`` laid on top (the scale: idle intensity × enable weight);
    scalar channels are kept within ``ranges`` (the character's morph and shader ranges). Entries
    in ``solved`` (weights of IK solutions that already saw the layers) take them only in part."""
    result = pose.copy()
    turns: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    for layer, scale in layers:
        weight = np.full(len(layer.indices), scale * layer.weight)
        if layer.yields and layer.channel in driven:
            weight *= 1.0 - driven[layer.channel][layer.indices]
        if solved and layer.channel in solved:
            weight *= 1.0 - solved[layer.channel][layer.indices]
        if layer.channel is Channel.ROTATION:
            turns.append((layer.indices, layer.values, weight))
        elif layer.channel is Channel.TRANSLATION:
            result.translation[layer.indices] += layer.values * weight[:, None]
        else:
            result[layer.channel][layer.indices] += layer.values * weight
    if turns:
        indices, values, weights = (np.concatenate(parts) for parts in zip(*turns, strict=True))
        kernels.post_multiply(result.rotation, indices, values, weights)
    for channel, (low, high) in ranges.items():
        np.clip(result[channel], low, high, out=result[channel])
    return result
