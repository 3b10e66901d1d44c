"""BVH motion files: hierarchy, channels (any order) and frames.

Rotation channels compose in the order they are listed (``Zrotation
Xrotation Yrotation`` is R = Rz·Rx·Ry, intrinsic), as BVH and the original
engine read them. A joint's translation is its OFFSET, or, where it has
position channels, those channels (they give the whole local translation:
files whose joints all carry six channels, like the older Amber rig's,
repeat the OFFSET there). Lengths are scaled by ``scale`` on reading (e.g. 0.01 for
centimetres); the original Amber files are in metres.
"""

from __future__ import annotations

from pathlib import Path
from typing import NoReturn

import attrs
import numpy as np

from embr_kernel.assets.files import read_bytes
from embr_kernel.core import quaternion
from embr_kernel.core.animation import Clip, StoredPose
from embr_kernel.core.errors import AssetError, FileError
from embr_kernel.core.skeleton import Skeleton

_ROTATIONS = {"Xrotation": "X", "Yrotation": "Y", "Zrotation": "Z"}
_POSITIONS = {"Xposition": 0, "Yposition": 1, "Zposition": 2}


@attrs.frozen(eq=False)
class Bvh:
    source: str
    joint_names: tuple[str, ...]
    parents: np.ndarray
    offsets: np.ndarray  # (J, 3)
    channels: tuple[tuple[str, ...], ...]
    #: Offsets of "End Site" children, by joint index (they give leaf bones a direction).
    end_sites: dict[int, np.ndarray]
    frame_time: float
    motion: np.ndarray  # (F, channels)
    #: Located remarks on what was accepted but dubious (e.g. extra frames).
    warnings: tuple[str, ...] = ()

    @property
    def frame_count(self) -> int:
        return len(self.motion)

    def skeleton(self, frame: int | None = None) -> Skeleton:
        """The hierarchy at rest. ``frame=None``: zero rotations and the OFFSETs (the BVH's own rest,
        which retargeting with ``frames="rest"`` compares against); ``frame=k``: that frame's local
        rotations and translations, e.g. the original Amber's rest pose (poseNeutral, frame 0)."""
        if frame is None:
            return Skeleton(
                self.joint_names, self.parents, np.tile([0.0, 0.0, 0.0, 1.0], (len(self.joint_names), 1)), self.offsets
            )
        if not 0 <= frame < self.frame_count:
            raise AssetError(
                self.source,
                f"frame {frame} is out of range: the file has {self.frame_count} "
                f"frame{'s' if self.frame_count != 1 else ''} (0 to {self.frame_count - 1})",
            )
        return Skeleton(self.joint_names, self.parents, self.local_rotation()[frame], self.local_translation()[frame])

    def local_rotation(self) -> np.ndarray:
        """(F, J, 4) local rotations."""
        frames = self.frame_count
        rotation = np.tile([0.0, 0.0, 0.0, 1.0], (frames, len(self.joint_names), 1))
        column = 0
        for joint, channels in enumerate(self.channels):
            order = "".join(_ROTATIONS[c] for c in channels if c in _ROTATIONS)
            columns = [column + k for k, c in enumerate(channels) if c in _ROTATIONS]
            if order:
                rotation[:, joint] = quaternion.from_euler(order, self.motion[:, columns])
            column += len(channels)
        return rotation

    def local_translation(self) -> np.ndarray:
        """(F, J, 3) local translations: the position channels where a joint has them, else its OFFSET."""
        translation = np.tile(self.offsets, (self.frame_count, 1, 1))
        column = 0
        for joint, channels in enumerate(self.channels):
            for k, c in enumerate(channels):
                if c in _POSITIONS:
                    translation[:, joint, _POSITIONS[c]] = self.motion[:, column + k]
            column += len(channels)
        return translation

    def clip(self, name: str | None = None) -> Clip:
        """All frames as a clip in the file's own joint space (root translation kept)."""
        return Clip(
            name or Path(self.source).stem,
            np.arange(self.frame_count) * self.frame_time,
            self.joint_names,
            self.local_rotation(),
            self.local_translation(),
            source=self.source,
        )

    def pose(self, name: str | None = None, frame: int = 0) -> StoredPose:
        return StoredPose(name or Path(self.source).stem, self.joint_names, self.local_rotation()[frame], self.source)


def read_skeleton(spec: str | Path) -> Skeleton:
    """The skeleton of ``FILE.bvh[:FRAME]`` (default frame 0), at rest in that frame's pose."""
    name, colon, frame = str(spec).rpartition(":")
    if colon and frame.isdigit() and name:
        return read_bvh(name).skeleton(int(frame))
    return read_bvh(spec).skeleton(0)


def read_bvh(path: str | Path, scale: float = 1.0) -> Bvh:
    path = Path(path)
    try:
        text = read_bytes(path).decode("utf-8", errors="replace")  # a regular file within MAX_INPUT_BYTES
    except FileError as error:
        raise AssetError(str(path), str(error).removeprefix(f"{path}: ")) from None
    return parse_bvh(text, str(path), scale)


def parse_bvh(text: str, source: str = "<bvh>", scale: float = 1.0) -> Bvh:
    tokens = [(word, number) for number, line in enumerate(text.splitlines(), start=1) for word in line.split()]
    reader = _Reader(tokens, source)
    reader.expect("HIERARCHY")
    names: list[str] = []
    parents: list[int] = []
    offsets: list[list[float]] = []
    channels: list[tuple[str, ...]] = []
    end_sites: dict[int, np.ndarray] = {}

    def joint(parent: int) -> None:
        name = reader.word("a joint name")
        if name in names:
            reader.fail(f"joint '{name}' is defined twice", back=1)
        index = len(names)
        names.append(name)
        parents.append(parent)
        reader.expect("{")
        reader.expect("OFFSET")
        offsets.append([reader.number() * scale for _ in range(3)])
        reader.expect("CHANNELS")
        count = reader.integer()
        listed = tuple(reader.word("a channel name") for _ in range(count))
        for channel in listed:
            if channel not in _ROTATIONS and channel not in _POSITIONS:
                reader.fail(f"unknown channel '{channel}' (expected Xposition … Zrotation)", back=1)
        channels.append(listed)
        while True:
            word = reader.word("JOINT, End Site or }")
            if word == "}":
                return
            if word == "JOINT":
                joint(index)
            elif word == "End":
                reader.expect("Site")
                reader.expect("{")
                reader.expect("OFFSET")
                end_sites[index] = np.array([reader.number() * scale for _ in range(3)])
                reader.expect("}")
            else:
                reader.fail(f"expected JOINT, End Site or }}, got '{word}'", back=1)

    reader.expect("ROOT")
    joint(-1)
    while reader.peek() == "ROOT":
        reader.word("ROOT")
        joint(-1)
    reader.expect("MOTION")
    reader.expect("Frames:")
    frames = reader.integer()
    reader.expect("Frame")
    reader.expect("Time:")
    frame_time = reader.number()
    if frame_time <= 0:
        reader.fail(f"frame time must be positive, got {frame_time}", back=1)
    width = sum(len(c) for c in channels)
    values = reader.numbers(frames * width, f"{frames} frames of {width} values")
    motion = np.array(values, dtype=float).reshape(frames, width)
    position_columns = [
        sum(len(c) for c in channels[:j]) + k
        for j, ch in enumerate(channels)
        for k, c in enumerate(ch)
        if c in _POSITIONS
    ]
    motion[:, position_columns] *= scale
    warnings = []
    if reader.position < len(tokens):
        extra = len(tokens) - reader.position
        if all(_is_float(w) for w, _ in tokens[reader.position :]):
            warnings.append(
                f"{source}:{tokens[reader.position][1]}: {extra} values after the {frames} "
                "frames the header declares are ignored"
            )
        else:
            reader.fail(f"unexpected '{tokens[reader.position][0]}' after the last frame")
    return Bvh(
        source,
        tuple(names),
        np.array(parents, dtype=np.intp),
        np.array(offsets, dtype=float),
        tuple(channels),
        end_sites,
        frame_time,
        motion,
        tuple(warnings),
    )


class _Reader:
    def __init__(self, tokens: list[tuple[str, int]], source: str):
        self.tokens, self.source, self.position = tokens, source, 0

    def fail(self, message: str, back: int = 0) -> NoReturn:
        index = min(self.position - back, len(self.tokens) - 1)
        raise AssetError(self.source, message, self.tokens[index][1] if self.tokens else 1)

    def peek(self) -> str | None:
        return self.tokens[self.position][0] if self.position < len(self.tokens) else None

    def word(self, expected: str) -> str:
        if self.position >= len(self.tokens):
            self.fail(f"unexpected end of file, expected {expected}")
        self.position += 1
        return self.tokens[self.position - 1][0]

    def expect(self, keyword: str) -> None:
        word = self.word(keyword)
        if word != keyword:
            self.fail(f"expected '{keyword}', got '{word}'", back=1)

    def number(self) -> float:
        word = self.word("a number")
        try:
            return float(word)
        except ValueError:
            self.fail(f"expected a number, got '{word}'", back=1)

    def integer(self) -> int:
        word = self.word("an integer")
        if not word.isdigit():
            self.fail(f"expected a non-negative integer, got '{word}'", back=1)
        return int(word)

    def numbers(self, count: int, expected: str) -> list[float]:
        words = self.tokens[self.position : self.position + count]
        if len(words) < count:
            self.position = len(self.tokens)
            self.fail(f"the file ends before {expected}")
        try:
            values = [float(w) for w, _ in words]
        except ValueError:
            bad = next(i for i, (w, _) in enumerate(words) if not _is_float(w))
            self.position += bad + 1
            self.fail(f"expected a number, got '{words[bad][0]}'", back=1)
        self.position += count
        return values


def _is_float(word: str) -> bool:
    try:
        float(word)
        return True
    except ValueError:
        return False
