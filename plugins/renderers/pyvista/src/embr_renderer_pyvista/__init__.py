"""The pyvista (VTK) renderer: the same characters, poses, morphs and shader parameters as the
moderngl renderer, skinned on the CPU and drawn by VTK, offscreen or in an interactive window.

The mesh is built once from the character's arrays (never re-read from a file); each frame only
its points, normals and colours change. Base-colour textures become vertex colours, on which
the shader parameters act as :mod:`embr_kernel.output.shading` defines. A character without a mesh is
drawn as its capsule figure (:mod:`embr_kernel.output.figure`).
"""

from __future__ import annotations

import embr_kernel as embr
from embr_kernel.output.renderer import OFFSCREEN, SHADER_PARAMETERS, WINDOW


class PyvistaRenderer:
    name = "pyvista"
    capabilities = frozenset({OFFSCREEN, WINDOW, SHADER_PARAMETERS})
    options = {"smooth_shading": True}

    def open(self, characters, size, options, window=False):
        from .session import Session

        return Session(characters, size, {**self.options, **options}, window)


@embr.hookimpl
def register_renderers(register):
    register(PyvistaRenderer())
