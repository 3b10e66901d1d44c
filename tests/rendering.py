"""Helpers for pixel tests: draw small frames and find the figure and regions in them."""

from __future__ import annotations

import numpy as np

from embr_kernel import Kernel
from embr_kernel.output.camera import Camera
from embr_kernel.output.renderer import BACKGROUND, SceneCharacter

SIZE = (200, 150)


def draw(renderer: str, character, poses, camera: str | Camera = "upper", size=SIZE) -> np.ndarray:
    kernel = Kernel()
    scene = [SceneCharacter("Amber", character)]
    if isinstance(camera, str):
        camera = Camera.preset(camera, [(character, scene[0].placement)])
    session = kernel.renderers.get(renderer).open(scene, size, kernel.options("renderer", renderer))
    try:
        return np.array([session.draw([pose], camera) for pose in poses])
    finally:
        session.close()


def figure(image: np.ndarray) -> np.ndarray:
    """Pixels that are not the background."""
    return np.abs(image.astype(float) - np.array(BACKGROUND) * 255).sum(-1) > 12


def luminance(image: np.ndarray) -> np.ndarray:
    return image.astype(float) @ np.array([0.2126, 0.7152, 0.0722])


def region(camera: Camera, points: np.ndarray, size=SIZE, pad: int = 2) -> tuple[slice, slice]:
    """The pixel box (rows, columns) around projected world points."""
    pixels = camera.project(points, size)
    (c0, r0), (c1, r1) = pixels.min(0).astype(int) - pad, pixels.max(0).astype(int) + pad
    return slice(max(r0, 0), min(r1, size[1])), slice(max(c0, 0), min(c1, size[0]))
