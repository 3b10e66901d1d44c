"""The moderngl renderer: GPU linear-blend skinning and morph targets, a soft three-point
light rig for skin, MSAA, base-colour textures and the characters' shader parameters
(``blushing``, ``paling`` and their own GLSL snippets). Offscreen through EGL (Mesa's
llvmpipe works without a GPU) or live in a glfw window. A character without a mesh is drawn as
its capsule figure (:mod:`embr_kernel.output.figure`).

Options (``[renderers.moderngl]``): ``msaa`` (samples, 0 to turn off; default 4).
"""

from __future__ import annotations

import embr_kernel as embr
from embr_kernel.output.renderer import OFFSCREEN, SHADER_PARAMETERS, SHADER_SNIPPETS, WINDOW


class ModernglRenderer:
    name = "moderngl"
    capabilities = frozenset({OFFSCREEN, WINDOW, SHADER_PARAMETERS, SHADER_SNIPPETS})
    options = {"msaa": 4}

    def open(self, characters, size, options, window=False):
        from .session import Session

        return Session(characters, size, {**self.options, **options}, window)


@embr.hookimpl
def register_renderers(register):
    register(ModernglRenderer())
