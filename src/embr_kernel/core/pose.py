"""Poses as structure-of-arrays: what the blender produces and renderers draw.

A :class:`Pose` is five arrays, one per :class:`Channel`, indexed by the names
of a shared :class:`PoseLayout`. Rotations are local joint quaternions
(x, y, z, w; see :mod:`embr_kernel.core.conventions`), translations local offsets
in metres; morph weights, shader values and autonomous parameters are scalars
keyed by the character's logical names.
"""

from __future__ import annotations

import enum
from collections.abc import Iterable, Mapping

import attrs
import numpy as np

from embr_kernel.core.conventions import IDENTITY_QUATERNION
from embr_kernel.core.errors import UnknownNameError


class Channel(enum.Enum):
    """One array of a pose; a blend policy combines contributions per channel."""

    ROTATION = "rotation"
    TRANSLATION = "translation"
    MORPH = "morph"
    SHADER = "shader"
    AUTONOMOUS = "autonomous"

    @property
    def width(self) -> int:
        """Components per entry: 4 for quaternions, 3 for translations, else 1."""
        return _WIDTH[self.value]

    def check_values(self, indices, values, what: str) -> None:
        """Raise ValueError unless ``values`` fit ``indices`` entries of this channel."""
        expected = (len(indices),) + ((self.width,) if self.width > 1 else ())
        if values.shape != expected:
            raise ValueError(f"{self.value} {what} has values of shape {values.shape}, expected {expected}")

    @property
    def names_field(self) -> str:
        """The :class:`PoseLayout` field that names this channel's entries."""
        return _NAMES_FIELD[self]


_WIDTH = {"rotation": 4, "translation": 3, "morph": 1, "shader": 1, "autonomous": 1}

_NAMES_FIELD = {
    Channel.ROTATION: "joint_names",
    Channel.TRANSLATION: "joint_names",
    Channel.MORPH: "morph_names",
    Channel.SHADER: "shader_names",
    Channel.AUTONOMOUS: "autonomous_names",
}

_ENTRY_KIND = {
    "joint_names": "joint",
    "morph_names": "morph",
    "shader_names": "shader parameter",
    "autonomous_names": "autonomous parameter",
}


def _names(values: Iterable[str]) -> tuple[str, ...]:
    names = tuple(values)
    if len(set(names)) != len(names):
        duplicated = sorted({n for n in names if names.count(n) > 1})
        raise ValueError(f"duplicate names in pose layout: {', '.join(duplicated)}")
    return names


@attrs.frozen
class PoseLayout:
    """The names behind a pose's arrays; shared by every pose of a character."""

    joint_names: tuple[str, ...] = attrs.field(converter=_names)
    morph_names: tuple[str, ...] = attrs.field(default=(), converter=_names)
    shader_names: tuple[str, ...] = attrs.field(default=(), converter=_names)
    autonomous_names: tuple[str, ...] = attrs.field(default=(), converter=_names)
    _index: dict[str, dict[str, int]] = attrs.field(init=False, repr=False, eq=False)

    def __attrs_post_init__(self) -> None:
        index = {f: {n: i for i, n in enumerate(getattr(self, f))} for f in _ENTRY_KIND}
        object.__setattr__(self, "_index", index)

    def size(self, channel: Channel) -> int:
        return len(getattr(self, channel.names_field))

    def indices(self, channel: Channel, names: Iterable[str]) -> np.ndarray:
        """Indices of ``names`` in ``channel``; an unknown name raises
        :class:`~embr_kernel.core.errors.UnknownNameError` with the closest one."""
        field = channel.names_field
        index = self._index[field]
        try:
            return np.array([index[n] for n in names], dtype=np.intp)
        except KeyError as missing:
            raise UnknownNameError(_ENTRY_KIND[field], missing.args[0], index) from None


@attrs.define(eq=False)
class Pose:
    """A character's full pose at one instant (arrays are owned, not shared)."""

    layout: PoseLayout
    rotation: np.ndarray  # (J, 4) local quaternions x, y, z, w
    translation: np.ndarray  # (J, 3) local offsets, metres
    morph: np.ndarray  # (M,)
    shader: np.ndarray  # (S,)
    autonomous: np.ndarray  # (A,)

    def __attrs_post_init__(self) -> None:
        for channel in Channel:
            array = self[channel]
            expected = (self.layout.size(channel),) + ((channel.width,) if channel.width > 1 else ())
            if array.shape != expected:
                raise ValueError(f"pose {channel.value} has shape {array.shape}, expected {expected}")

    @classmethod
    def rest(
        cls,
        layout: PoseLayout,
        translation: np.ndarray | None = None,
        values: Mapping[Channel, Mapping[str, float]] | None = None,
    ) -> Pose:
        """Identity rotations, the given (or zero) translations, zero scalars,
        then any named scalar ``values`` (e.g. parameter defaults)."""
        joints = len(layout.joint_names)
        pose = cls(
            layout,
            np.tile(IDENTITY_QUATERNION, (joints, 1)),
            np.zeros((joints, 3)) if translation is None else np.array(translation, dtype=float),
            np.zeros(len(layout.morph_names)),
            np.zeros(len(layout.shader_names)),
            np.zeros(len(layout.autonomous_names)),
        )
        for channel, named in (values or {}).items():
            pose[channel][layout.indices(channel, named)] = list(named.values())
        return pose

    def __getitem__(self, channel: Channel) -> np.ndarray:
        return getattr(self, channel.value)

    def __setitem__(self, channel: Channel, array: np.ndarray) -> None:
        setattr(self, channel.value, array)

    def copy(self) -> Pose:
        """An independent copy (its shapes are already known to be right: not checked again)."""
        pose = object.__new__(Pose)
        pose.layout = self.layout
        pose.rotation, pose.translation = self.rotation.copy(), self.translation.copy()
        pose.morph, pose.shader, pose.autonomous = self.morph.copy(), self.shader.copy(), self.autonomous.copy()
        return pose

    def named(self, channel: Channel) -> dict[str, float]:
        """A scalar channel as ``{name: value}`` (for display and JSON)."""
        names = getattr(self.layout, channel.names_field)
        return dict(zip(names, self[channel].tolist(), strict=True))
