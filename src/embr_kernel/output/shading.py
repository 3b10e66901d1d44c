"""The shader parameters' effects on skin colour, defined once for every renderer.

A character's shader parameter acts on the vertices of its mask (``region``)
with strength ``value``; the built-ins:

``blushing``
    reddening: the colour moves toward ``colour · BLUSH_TINT`` by
    ``BLUSH_STRENGTH · value · mask``.
``paling``
    losing colour: toward a lighter grey of the same luminance by
    ``PALE_STRENGTH · value · mask``.

GPU renderers use :data:`GLSL`, CPU renderers :func:`apply`; both compute
the same. A character may give its own GLSL for a parameter (operating on
``colour``, ``value`` and ``mask``); renderers without GLSL then skip it.
"""

from __future__ import annotations

import numpy as np

BLUSH_TINT = (1.0, 0.5, 0.5)
BLUSH_STRENGTH = 0.85
PALE_STRENGTH = 0.75
LUMINANCE = (0.299, 0.587, 0.114)

GLSL = {
    "blushing": f"colour = mix(colour, colour * vec3{BLUSH_TINT}, clamp({BLUSH_STRENGTH} * value * mask, 0.0, 1.0));",
    "paling": (
        f"{{ float l = dot(colour, vec3{LUMINANCE}); "
        f"colour = mix(colour, mix(vec3(l), vec3(1.0, 0.98, 0.96), 0.3), "
        f"clamp({PALE_STRENGTH} * value * mask, 0.0, 1.0)); }}"
    ),
}


def apply(name: str, colour: np.ndarray, value: float, mask: np.ndarray) -> np.ndarray:
    """The CPU form of a built-in effect on colours (N, 3) with per-vertex mask (N,)."""
    if name == "blushing":
        amount = np.clip(BLUSH_STRENGTH * value * mask, 0.0, 1.0)[:, None]
        return colour * (1 - amount) + colour * np.array(BLUSH_TINT) * amount
    if name == "paling":
        amount = np.clip(PALE_STRENGTH * value * mask, 0.0, 1.0)[:, None]
        luminance = colour @ np.array(LUMINANCE)
        pale = luminance[:, None] * 0.7 + np.array([1.0, 0.98, 0.96]) * 0.3
        return colour * (1 - amount) + pale * amount
    return colour
