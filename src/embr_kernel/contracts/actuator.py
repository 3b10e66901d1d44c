"""Actuators: what a segment drives, one channel of the pose each.

An actuator plugin registers an :class:`ActuatorType` for the constraint kinds
it realises (EMBRScript's ``MORPH_TARGET``, ``POSITION_CONSTRAINT``, …). The
motion factory gathers a segment's keys (for a body group over a sequence, or
one key pose's morph targets) into an :class:`ActuatorRequest` and asks the
type to ``create`` the actuators for it, one per pose channel driven; it puts
them in a :class:`~embr_kernel.contracts.segment.Segment`. Per frame the segment calls
``sample(u, pose)`` with its (time-warped) progress ``u`` in [0, 1].

A *kinematic* actuator (``kinematic = True``: IK constraints) is sampled after
every other contribution of the frame has been blended, on that pose, in
order of ``depth`` (the chain's distance from the root: a spine before the
arms on it), so its solution holds against what the rest of the body does.
It may also offer ``residual(u) -> float | None``: what its last solve left
unmet at the key reached at progress ``u`` (metres), which the engine reports
with that key's feedback, as the original's ``error value``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any, Protocol, runtime_checkable

import attrs
import numpy as np

from embr_kernel.core.description import AutonomousTarget, MorphTarget, ShaderTarget
from embr_kernel.core.pose import Channel, Pose, PoseLayout


@runtime_checkable
class Actuator(Protocol):
    """Drives entries ``indices`` of one ``channel`` of a character's pose."""

    channel: Channel
    indices: np.ndarray
    #: IK: sampled last, on the pose everything else made this frame (see the module's docs).
    kinematic: bool
    #: For kinematic actuators: solve order (smaller first).
    depth: int = 0

    def begin(self, pose: Pose) -> None:
        """Called once when the segment activates, with the pose current then."""
        ...

    def sample(self, u: float, pose: Pose) -> np.ndarray:
        """Values for ``indices`` at progress ``u`` (0 at the segment start, 1 at
        its target), given the pose underneath this frame (read only)."""
        ...


def actuator_problem(actuator: object) -> str | None:
    """What keeps ``actuator`` from being an :class:`Actuator` (the scheduler reads these attributes
    as declared, so a misspelled ``kinematic`` must not quietly make IK non-kinematic), or None."""
    if not isinstance(getattr(actuator, "channel", None), Channel):
        return f"its channel is {getattr(actuator, 'channel', 'missing')!r}, not an embr_kernel.Channel"
    indices = getattr(actuator, "indices", None)
    if not (isinstance(indices, np.ndarray) and indices.ndim == 1 and np.issubdtype(indices.dtype, np.integer)):
        return "its indices are not a one-dimensional integer array"
    if not isinstance(getattr(actuator, "kinematic", None), bool):
        return "it declares no kinematic = True or False"
    if isinstance(getattr(actuator, "depth", None), bool) or not isinstance(getattr(actuator, "depth", None), int):
        return "it declares no integer depth (0 for one that is not kinematic)"
    if not (callable(getattr(actuator, "begin", None)) and callable(getattr(actuator, "sample", None))):
        return "it has no begin(pose) and sample(u, pose)"
    return None


def _constraints(values: Iterable[Any]) -> tuple[Any, ...]:
    return tuple(values)


def _keys(values: Iterable[KeyTarget]) -> tuple[KeyTarget, ...]:
    return tuple(values)


@attrs.frozen
class KeyTarget:
    """One key of a segment: its ``constraints`` (the description's) are met at
    normalised time ``at`` and held until ``until`` (both in [0, 1]); ``warp``
    reshapes the normalised time of the motion into it (a time-warp profile,
    :class:`embr_kernel.engine.TimeWarp`, or None)."""

    at: float
    constraints: tuple[Any, ...] = attrs.field(converter=_constraints)  # typed: mypy cannot type converter=tuple
    until: float | None = None
    warp: Callable[[float], float] | None = None
    #: Tension, continuity, bias of the key-pose spline at this key (an expressive nucleus), or None.
    tcb: tuple[float, float, float] | None = None

    @property
    def held_until(self) -> float:
        return self.at if self.until is None else self.until


@attrs.frozen
class ActuatorRequest:
    """What the motion factory asks an :class:`ActuatorType` to realise."""

    character: Any  # embr_kernel.core.character.Character
    keys: tuple[KeyTarget, ...] = attrs.field(converter=_keys)
    body_group: str | None = None
    #: The sequence's INTERPOLATION (``linear``, ``slerp``, ``squad``) or None: the original's choice.
    interpolation: str | None = None
    #: Tension, continuity, bias of key-pose splines, each in [-1, 1].
    tcb: tuple[float, float, float] = (0.0, 0.0, 0.0)
    #: Extra inputs by name (e.g. ``clip``: the ANIMATION's clip name).
    details: Mapping[str, Any] = attrs.field(factory=dict)


@attrs.frozen
class ActuatorType:
    """A kind of actuator a plugin provides, registered by name."""

    name: str
    channel: Channel
    #: The description's constraint kinds this actuator realises.
    constraint_kinds: tuple[str, ...]
    #: ``create(request: ActuatorRequest) -> Sequence[Actuator]``. It raises
    #: :class:`~embr_kernel.core.errors.EmbrError` for what it cannot realise.
    create: Callable[[ActuatorRequest], Sequence[Actuator]]
    description: str = ""
    options: Mapping[str, Any] = attrs.field(factory=dict)
    priority: int = 0  # added to its segments' (lip-sync's −1: a script's own keys on a viseme win)


@attrs.define
class ScalarRamp:
    """A linear ramp of scalar entries from their values at activation to
    targets: the original's morph, shader and autonomous-parameter actuators."""

    channel: Channel
    indices: np.ndarray
    targets: np.ndarray
    warp: Callable[[float], float] | None = None
    _start: np.ndarray | None = attrs.field(default=None, init=False)

    @classmethod
    def towards(
        cls,
        channel: Channel,
        layout: PoseLayout,
        targets: Mapping[str, float],
        ranges: Mapping[str, tuple[float, float]] | None = None,
        default_range: tuple[float, float] = (-math.inf, math.inf),
        warp: Callable[[float], float] | None = None,
    ) -> ScalarRamp:
        """A ramp to named ``targets``, each clamped to its range (``-inf``/``inf`` ends: open).

        Unknown names raise :class:`~embr_kernel.core.errors.UnknownNameError`."""
        ranges = ranges or {}
        low, high = np.array([ranges.get(name, default_range) for name in targets], dtype=float).reshape(-1, 2).T
        values = np.clip(np.array(list(targets.values()), dtype=float), low, high)
        return cls(channel, layout.indices(channel, targets), values, warp)

    kinematic = False
    depth = 0

    @classmethod
    def for_request(
        cls,
        request: ActuatorRequest,
        channel: Channel,
        kind: type[MorphTarget | ShaderTarget | AutonomousTarget],
        name_field: str,
        ranges: Mapping[str, tuple[float, float]] | None = None,
        default_range: tuple[float, float] = (-math.inf, math.inf),
    ) -> ScalarRamp:
        """The ramp of a key pose's targets of constraint class ``kind`` (named by its field
        ``name_field``, valued by ``value``; later ones win), with the key's time warp."""
        targets = {
            getattr(c, name_field): float(c.value)
            for key in request.keys
            for c in key.constraints
            if isinstance(c, kind)
        }
        return cls.towards(channel, request.character.layout, targets, ranges, default_range, request.keys[-1].warp)

    def begin(self, pose: Pose) -> None:
        self._start = pose[self.channel][self.indices].copy()

    def sample(self, u: float, pose: Pose) -> np.ndarray:
        if self._start is None:
            raise RuntimeError("ScalarRamp.sample() before begin()")
        if self.warp is not None:
            u = float(self.warp(u))
        return self._start + (self.targets - self._start) * u
