"""A pyvista drawing session."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from embr_kernel.core.errors import EmbrError
from embr_kernel.core.pose import Pose
from embr_kernel.output import shading
from embr_kernel.output.camera import Camera
from embr_kernel.output.figure import figure_mesh
from embr_kernel.output.renderer import BACKGROUND, Event, SceneCharacter
from embr_kernel.output.skinning import MeshWeights, joint_matrices, skin

# The moderngl renderer's rig, as VTK lights: (direction toward the light, colour, intensity).
_LIGHTS = (
    ((0.70, -0.60, 0.50), (1.00, 0.95, 0.88), 0.85),
    ((-0.75, -0.55, 0.15), (0.70, 0.78, 0.95), 0.22),
    ((-0.2, 0.9, 0.5), (1.0, 1.0, 1.0), 0.25),
)


def _vertex_colours(mesh) -> np.ndarray:
    """Each vertex's base colour: its material's colour times its texture at the vertex's UV."""
    colours = np.ones((mesh.vertex_count, 3))
    for sub in mesh.submeshes:
        material = mesh.materials[sub.material] if mesh.materials else None
        vertices = np.unique(mesh.indices[sub.start : sub.start + sub.count])
        colour = np.array(material.base_color[:3]) if material is not None else np.array([0.8, 0.8, 0.8])
        if material is not None and material.texture is not None and mesh.uvs is not None:
            image = material.texture[..., :3].astype(float) / 255.0
            h, w = image.shape[:2]
            uv = mesh.uvs[vertices]
            x = np.clip((uv[:, 0] % 1.0 * w).astype(int), 0, w - 1)
            y = np.clip((uv[:, 1] % 1.0 * h).astype(int), 0, h - 1)
            colours[vertices] = image[y, x] * colour
        else:
            colours[vertices] = colour
    return colours


class _VtkCharacter:
    def __init__(self, plotter, scene: SceneCharacter, options):
        import pyvista as pv

        character = scene.character
        mesh = character.mesh if character.mesh is not None else figure_mesh(character)
        self.scene, self.mesh = scene, mesh
        faces = np.hstack([np.full((len(mesh.indices), 1), 3), mesh.indices]).astype(np.int64).ravel()
        self.poly = pv.PolyData(mesh.positions.astype(float), faces)
        self.base = _vertex_colours(mesh)
        skin_mask = mesh.masks.get("skin", np.ones(mesh.vertex_count, np.float32))
        self.effects = [
            (i, p.name, mesh.masks.get(p.region, skin_mask) if p.region else skin_mask)
            for i, p in enumerate(character.shaders)
            if p.name in shading.GLSL
        ]
        self.mesh_weights = MeshWeights(character)  # logical morphs → the mesh's, the face's units in range
        self.poly.point_data["rgb"] = (self.base * 255).astype(np.uint8)
        self.actor = plotter.add_mesh(
            self.poly,
            scalars="rgb",
            rgb=True,
            smooth_shading=False,
            specular=0.08,
            specular_power=20.0,
            diffuse=0.9,
            ambient=0.18,
            show_scalar_bar=False,
        )
        self.smooth = bool(options.get("smooth_shading", True))
        if self.smooth:  # our own normals, per vertex (pyvista's smooth_shading would re-order the points)
            self.actor.prop.interpolation = "phong"

    def update(self, pose: Pose) -> None:
        character = self.scene.character
        matrices = joint_matrices(character, pose, self.scene.placement.matrix(), self.mesh)
        weights = self.mesh_weights(pose.morph)
        positions, normals = skin(self.mesh, matrices, weights)
        self.poly.points = positions
        if self.smooth:
            self.poly.point_data["Normals"] = normals
            self.poly.point_data.active_normals_name = "Normals"
        colours = self.base
        for i, name, mask in self.effects:
            if pose.shader[i] != 0:
                colours = shading.apply(name, colours, float(pose.shader[i]), mask)
        self.poly.point_data["rgb"] = (np.clip(colours, 0, 1) * 255).astype(np.uint8)


class Session:
    def __init__(
        self,
        characters: Sequence[SceneCharacter],
        size: tuple[int, int],
        options: Mapping[str, Any],
        window: bool = False,
    ):
        import pyvista as pv

        if window and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            raise EmbrError(
                "no display: cannot open a window (set DISPLAY, or run under Xvfb: "
                "xvfb-run embr view …); offscreen rendering needs none"
            )
        self.size = (int(size[0]), int(size[1]))
        self.window = window
        self.plotter = pv.Plotter(off_screen=not window, window_size=list(self.size), lighting="none")
        self.plotter.set_background(BACKGROUND)
        for direction, colour, intensity in _LIGHTS:
            light = pv.Light(
                position=direction, focal_point=(0, 0, 0), color=colour, intensity=intensity, light_type="scene light"
            )
            light.positional = False
            self.plotter.add_light(light)
        self.characters = [_VtkCharacter(self.plotter, c, options) for c in characters]
        self.events: list[Event] = []
        self._shown = False
        if window:
            for key, name in (("1", "1"), ("2", "2"), ("3", "3"), ("space", "space"), ("q", "q")):
                self.plotter.add_key_event(key, lambda n=name: self.events.append(Event("key", key=n)))

    def draw(self, poses: Sequence[Pose], camera: Camera, overlay: str = "") -> np.ndarray | None:
        if len(poses) != len(self.characters):
            raise ValueError(f"{len(poses)} poses for {len(self.characters)} characters")
        for character, pose in zip(self.characters, poses, strict=True):
            character.update(pose)
        vtk_camera = self.plotter.camera
        vtk_camera.position = camera.position
        vtk_camera.focal_point = camera.target
        vtk_camera.up = camera.up
        vtk_camera.view_angle = camera.fov
        vtk_camera.clipping_range = (camera.near, camera.far)
        if self.window:
            if not self._shown:
                self.plotter.show(interactive_update=True, auto_close=False)
                self._shown = True
            if overlay:
                self.plotter.add_text(overlay, name="overlay", font_size=9, position="upper_left")
            self.plotter.update()
            return None
        self.plotter.render()
        return np.asarray(self.plotter.screenshot(return_img=True))[..., :3].copy()

    def poll_events(self) -> list[Event]:
        if self.window and (self.plotter.render_window is None or getattr(self.plotter, "_closed", False)):
            self.events.append(Event("close"))
        events, self.events = self.events, []
        return events

    def close(self) -> None:
        self.plotter.close()
