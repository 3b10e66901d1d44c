"""A face's units: the mesh morphs that logical morphs mix (``<embr:morph>``'s ``<embr:mix>``).

Every logical morph's mix adds onto the units, so a viseme and an expression move one face
together (a smile stays a smile while the mouth speaks). The units whose extent is defined stay
within it afterwards: ARKit's 52 blendshapes in [0, 1], the range of their coefficients, and
``mouthClose`` never beyond ``jawOpen``: it closes the lips the jaw opened, and alone it pushes
the lower lip up through the upper one (on the default face, 34.5 mm of lip gap per unit, exactly
what ``jawOpen`` opens). Other mesh morphs are left as mixed.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

_SIDED = (
    "eyeBlink eyeLookDown eyeLookIn eyeLookOut eyeLookUp eyeSquint eyeWide mouthSmile mouthFrown mouthDimple "
    "mouthStretch mouthPress mouthLowerDown mouthUpperUp browDown browOuterUp cheekSquint noseSneer"
).split()
_CENTRE = (
    "jawForward jawLeft jawRight jawOpen mouthClose mouthFunnel mouthPucker mouthLeft mouthRight mouthRollLower "
    "mouthRollUpper mouthShrugLower mouthShrugUpper browInnerUp cheekPuff tongueOut"
).split()
#: ARKit's blendshape names (Apple's ``ARFaceAnchor.BlendShapeLocation``).
ARKIT_UNITS = frozenset([f"{unit}{side}" for unit in _SIDED for side in ("Left", "Right")] + _CENTRE)


class FaceUnits:
    """Mesh morph weights (``(..., M)``, in ``morph_names`` order) → the same with each unit kept
    in its range; a face without ARKit units is returned as it is."""

    def __init__(self, morph_names: Sequence[str]):
        names = list(morph_names)
        self.bounded = np.array([i for i, name in enumerate(names) if name in ARKIT_UNITS], dtype=int)
        both = "mouthClose" in names and "jawOpen" in names
        self.close: int | None = names.index("mouthClose") if both else None
        self.jaw: int = names.index("jawOpen") if both else -1

    def __call__(self, weights: np.ndarray) -> np.ndarray:
        if not len(self.bounded):
            return weights
        kept = np.array(weights, dtype=float)
        kept[..., self.bounded] = np.clip(kept[..., self.bounded], 0.0, 1.0)
        if self.close is not None:
            kept[..., self.close] = np.minimum(kept[..., self.close], kept[..., self.jaw])
        return kept
