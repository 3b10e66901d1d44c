"""Stored poses, clips and the paper's compound animations.

A :class:`Clip` is joint motion over time: local rotations of named joints at
sample times, optionally root translations and morph weights (the paper's
breathing is a morph clip). A :class:`StoredPose` is one such instant, the
target of ``POSE_TARGET``. :func:`parallel`, :func:`sequential` and
:func:`reverse` build compound animations (paper, Fig. 8).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import TypeVar

import attrs
import numpy as np
from numpy.typing import ArrayLike

from embr_kernel.core import quaternion
from embr_kernel.core.names import name_tuple

T = TypeVar("T")

# What a clip's omitted rotation or morph converts to, until __attrs_post_init__ sizes its zeros.
_UNSET = np.empty(0)


def _floats(value: ArrayLike) -> np.ndarray:
    return np.asarray(value, dtype=float)


def _floats_or_unset(value: ArrayLike | None) -> np.ndarray:
    return _UNSET if value is None else _floats(value)


@attrs.frozen(eq=False)
class StoredPose:
    name: str
    joint_names: tuple[str, ...] = attrs.field(converter=name_tuple)
    rotation: np.ndarray = attrs.field(converter=_floats)  # (K, 4) local
    source: str = ""


@attrs.frozen(eq=False)
class Clip:
    name: str
    times: np.ndarray = attrs.field(converter=_floats)  # (F,) seconds, from 0, increasing
    joint_names: tuple[str, ...] = attrs.field(default=(), converter=name_tuple)
    rotation: np.ndarray = attrs.field(default=None, converter=_floats_or_unset)  # (F, K, 4); None: no joints
    translation: np.ndarray | None = None  # (F, K, 3) or None
    morph_names: tuple[str, ...] = attrs.field(default=(), converter=name_tuple)
    morph: np.ndarray = attrs.field(default=None, converter=_floats_or_unset)  # (F, M); None: no morphs
    source: str = ""

    def __attrs_post_init__(self) -> None:
        frames = len(self.times)
        for field, width in (("rotation", (len(self.joint_names), 4)), ("morph", (len(self.morph_names),))):
            if getattr(self, field) is _UNSET:
                object.__setattr__(self, field, np.zeros((frames, *width)))
        if frames == 0 or np.any(np.diff(self.times) <= 0) or self.times[0] != 0:
            raise ValueError(f"clip {self.name}: times must start at 0 and increase")
        if self.rotation.shape != (frames, len(self.joint_names), 4):
            raise ValueError(f"clip {self.name}: rotation must be ({frames}, {len(self.joint_names)}, 4)")
        if self.morph.shape != (frames, len(self.morph_names)):
            raise ValueError(f"clip {self.name}: morph must be ({frames}, {len(self.morph_names)})")

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
        """Rotations (K, 4), translations (K, 3) or None, and morph weights (M,)
        at ``t`` seconds (clamped to the clip), interpolating between samples."""
        i = int(np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.times) - 1))
        j = min(i + 1, len(self.times) - 1)
        a = 0.0 if i == j else float(np.clip((t - self.times[i]) / (self.times[j] - self.times[i]), 0.0, 1.0))
        rotation = quaternion.slerp(self.rotation[i], self.rotation[j], a)
        translation = None if self.translation is None else (1 - a) * self.translation[i] + a * self.translation[j]
        return rotation, translation, (1 - a) * self.morph[i] + a * self.morph[j]

    def pose(self, name: str, frame: int = 0) -> StoredPose:
        return StoredPose(name, self.joint_names, self.rotation[frame], self.source)


def reverse(clip: Clip, name: str | None = None) -> Clip:
    """The clip played backwards."""
    translation = None if clip.translation is None else clip.translation[::-1]
    return attrs.evolve(
        clip,
        name=name or f"reverse({clip.name})",
        times=clip.duration - clip.times[::-1],
        rotation=clip.rotation[::-1],
        translation=translation,
        morph=clip.morph[::-1],
    )


def sequential(clips: Sequence[Clip], name: str | None = None) -> Clip:
    """The clips one after the other; they must drive the same joints and morphs."""
    first = clips[0]
    for c in clips[1:]:
        if c.joint_names != first.joint_names or c.morph_names != first.morph_names:
            raise ValueError(f"sequential: {c.name} drives other joints or morphs than {first.name}")
    offsets = np.cumsum([0.0] + [c.duration for c in clips[:-1]])
    skip = [slice(None)] + [slice(1, None)] * (len(clips) - 1)  # a later clip's first sample is the previous end
    times = [c.times[s] + offset for c, s, offset in zip(clips, skip, offsets, strict=True)]
    translations = [c.translation for c in clips if c.translation is not None]
    return Clip(
        name or "sequential(" + ", ".join(c.name for c in clips) + ")",
        np.concatenate(times),
        first.joint_names,
        np.concatenate([c.rotation[s] for c, s in zip(clips, skip, strict=True)]),
        None
        if len(translations) < len(clips)
        else np.concatenate([t[s] for t, s in zip(translations, skip, strict=True)]),
        first.morph_names,
        np.concatenate([c.morph[s] for c, s in zip(clips, skip, strict=True)]),
        first.source,
    )


def parallel(clips: Sequence[Clip], name: str | None = None) -> Clip:
    """The clips at once, on disjoint joints and morphs; resampled on the union
    of their sample times, each holding its last sample once it is over."""
    joints = [n for c in clips for n in c.joint_names]
    morphs = [n for c in clips for n in c.morph_names]
    if len(set(joints)) != len(joints) or len(set(morphs)) != len(morphs):
        raise ValueError("parallel: the clips must drive different joints and morphs")
    times = np.unique(np.concatenate([c.times for c in clips]))
    samples = [[c.sample(t) for t in times] for c in clips]
    rotation = (
        np.concatenate([np.stack([s[0] for s in per]) for per in samples], axis=1)
        if joints
        else np.zeros((len(times), 0, 4))
    )
    morph = (
        np.concatenate([np.stack([s[2] for s in per]) for per in samples], axis=1)
        if morphs
        else np.zeros((len(times), 0))
    )
    return Clip(
        name or "parallel(" + ", ".join(c.name for c in clips) + ")", times, joints, rotation, None, morphs, morph
    )


class Library(Mapping[str, T]):
    """A name → pose or clip mapping whose entries load on first use (a BVH
    directory of hundreds of hand shapes costs nothing until one is used)."""

    def __init__(self, loaders: Mapping[str, Callable[[], T]] | None = None):
        self._loaders: dict[str, Callable[[], T]] = dict(loaders or {})
        self._loaded: dict[str, T] = {}

    def add(self, name: str, value_or_loader: T | Callable[[], T]) -> None:
        self._loaded.pop(name, None)
        if callable(value_or_loader):
            self._loaders[name] = value_or_loader
        else:
            value = value_or_loader
            self._loaders[name] = lambda: value

    def __getitem__(self, name: str) -> T:
        if name not in self._loaded:
            self._loaded[name] = self._loaders[name]()
        return self._loaded[name]

    def __contains__(self, name: object) -> bool:  # without loading it
        return name in self._loaders

    def __iter__(self) -> Iterator[str]:
        return iter(sorted(self._loaders))

    def __len__(self) -> int:
        return len(self._loaders)
