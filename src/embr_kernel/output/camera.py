"""Cameras: where the renderers look from, in world space (Z up, metres).

Presets frame the characters of a scene in their rest pose: ``upper`` (the
original EMBR's default: upper body, slightly from the front), ``full`` and
``face``; a character without a mesh is framed by the capsule figure drawn for
it (:mod:`embr_kernel.output.figure`). A camera can also be given explicitly, as
``x,y,z@tx,ty,tz`` (position @ target). Matrices follow OpenGL: the camera looks down its −Z.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import attrs
import numpy as np

from embr_kernel.core.character import Character
from embr_kernel.core.errors import ConfigError
from embr_kernel.core.placement import Placement
from embr_kernel.output.figure import figure_mesh

PRESETS = ("upper", "full", "face")


def _vector(values: Iterable[float]) -> tuple[float, float, float]:
    x, y, z = (float(v) for v in values)
    return x, y, z


@attrs.frozen
class Camera:
    position: tuple[float, float, float] = attrs.field(converter=_vector)
    target: tuple[float, float, float] = attrs.field(converter=_vector)
    up: tuple[float, float, float] = attrs.field(default=(0.0, 0.0, 1.0), converter=_vector)
    fov: float = 30.0  # vertical field of view, degrees
    near: float = 0.05
    far: float = 100.0

    def view(self) -> np.ndarray:
        """World → camera (4×4)."""
        eye, target = np.array(self.position), np.array(self.target)
        forward = target - eye
        forward /= np.linalg.norm(forward)
        side = np.cross(forward, self.up)
        side /= np.linalg.norm(side)
        up = np.cross(side, forward)
        m = np.eye(4)
        m[0, :3], m[1, :3], m[2, :3] = side, up, -forward
        m[:3, 3] = -m[:3, :3] @ eye
        return m

    def projection(self, aspect: float) -> np.ndarray:
        """Camera → clip space (4×4, OpenGL)."""
        f = 1.0 / np.tan(np.radians(self.fov) / 2.0)
        n, far = self.near, self.far
        return np.array(
            [[f / aspect, 0, 0, 0], [0, f, 0, 0], [0, 0, (far + n) / (n - far), 2 * far * n / (n - far)], [0, 0, -1, 0]]
        )

    def project(self, points: np.ndarray, size: tuple[int, int]) -> np.ndarray:
        """Pixel coordinates (column, row; row 0 at the top) of world points (N, 3)."""
        points = np.atleast_2d(points)
        clip = (self.projection(size[0] / size[1]) @ self.view() @ np.c_[points, np.ones(len(points))].T).T
        ndc = clip[:, :2] / clip[:, 3:4]
        return np.c_[(ndc[:, 0] + 1) / 2 * size[0], (1 - ndc[:, 1]) / 2 * size[1]]

    def orbit(self, azimuth: float, elevation: float) -> Camera:
        """Turned about the target by degrees (azimuth about +Z, elevation up)."""
        offset = np.array(self.position) - np.array(self.target)
        radius = np.linalg.norm(offset)
        heading = np.arctan2(offset[1], offset[0]) + np.radians(azimuth)
        pitch = np.clip(np.arcsin(offset[2] / radius) + np.radians(elevation), -1.45, 1.45)
        new = radius * np.array([np.cos(pitch) * np.cos(heading), np.cos(pitch) * np.sin(heading), np.sin(pitch)])
        return attrs.evolve(self, position=np.array(self.target) + new)

    def zoom(self, factor: float) -> Camera:
        """Closer (factor < 1) or farther (> 1) from the target."""
        offset = np.array(self.position) - np.array(self.target)
        return attrs.evolve(self, position=np.array(self.target) + offset * factor)

    @classmethod
    def parse(cls, text: str, characters: Sequence[tuple[Character, Placement]]) -> Camera:
        """A preset name or ``x,y,z@tx,ty,tz``."""
        if text in PRESETS:
            return cls.preset(text, characters)
        try:
            position, target = text.split("@")
            p = [float(v) for v in position.split(",")]
            t = [float(v) for v in target.split(",")]
            if len(p) != 3 or len(t) != 3:
                raise ValueError
        except ValueError:
            raise ConfigError(f"camera '{text}': expected one of {', '.join(PRESETS)} or x,y,z@tx,ty,tz") from None
        return cls(p, t)

    @classmethod
    def preset(cls, name: str, characters: Sequence[tuple[Character, Placement]], fov: float = 30.0) -> Camera:
        """Frame ``characters`` (in their rest poses, placed) for preset ``name``."""
        points, faces, bottoms, tops, hips, headings = [], [], [], [], [], []
        for character, placement in characters:
            positions, _ = character.skeleton.world(character.rest_pose().rotation)
            world = positions @ placement.matrix()[:3, :3].T + placement.position
            points.append(world)
            bottom, top = _heights(character, positions) + placement.position[2]
            bottoms.append(bottom)
            tops.append(top)
            hips.append(world[_find(character, "spine1", 0), 2])
            eyes = [_find(character, n, None) for n in ("leye", "reye")]
            faces.append(
                world[[e for e in eyes if e is not None]].mean(0)
                if None not in eyes
                else world[_find(character, "head", int(np.argmax(world[:, 2])))]
            )
            headings.append(placement.heading)
        allpoints = np.concatenate(points)
        if name == "full":
            low, high = min(bottoms), max(tops)
        elif name == "upper":
            low, high = min(hips) - 0.12, max(tops)
        elif name == "face":
            centre = np.mean(faces, axis=0)
            low, high = centre[2] - 0.16, centre[2] + 0.14
        else:
            raise ConfigError(f"unknown camera preset '{name}'; presets: {', '.join(PRESETS)}")
        centre = np.array([allpoints[:, 0].mean(), allpoints[:, 1].mean(), (low + high) / 2])
        if name == "face":
            centre[:2] = np.mean(faces, axis=0)[:2]
        if len(characters) == 1:
            width = 0.0
        else:  # wide enough for every character (every face, with some room about each)
            width = np.ptp(np.array(faces)[:, 0]) + 0.3 if name == "face" else np.ptp(allpoints[:, 0])
        height = max(high - low, width * 0.75)
        distance = (height / 2) / np.tan(np.radians(fov) / 2) * 1.08
        heading = np.radians(np.mean(headings) + 15.0)  # slightly from the character's left
        front = np.array([np.sin(heading), -np.cos(heading), 0.0])
        position = centre + distance * (front * np.cos(np.radians(6)) + np.array([0, 0, np.sin(np.radians(6))]))
        return cls(position, centre, fov=fov, near=max(0.01, distance * 0.05), far=distance * 20)


def _heights(character: Character, positions: np.ndarray) -> np.ndarray:
    """The lowest and highest agent-space heights a character at rest (joints ``positions``)
    reaches: some centimetres beyond its joints for a mesh (6 above for the head), the surface of
    the capsule figure drawn for a character without one."""
    if character.mesh is None:
        surface = figure_mesh(character).positions[:, 2]
        return np.array([surface.min() - 0.02, surface.max() + 0.02])
    return np.array([positions[:, 2].min() - 0.05, positions[:, 2].max() + 0.06])


def _find(character: Character, name: str, default):
    try:
        return character.joint(name)
    except LookupError:
        return default
