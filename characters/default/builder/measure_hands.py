"""Measure the original EMBR's hand shapes on the default character and write the project's table.

    python characters/default/builder/measure_hands.py [--corpus ../shared/corpus/embr/bvh]

Reads the original's hand-shape BVHs (``hands_*.bvh``: full-body poses of the 71-joint Amber
skeleton that differ only in the finger joints), retargets each onto the default character in the
original's joint-frame convention (``frames="embr"``) and writes the rotation of each of the left
hand's 20 finger joints over the bind pose, about the joint's EMBR-convention axes (intrinsic X, Y, Z,
degrees), to ``src/embr_character_default/hand_shapes.py``. No BVH is shipped and nothing reads the
corpus at run time. Run it again whenever the character's data is rebuilt (its joint frames change).

``hands_thumbUp`` is the project's own: the fingers of ``hands_fist`` with the thumb of
``hands_open-straight``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from scipy.spatial.transform import Rotation

from embr_kernel.assets.bvh import read_bvh
from embr_kernel.assets.retarget import joint_mapping, retarget
from embr_kernel.core import quaternion
from embr_kernel.core.character import Character
from embr_kernel.core.errors import AssetError

HERE = Path(__file__).resolve().parent
PACKAGE = HERE.parent / "src" / "embr_character_default"  # the package must be installed from here (editable)
CORPUS = HERE.parents[2].parent / "shared" / "corpus" / "embr" / "bvh"
JOINTS = tuple(f"{n}{p}" for n in range(1, 6) for p in ("Cp", "Mcp", "Prox", "Dist"))
THUMB = JOINTS[:4]
#: The project's shapes, composed of measured ones: name → (shape for the fingers, shape for the thumb).
COMPOSED = {"hands_thumbUp": ("hands_fist", "hands_open-straight")}


def measure(character: Character, path: Path) -> dict[str, tuple[float, float, float]]:
    """The left hand's finger joints of one BVH: EMBR-frame rotations over the bind pose, degrees."""
    bvh = read_bvh(path)
    source = bvh.skeleton()
    missing = [n for n in JOINTS if f"{n}.Left" not in source.joint_names]
    if missing:
        raise SystemExit(f"{path}: not a hand shape of the original's skeleton, it lacks {', '.join(missing)}")
    local = retarget(source, bvh.local_rotation()[:1], character, joint_mapping(source, character))[0]
    bind = character.skeleton.rest_rotation
    angles = {}
    for name in JOINTS:
        j = character.joint(f"{name}.Left")
        c = character.embr_frame(j)
        # local = bind · C · delta · C⁻¹ (as embr_character_default.posing writes it), so:
        delta = quaternion.multiply(
            quaternion.multiply(quaternion.conjugate(c), quaternion.multiply(quaternion.conjugate(bind[j]), local[j])),
            c,
        )
        angles[name] = tuple(float(a) for a in Rotation.from_quat(delta).as_euler("XYZ", degrees=True))
    return angles


def module(shapes: dict[str, dict[str, tuple[float, float, float]]]) -> str:
    lines = [
        '"""The hand shapes of the default character: the original EMBR\'s 77 (ASL and DGS finger spelling',
        "and classifiers, and the shapes its sample scripts use) and the project's ``hands_thumbUp``.",
        "",
        "Written by characters/default/builder/measure_hands.py from the original's hand-shape BVHs (edit",
        "that, not this file). Each shape gives the left hand's finger joints (``JOINTS``, ``.Left``",
        "implied), one row per finger, as rotations in degrees about each joint's EMBR-convention axes",
        "(intrinsic X, Y, Z) over the bind pose; −X curls a finger toward the palm.",
        '"""',
        "",
        "Angles = tuple[float, float, float]",
        "",
        'JOINTS = tuple(f"{n}{p}" for n in range(1, 6) for p in ("Cp", "Mcp", "Prox", "Dist"))',
        "",
        "SHAPES: dict[str, tuple[Angles, ...]] = {",
    ]
    for name, angles in shapes.items():
        lines.append(f"    {name!r}: (")
        for finger in range(5):
            row = ", ".join(
                f"({', '.join(f'{round(a, 1) + 0.0:.1f}' for a in angles[j])})"
                for j in JOINTS[4 * finger : 4 * finger + 4]
            )
            lines.append(f"        {row},")
        lines.append("    ),")
    lines += ["}", ""]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--corpus", type=Path, default=CORPUS, help="the folder of the original's hands_*.bvh")
    args = parser.parse_args()
    paths = sorted(args.corpus.glob("hands_*.bvh"))
    if not paths:
        raise SystemExit(f"no hands_*.bvh in {args.corpus}")
    from embr_character_default import DefaultCharacter  # the installed package: its data as now built

    character = DefaultCharacter().load()
    try:
        shapes = {path.stem: measure(character, path) for path in paths}
    except AssetError as error:  # a broken BVH: its located message, no traceback
        raise SystemExit(str(error)) from None
    for name, (fingers, thumb) in COMPOSED.items():
        shapes[name] = {j: shapes[thumb if j in THUMB else fingers][j] for j in JOINTS}
    output = PACKAGE / "hand_shapes.py"
    output.write_text(module(shapes))
    print(f"wrote {output}: {len(shapes)} hand shapes")


if __name__ == "__main__":
    main()
