"""A moderngl drawing session: characters on the GPU, drawn offscreen or into a window."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from embr_kernel.core.errors import EmbrError
from embr_kernel.core.pose import Pose
from embr_kernel.output.camera import Camera
from embr_kernel.output.figure import figure_mesh
from embr_kernel.output.renderer import BACKGROUND, Event, SceneCharacter
from embr_kernel.output.skinning import MeshWeights

from . import shaders
from .overlay import text_image

if TYPE_CHECKING:  # moderngl itself is imported when a session starts
    import moderngl


def create_context(window: bool) -> moderngl.Context:
    import moderngl

    if window:
        return moderngl.create_context()
    errors = []
    for backend in ("egl", None):
        try:
            if backend:  # moderngl's stub types each **settings value as a dict; it takes the backend's name
                return moderngl.create_standalone_context(backend=backend)  # type: ignore[arg-type]
            return moderngl.create_standalone_context()
        except Exception as error:  # no EGL, no display: try the next
            errors.append(f"{backend or 'default'}: {error}")
    raise EmbrError(
        "moderngl cannot create an OpenGL context (" + "; ".join(errors) + "); on Debian: "
        "apt-get install libegl1 libgl1-mesa-dri"
    )


class _GpuCharacter:
    """One character's buffers, textures and program."""

    def __init__(self, ctx, scene: SceneCharacter):
        import moderngl

        self.scene = scene
        character = scene.character
        mesh = self.mesh = character.mesh if character.mesh is not None else figure_mesh(character)
        self.ctx = ctx
        params = list(character.shaders)
        effects = [(i, p, code) for i, p in enumerate(params) if (code := shaders.effect_code(p)) is not None][:4]
        self.effects = [(i, p) for i, p, _ in effects]
        masks = np.zeros((mesh.vertex_count, 4), np.float32)
        skin_mask = mesh.masks.get("skin", np.ones(mesh.vertex_count, np.float32))
        for slot, (_, parameter) in enumerate(self.effects):
            masks[:, slot] = mesh.masks.get(parameter.region, skin_mask) if parameter.region else skin_mask
        uvs = mesh.uvs if mesh.uvs is not None else np.zeros((mesh.vertex_count, 2), np.float32)
        vertices = np.concatenate(
            [mesh.positions, mesh.normals, uvs, mesh.joints.astype(np.float32), mesh.weights, masks], axis=1
        ).astype("f4")
        self.program = ctx.program(
            vertex_shader=shaders.VERTEX, fragment_shader=shaders.fragment_shader([code for _, _, code in effects])
        )
        self.vbo = ctx.buffer(vertices.tobytes())
        if len(character.skeleton) > shaders.MAX_JOINTS:
            raise EmbrError(
                f"character '{character.name}' has {len(character.skeleton)} joints; the moderngl "
                f"renderer draws at most {shaders.MAX_JOINTS}"
            )
        rows = -(-mesh.vertex_count // shaders.MORPH_TEXTURE_WIDTH)
        count = max(1, len(mesh.morph_names))
        deltas = np.zeros((count * rows * shaders.MORPH_TEXTURE_WIDTH, 4), np.float32)
        for m in range(len(mesh.morph_names)):
            start = m * rows * shaders.MORPH_TEXTURE_WIDTH
            deltas[start : start + mesh.vertex_count, :3] = mesh.morph_deltas[m]
        self.morph_texture = ctx.texture((shaders.MORPH_TEXTURE_WIDTH, count * rows), 4, deltas.tobytes(), dtype="f4")
        self.morph_texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.morph_rows = rows
        self.mesh_weights = MeshWeights(character)  # logical morphs → the mesh's, the face's units in range
        self.parts = []
        for sub in mesh.submeshes:
            material = mesh.materials[sub.material] if mesh.materials else None
            indices = mesh.indices[sub.start : sub.start + sub.count].astype("u4")
            vao = ctx.vertex_array(
                self.program,
                [(self.vbo, "3f 3f 2f 4f 4f 4f", "position", "normal", "uv", "joints", "weights", "masks")],
                ctx.buffer(indices.tobytes()),
                skip_errors=True,
            )
            image = (
                material.texture
                if material is not None and material.texture is not None
                else np.full((1, 1, 4), 255, np.uint8)
            )
            texture = ctx.texture((image.shape[1], image.shape[0]), 4, np.ascontiguousarray(image).tobytes())
            texture.build_mipmaps()
            texture.filter = (moderngl.LINEAR_MIPMAP_NEAREST, moderngl.LINEAR)
            color = material.base_color if material is not None else (0.8, 0.8, 0.8, 1.0)
            roughness = material.roughness if material is not None else 0.6
            self.parts.append((vao, texture, color, roughness))
        self.shader_index = {p.name: i for i, p in enumerate(params)}

    def draw(self, pose: Pose, view_projection: np.ndarray, eye: np.ndarray) -> None:
        from embr_kernel.output.skinning import joint_matrices

        character = self.scene.character
        matrices = joint_matrices(character, pose, self.scene.placement.matrix(), self.mesh)
        weights = self.mesh_weights(pose.morph)
        active = np.flatnonzero(np.abs(weights) > 1e-5)[: shaders.MAX_MORPHS]
        program = self.program
        set_uniform(program, "view_projection", view_projection.T.astype("f4").tobytes())
        set_uniform(program, "joint_matrices", np.ascontiguousarray(matrices.transpose(0, 2, 1), dtype="f4"))
        set_uniform(program, "morph_deltas", 2)
        set_uniform(program, "morph_rows", self.morph_rows)
        set_uniform(program, "morph_count", len(active))
        if len(active):
            index = np.zeros(shaders.MAX_MORPHS, np.int32)
            weight = np.zeros(shaders.MAX_MORPHS, np.float32)
            index[: len(active)], weight[: len(active)] = active, weights[active]
            set_uniform(program, "morph_index", index)
            set_uniform(program, "morph_weight", weight)
        set_uniform(program, "eye", tuple(float(v) for v in eye))
        values = np.zeros(4, np.float32)
        for slot, (i, _) in enumerate(self.effects):
            values[slot] = pose.shader[i]
        set_uniform(program, "effect_value", values)
        self.morph_texture.use(2)
        for vao, texture, color, roughness in self.parts:
            texture.use(0)
            set_uniform(program, "base_texture", 0)
            set_uniform(program, "base_color", tuple(color))
            set_uniform(program, "roughness", float(roughness))
            vao.render()

    def release(self) -> None:
        for vao, texture, *_ in self.parts:
            vao.release()
            texture.release()
        for item in (self.vbo, self.morph_texture, self.program):
            item.release()


class Session:
    def __init__(
        self,
        characters: Sequence[SceneCharacter],
        size: tuple[int, int],
        options: Mapping[str, Any],
        window: bool = False,
    ):
        self.size = (int(size[0]), int(size[1]))
        self.samples = int(options.get("msaa", 4))
        self.window = None
        if window:
            from .window import Window

            self.window = Window(self.size, options.get("title", "EMBR"))
        self.ctx = create_context(window)
        self.characters = [_GpuCharacter(self.ctx, c) for c in characters]
        self._framebuffers()
        self._overlay: tuple[moderngl.Program, moderngl.VertexArray] | None = None

    def _framebuffers(self) -> None:
        ctx, size = self.ctx, self.size
        samples = self.samples if self.samples > 1 else 0
        self.fbo = ctx.framebuffer(
            ctx.renderbuffer(size, 4, samples=samples), ctx.depth_renderbuffer(size, samples=samples)
        )
        self.resolved = ctx.framebuffer(ctx.renderbuffer(size, 4)) if samples else self.fbo

    def draw(self, poses: Sequence[Pose], camera: Camera, overlay: str = "") -> np.ndarray | None:
        import moderngl

        if len(poses) != len(self.characters):
            raise ValueError(f"{len(poses)} poses for {len(self.characters)} characters")
        ctx = self.ctx
        self.fbo.use()
        ctx.viewport = (0, 0, *self.size)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.enable(moderngl.CULL_FACE)  # every part of a character is a closed surface seen from outside
        red, green, blue = BACKGROUND
        ctx.clear(red, green, blue, 1.0)
        view_projection = camera.projection(self.size[0] / self.size[1]) @ camera.view()
        for gpu, pose in zip(self.characters, poses, strict=True):
            gpu.draw(pose, view_projection, np.array(camera.position))
        if self.window is not None:
            if self.resolved is not self.fbo:
                ctx.copy_framebuffer(self.resolved, self.fbo)
            ctx.copy_framebuffer(ctx.screen, self.resolved)
            if overlay:
                ctx.screen.use()
                self._draw_overlay(overlay)
            self.window.swap()
            return None
        if self.resolved is not self.fbo:
            ctx.copy_framebuffer(self.resolved, self.fbo)
        data = self.resolved.read(components=3, alignment=1)
        return np.frombuffer(data, np.uint8).reshape(self.size[1], self.size[0], 3)[::-1].copy()

    def _draw_overlay(self, text: str) -> None:
        import moderngl

        ctx = self.ctx
        if self._overlay is None:
            program = ctx.program(vertex_shader=shaders.OVERLAY_VERTEX, fragment_shader=shaders.OVERLAY_FRAGMENT)
            quad = ctx.buffer(np.array([0, 0, 1, 0, 0, 1, 1, 1], "f4").tobytes())
            self._overlay = (program, ctx.vertex_array(program, [(quad, "2f", "corner")]))
        program, vao = self._overlay
        image = text_image(text, scale=2)
        texture = ctx.texture((image.shape[1], image.shape[0]), 4, image.tobytes())
        texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        texture.use(0)
        w, h = 2 * image.shape[1] / self.size[0], 2 * image.shape[0] / self.size[1]
        set_uniform(program, "rectangle", (-1 + 0.02, 1 - 0.02 - h, w, h))
        ctx.disable(moderngl.DEPTH_TEST)
        vao.render(moderngl.TRIANGLE_STRIP)
        texture.release()

    def poll_events(self) -> list[Event]:
        if self.window is None:
            return []
        events = self.window.poll()
        for event in events:
            if event.kind == "resize" and event.size[0] > 0 and event.size[1] > 0:
                self.size = event.size
                self._framebuffers()
        return events

    def close(self) -> None:
        for gpu in self.characters:
            gpu.release()
        if self.window is not None:
            self.window.close()
        self.ctx.release()


def set_uniform(program, name: str, value) -> None:
    """Set a uniform the compiler kept (unused ones are optimised away). Bytes are
    written as they are; a numpy array is an array uniform, cut to the length the
    compiled program kept (padded with zeros if shorter)."""
    if name not in program:
        return
    uniform = program[name]
    if isinstance(value, np.ndarray):
        length = uniform.array_length
        if len(value) < length:  # pad to the declared length
            value = np.concatenate([value, np.zeros((length - len(value),) + value.shape[1:], value.dtype)])
        uniform.write(np.ascontiguousarray(value[:length]).tobytes())
    elif isinstance(value, bytes):
        uniform.write(value)
    else:
        uniform.value = value


def display_available() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
