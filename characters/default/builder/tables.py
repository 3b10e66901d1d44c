"""The project's hand-written tables for the default character: how MakeHuman's bones answer to
the original EMBR names, the joint-frame convention, joint groups and limits, logical morphs and
visemes, materials, and the configuration file written from them."""

from __future__ import annotations

import numpy as np

from embr_kernel.core import quaternion
from embr_kernel.core.character import DEFAULT_MORPH_MAXIMUM

# -- skeleton ---------------------------------------------------------------------------------------

PELVIS_BONE = "spine05"
#: Agent-space origin relative to the pelvis bone's head: placed as the original Amber's model origin,
#: so that the original scripts' rest targets (hands near ±0.25;0;0) are hands hanging at the sides.
ORIGIN_OFFSET = (0.0, -0.049, -0.052)

#: Joints EMBR scripts and look-at need that MakeHuman lacks: (parent, offset from the parent's head
#: in metres, or None for the parent's tail).
END_JOINTS = {
    "headDir": ("head", None),  # the top of the head
    "headEnd": ("headDir", (0.0, -0.10, 0.0)),  # 10 cm in front of it: the look-at lever
    "eyeEnd.L": ("eye.L", None),
    "eyeEnd.R": ("eye.R", None),
}
#: Each end joint's bone direction (its frame's +Y).
END_JOINT_DIRECTION = {
    "headDir": np.array([0.0, -0.05, 0.0]),
    "headEnd": np.array([0.0, -0.05, 0.0]),
    "eyeEnd.L": np.array([0.0, -0.02, 0.0]),
    "eyeEnd.R": np.array([0.0, -0.02, 0.0]),
}
#: The original's thumb has four bones where MakeHuman's has three: its first, 1Cp, runs from the
#: base of the palm to the thumb's carpometacarpal joint. ``thumbBase.L/R`` is that bone (no skin
#: weights), inserted above ``finger1-1``: it ends at finger1-1's head and comes from this
#: direction (radial, along the palm, dorsal), the mean of 1Cp in the original's hand-shape BVHs,
#: so that retargeted hand shapes turn it without moving the thumb's base.
THUMB_BASE = "thumbBase"
THUMB_BASE_DIRECTION = (0.83, 0.20, -0.52)
THUMB_BASE_LENGTH = 0.03

#: EMBR (Amber/Alfonse/Max) joint name → this character's joint.
ALIASES = {
    "root": "root",
    "spine1": "spine05",
    "spine2": "spine04",
    "spine3": "spine02",
    "spine4": "spine01",
    "neck": "neck01",
    "head": "head",
    "headDir": "headDir",
    "headEnd": "headEnd",
    "lhead_eye": "special05.L",
    "leye": "eye.L",
    "leyeEnd": "eyeEnd.L",
    "rhead_eye": "special05.R",
    "reye": "eye.R",
    "reyeEnd": "eyeEnd.R",
    "hip.Left": "pelvis.L",
    "femur.Left": "upperleg01.L",
    "tibia.Left": "lowerleg01.L",
    "foot.Left": "foot.L",
    "hip.Right": "pelvis.R",
    "femur.Right": "upperleg01.R",
    "tibia.Right": "lowerleg01.R",
    "foot.Right": "foot.R",
}
for _side, _embr, _mh in (("l", "Left", "L"), ("r", "Right", "R")):
    ALIASES.update(
        {
            f"{_side}clavicle": f"clavicle.{_mh}",
            f"{_side}humerus": f"upperarm01.{_mh}",
            f"{_side}radius": f"lowerarm01.{_mh}",
            f"{_side}hand": f"wrist.{_mh}",
        }
    )
    ALIASES.update(
        {
            f"1Cp.{_embr}": f"{THUMB_BASE}.{_mh}",
            f"1Mcp.{_embr}": f"finger1-1.{_mh}",
            f"1Prox.{_embr}": f"finger1-2.{_mh}",
            f"1Dist.{_embr}": f"finger1-3.{_mh}",
        }
    )
    for _n in (2, 3, 4, 5):
        ALIASES.update(
            {
                f"{_n}Cp.{_embr}": f"metacarpal{_n - 1}.{_mh}",
                f"{_n}Mcp.{_embr}": f"finger{_n}-1.{_mh}",
                f"{_n}Prox.{_embr}": f"finger{_n}-2.{_mh}",
                f"{_n}Dist.{_embr}": f"finger{_n}-3.{_mh}",
            }
        )


def _kind(embr: str) -> str:
    if embr == "root":
        return "root"
    if embr.startswith("hip."):
        return "hip"
    if embr in ("headDir", "headEnd") or "eye" in embr:
        return "forward"
    if embr.startswith(("hip.", "femur.", "tibia.", "foot.")):
        return "leg"
    if embr.startswith("1") and embr[1:3] in ("Cp", "Mc", "Pr", "Di"):
        return "thumb"
    if embr[0].isdigit() or embr[1:] in ("humerus", "radius", "hand"):
        return "arm"
    if embr[1:] == "clavicle":
        return "clavicle"
    return "spine"


def hand_axes(bones: dict, side: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit vectors of a hand (MakeHuman side ``L`` or ``R``) at bind: toward the thumb (radial),
    from the wrist to the middle finger's knuckle (along), and out of the back of the hand (dorsal)."""
    across = bones[f"finger2-1.{side}"]["head"] - bones[f"finger5-1.{side}"]["head"]
    along = bones[f"finger3-1.{side}"]["head"] - bones[f"wrist.{side}"]["head"]
    along = along / np.linalg.norm(along)
    dorsal = np.cross(across * (1.0 if side == "L" else -1.0), along)
    dorsal /= np.linalg.norm(dorsal)
    return np.cross(along, dorsal) * (1.0 if side == "L" else -1.0), along, dorsal


def thumb_base(bones: dict, side: str) -> dict:
    """The inserted thumb base bone of a hand (see ``THUMB_BASE``)."""
    radial, along, dorsal = hand_axes(bones, side)
    tail = bones[f"finger1-1.{side}"]["head"]
    direction = np.array(THUMB_BASE_DIRECTION) @ np.stack([radial, along, dorsal])
    head = tail - THUMB_BASE_LENGTH * direction / np.linalg.norm(direction)
    return {"parent": f"wrist.{side}", "head": head, "tail": tail, "roll": 0.0}


#: Where the original's single upper-arm and forearm bones end, in MakeHuman's (split) arm.
LIMB_END = {"humerus": "lowerarm01", "radius": "wrist"}


def embr_frame(embr: str, ours: str, skeleton, bones: dict, index: dict) -> np.ndarray:
    """C for joint ``ours``: the rotation from its own frame to the original's convention
    (R_embr = R_ours · C). The convention, read from the original Amber rig: +Y along the bone
    toward the child (for the upper arm and forearm: toward the elbow and the wrist); the spine, neck
    and head have +Z forward and +X to the character's left; the
    head ends and eyes look along +Y with +Z up; along the arms and fingers +Z is the back of the hand
    (so the default NORMAL, −Z, is the palm normal), up along the clavicles and hip bones; the legs have +Z
    outward; the root has +Y up, +X forward and +Z to the character's right. The hand's +Y runs from
    the wrist to the middle finger's knuckle (the original's hand bone; MakeHuman's wrist bone points
    some 20° toward the palm), so NORMAL:Yaxis is along the palm and the fingers' frames agree with it."""
    world = skeleton.rest_world()[1][index[ours]]
    bone = bones[ours]
    y = bone["tail"] - bone["head"]
    y = y / np.linalg.norm(y)
    side = 1.0 if ours.endswith(".L") else -1.0
    kind = _kind(embr)
    if kind == "spine":
        hint = np.array([0.0, -1.0, 0.0])
    elif kind == "root":  # the original's root: +Y up, +X forward, +Z to the right
        y, hint = np.array([0.0, 0.0, 1.0]), np.array([-1.0, 0.0, 0.0])
    elif kind in ("forward", "clavicle", "hip"):
        hint = np.array([0.0, 0.0, 1.0])
    elif kind == "leg":
        hint = np.array([side, 0.0, 0.0])
    else:
        radial, along, dorsal = hand_axes(bones, ours.split(".")[-1])
        if embr[1:] == "hand":  # the original's hand bone runs from the wrist to the knuckles
            y = along
        elif embr[1:] in LIMB_END:  # the original's upper arm and forearm are one bone each: +Y to the
            end = bones[f"{LIMB_END[embr[1:]]}.{ours.split('.')[-1]}"]["head"] - bone["head"]  # next joint, so
            y = end / np.linalg.norm(end)  # a twist about it does not move that joint (MakeHuman's are split)
        hint = dorsal if kind == "arm" else (dorsal + radial)
    z = hint - np.dot(hint, y) * y
    z /= np.linalg.norm(z)
    frame = np.stack([np.cross(y, z), y, z], axis=1)
    return quaternion.multiply(quaternion.conjugate(world), quaternion.from_matrix(frame))


# -- mesh ---------------------------------------------------------------------------------------------

FACE_UNITS = (
    "browDownLeft browDownRight browInnerUp browOuterUpLeft browOuterUpRight cheekPuff cheekSquintLeft "
    "cheekSquintRight eyeBlinkLeft eyeBlinkRight eyeLookDownLeft eyeLookDownRight eyeLookInLeft eyeLookInRight "
    "eyeLookOutLeft eyeLookOutRight eyeLookUpLeft eyeLookUpRight eyeSquintLeft eyeSquintRight eyeWideLeft "
    "eyeWideRight jawForward jawLeft jawOpen jawRight mouthClose mouthDimpleLeft mouthDimpleRight mouthFrownLeft "
    "mouthFrownRight mouthFunnel mouthLeft mouthLowerDownLeft mouthLowerDownRight mouthPressLeft mouthPressRight "
    "mouthPucker mouthRight mouthRollLower mouthRollUpper mouthShrugLower mouthShrugUpper mouthSmileLeft "
    "mouthSmileRight mouthStretchLeft mouthStretchRight mouthUpperUpLeft mouthUpperUpRight noseSneerLeft "
    "noseSneerRight tongueOut"
).split()
EXPRESSION_UNITS = (
    "eye-left-closure eye-left-opened-up eye-left-slit eye-right-closure eye-right-opened-up eye-right-slit "
    "eyebrows-left-down eyebrows-left-extern-up eyebrows-left-inner-up eyebrows-left-up eyebrows-right-down "
    "eyebrows-right-extern-up eyebrows-right-inner-up eyebrows-right-up mouth-compression mouth-corner-puller "
    "mouth-depression-retraction mouth-depression mouth-elevation mouth-eversion mouth-open mouth-parling "
    "mouth-part-later mouth-protusion mouth-pursing mouth-retraction mouth-upward-retraction neck-platysma "
    "nose-compression nose-depression nose-left-dilatation nose-left-elevation nose-right-dilatation "
    "nose-right-elevation"
).split()

MATERIAL_OF_GROUP = {
    "body": "skin",
    "helper-upper-teeth": "teeth",
    "helper-lower-teeth": "teeth",
    "helper-tongue": "tongue",
    "helper-l-eyelashes-1": "lashes",
    "helper-l-eyelashes-2": "lashes",
    "helper-r-eyelashes-1": "lashes",
    "helper-r-eyelashes-2": "lashes",
}
MATERIALS = {
    "skin": {"color": (1.0, 1.0, 1.0, 1.0), "roughness": 0.55},
    "eyes": {"color": (1.0, 1.0, 1.0, 1.0), "roughness": 0.15},
    "teeth": {"color": (0.93, 0.91, 0.85, 1.0), "roughness": 0.3},
    "tongue": {"color": (0.78, 0.40, 0.42, 1.0), "roughness": 0.45},
    "lashes": {"color": (0.09, 0.06, 0.05, 1.0), "roughness": 0.8},
}
SKIN = (0.87, 0.68, 0.57)
LIPS = (0.72, 0.38, 0.38)
NAILS = (0.95, 0.78, 0.74)
BROWS = (0.23, 0.15, 0.10)
HAIR = (0.20, 0.13, 0.08)
#: Hairline height above the eyes (metres) from the nape (behind) through the ears to the forehead.
HAIRLINE = (-0.075, 0.0, 0.03, 0.05, 0.056)
SHIRT = (0.20, 0.34, 0.52)
TROUSERS = (0.17, 0.17, 0.20)
SHOES = (0.10, 0.08, 0.07)
SCLERA = (0.95, 0.93, 0.91)
IRIS = (0.36, 0.24, 0.14)
IRIS_ANGLE, PUPIL_ANGLE = 0.50, 0.18  # radians from the eye's axis
BROW = {"shift": 0.004, "height": 0.021, "arch": 0.004, "taper": 0.004, "half_length": 0.024, "thickness": 0.0045}
CHEEK = {"out": 0.012, "forward": 0.010, "down": 0.030, "size": np.array([0.017, 0.02, 0.016])}

CLOTH_BONES = {
    "shirt": (
        "spine01 spine02 spine03 spine04 clavicle.L clavicle.R shoulder01.L shoulder01.R upperarm01.L "
        "upperarm01.R upperarm02.L upperarm02.R breast.L breast.R"
    ).split(),
    "trousers": (
        "root spine05 pelvis.L pelvis.R upperleg01.L upperleg01.R upperleg02.L upperleg02.R "
        "lowerleg01.L lowerleg01.R lowerleg02.L lowerleg02.R"
    ).split(),
    "shoes": [
        f"{b}.{s}"
        for s in "LR"
        for b in (
            "foot",
            "toe1-1",
            "toe1-2",
            "toe2-1",
            "toe2-2",
            "toe2-3",
            "toe3-1",
            "toe3-2",
            "toe3-3",
            "toe4-1",
            "toe4-2",
            "toe4-3",
            "toe5-1",
            "toe5-2",
            "toe5-3",
        )
    ],
}
UPPER_ARM_BONES = ["upperarm01.L", "upperarm01.R", "upperarm02.L", "upperarm02.R"]
SLEEVE_END_Z = 0.38  # sleeves stop above the elbow (bind pose height)
INSPIRE_BONES = ["spine01", "spine02", "spine03", "breast.L", "breast.R"]
SHOULDER_BONES = ["clavicle.L", "clavicle.R", "shoulder01.L", "shoulder01.R"]
FACE_BONES = {"head", "jaw", "neck01", "neck02", "neck03"}
FACE_BONE_PREFIXES = (
    "levator",
    "oris",
    "orbicularis",
    "risorius",
    "temporalis",
    "oculi",
    "special",
    "masseter",
    "mentalis",
    "platysma",
    "zygomatic",
    "depressor",
    "tongue",
)

# -- configuration ----------------------------------------------------------------------------------------

#: Logical morphs (the original's names) as mixes of the face units and expression units.
MORPHS = {
    "ExpSmileClosed": {
        "mouthSmileLeft": 0.85,
        "mouthSmileRight": 0.85,
        "cheekSquintLeft": 0.4,
        "cheekSquintRight": 0.4,
        "eyeSquintLeft": 0.15,
        "eyeSquintRight": 0.15,
    },
    "ExpSmileOpen": {
        "mouthSmileLeft": 0.9,
        "mouthSmileRight": 0.9,
        "jawOpen": 0.25,
        "mouthUpperUpLeft": 0.3,
        "mouthUpperUpRight": 0.3,
        "cheekSquintLeft": 0.45,
        "cheekSquintRight": 0.45,
        "eyeSquintLeft": 0.2,
        "eyeSquintRight": 0.2,
    },
    "ExpAnger": {
        "browDownLeft": 1.0,
        "browDownRight": 1.0,
        "eyeSquintLeft": 0.4,
        "eyeSquintRight": 0.4,
        "noseSneerLeft": 0.5,
        "noseSneerRight": 0.5,
        "mouthFrownLeft": 0.4,
        "mouthFrownRight": 0.4,
        "mouthPressLeft": 0.35,
        "mouthPressRight": 0.35,
    },
    "ExpDisgust": {
        "noseSneerLeft": 0.9,
        "noseSneerRight": 0.9,
        "mouthUpperUpLeft": 0.6,
        "mouthUpperUpRight": 0.6,
        "browDownLeft": 0.5,
        "browDownRight": 0.5,
        "mouthFrownLeft": 0.3,
        "mouthFrownRight": 0.3,
        "cheekSquintLeft": 0.3,
        "cheekSquintRight": 0.3,
    },
    "ExpFear": {
        "browInnerUp": 1.0,
        "browOuterUpLeft": 0.4,
        "browOuterUpRight": 0.4,
        "eyeWideLeft": 0.8,
        "eyeWideRight": 0.8,
        "mouthStretchLeft": 0.6,
        "mouthStretchRight": 0.6,
        "jawOpen": 0.15,
    },
    "ExpSad": {
        "browInnerUp": 0.85,
        "mouthFrownLeft": 0.7,
        "mouthFrownRight": 0.7,
        "mouthShrugLower": 0.3,
        "mouthPressLeft": 0.2,
        "mouthPressRight": 0.2,
        "eyeSquintLeft": 0.1,
        "eyeSquintRight": 0.1,
    },
    "ExpSurprise": {
        "browInnerUp": 0.8,
        "browOuterUpLeft": 0.9,
        "browOuterUpRight": 0.9,
        "eyeWideLeft": 0.9,
        "eyeWideRight": 0.9,
        "jawOpen": 0.45,
    },
    "ModBlinkLeft": {"eyeBlinkLeft": 1.0},
    "ModBlinkRight": {"eyeBlinkRight": 1.0},
    "ModEyeSquintLeft": {"eyeSquintLeft": 1.0},
    "ModEyeSquintRight": {"eyeSquintRight": 1.0},
    "ModBrowUpLeft": {"browOuterUpLeft": 0.8, "eyebrows-left-inner-up": 0.6},
    "ModBrowUpRight": {"browOuterUpRight": 0.8, "eyebrows-right-inner-up": 0.6},
    "ModBrowDownLeft": {"browDownLeft": 1.0},
    "ModBrowDownRight": {"browDownRight": 1.0},
    "ModBrowInLeft": {"browDownLeft": 0.5, "eyebrows-left-down": 0.4, "noseSneerLeft": 0.1},
    "ModBrowInRight": {"browDownRight": 0.5, "eyebrows-right-down": 0.4, "noseSneerRight": 0.1},
    "ModLookDown": {"eyeLookDownLeft": 1.0, "eyeLookDownRight": 1.0},
    "ModLookUp": {"eyeLookUpLeft": 1.0, "eyeLookUpRight": 1.0},
    "ModLookLeft": {"eyeLookOutLeft": 1.0, "eyeLookInRight": 1.0},
    "ModLookRight": {"eyeLookInLeft": 1.0, "eyeLookOutRight": 1.0},
    # visemes
    "Phonaah": {"jawOpen": 0.6, "mouthLowerDownLeft": 0.2, "mouthLowerDownRight": 0.2},
    "Phonbigaah": {
        "jawOpen": 0.85,
        "mouthStretchLeft": 0.2,
        "mouthStretchRight": 0.2,
        "mouthLowerDownLeft": 0.3,
        "mouthLowerDownRight": 0.3,
    },
    "PhonB,M,P": {"mouthClose": 0.4, "mouthPressLeft": 0.4, "mouthPressRight": 0.4},
    "Phonch,J,sh": {"mouthFunnel": 0.5, "jawOpen": 0.2, "mouthUpperUpLeft": 0.1, "mouthUpperUpRight": 0.1},
    "PhonD,S,T": {"jawOpen": 0.15, "mouthStretchLeft": 0.25, "mouthStretchRight": 0.25},
    "Phonee": {
        "jawOpen": 0.2,
        "mouthStretchLeft": 0.45,
        "mouthStretchRight": 0.45,
        "mouthSmileLeft": 0.2,
        "mouthSmileRight": 0.2,
    },
    "Phoneh": {"jawOpen": 0.3, "mouthStretchLeft": 0.3, "mouthStretchRight": 0.3},
    "PhonF,V": {"mouthRollLower": 0.6, "mouthUpperUpLeft": 0.2, "mouthUpperUpRight": 0.2, "jawOpen": 0.1},
    "Phoni": {"jawOpen": 0.2, "mouthStretchLeft": 0.4, "mouthStretchRight": 0.4},
    "PhonK": {"jawOpen": 0.25, "mouthStretchLeft": 0.1, "mouthStretchRight": 0.1},
    "PhonN": {"jawOpen": 0.2, "mouthStretchLeft": 0.1, "mouthStretchRight": 0.1},
    "Phonoh": {"jawOpen": 0.4, "mouthFunnel": 0.6},
    "Phonooh,Q": {"mouthPucker": 0.8, "jawOpen": 0.15},
    "PhonR": {"mouthPucker": 0.4, "jawOpen": 0.2},
    "Phonth": {"tongueOut": 0.3, "jawOpen": 0.15},
    "PhonW": {"mouthPucker": 0.9, "mouthFunnel": 0.3, "jawOpen": 0.1},
}

#: Joint groups (the original's names and members) with limits in degrees, relative to the neutral
#: rest pose, about each joint's EMBR-convention axes: (lower, upper, gain) per axis.
# Left arm, hanging: +X (forward) raises the arm sideways / the clavicle up and flexes the wrist,
# −Z raises the arm forward and bends the elbow, Y twists. The right arm mirrors: X kept, Y and Z negated.
_ARM = {
    "clavicle": {"X": (-10, 30, 0.05), "Y": (-5, 5, 0.02), "Z": (-15, 15, 0.05)},
    "humerus": {"X": (-30, 170, 0.05), "Y": (-90, 90, 0.05), "Z": (-170, 50, 0.05)},
    "radius": {"Y": (-80, 80, 0.1), "Z": (-150, 8, 0.08)},
    "hand": {"X": (-70, 70, 1.0), "Y": (-30, 30, 1.0), "Z": (-30, 30, 1.0)},
}
# Spine and head: +X bends forward (nods down), Y turns, Z tilts sideways.
_SPINE = {"X": (-10, 15, 0.02), "Y": (-15, 15, 0.1), "Z": (-10, 10, 0.02)}
_HEAD = {"X": (-35, 45, 0.02), "Y": (-70, 70, 0.04), "Z": (-35, 35, 0.04)}
_NECK = {"X": (-20, 25, 0.004), "Y": (-40, 40, 0.004), "Z": (-25, 25, 0.004)}
_EYE = {"X": (-25, 25, 0.01), "Z": (-35, 35, 0.01)}
_FINGERS = [f"{n}{j}" for n in range(1, 6) for j in ("Cp", "Mcp", "Prox", "Dist")]
# Left leg (the right mirrors Y and Z): +X is forward, +Z outward; +Z swings the leg back (the knee
# bends with +Z), +X lifts it sideways, Y twists.
_LEG = {
    "femur": {"X": (-25, 45, 0.05), "Y": (-40, 40, 0.05), "Z": (-120, 30, 0.05)},
    "tibia": {"Y": (-10, 10, 0.05), "Z": (-2, 150, 0.05)},
    "foot": {"X": (-20, 20, 0.5), "Y": (-15, 15, 0.5), "Z": (-45, 30, 0.5)},
}
# Groups whose solver is not the original's default for their kind (embr:solver on the group).
SOLVER_OF_GROUP = {"lleg": "analytic-leg", "rleg": "analytic-leg"}


def _groups() -> list[tuple[str, str | None, list[tuple[str, dict]]]]:
    head = [("head", _HEAD), ("headDir", {}), ("headEnd", {})]
    groups = [
        ("leye", "left", [("leye", _EYE), ("leyeEnd", {})]),
        ("reye", "right", [("reye", _EYE), ("reyeEnd", {})]),
        ("head", None, head),
        ("headNeck", None, [("neck", _NECK)] + head),
        (
            "headThorax",
            None,
            [("spine3", {"Y": (-10, 10, 0.002)}), ("spine4", {"Y": (-10, 10, 0.003)}), ("neck", _NECK)] + head,
        ),
        (
            "headAbdomen",
            None,
            [
                ("spine1", {"X": (-6, 6, 0.001), "Z": (-6, 6, 0.001)}),
                ("spine2", {"Y": (-8, 8, 0.002)}),
                ("spine3", {"Y": (-10, 10, 0.002)}),
                ("spine4", {"Y": (-10, 10, 0.003)}),
                ("neck", _NECK),
            ]
            + head,
        ),
        ("shoulders", None, [("lclavicle", {}), ("rclavicle", {})]),
        ("spine", None, [(f"spine{i}", _SPINE) for i in range(1, 5)]),
        ("upperBodyNoArms", None, [(f"spine{i}", {}) for i in range(1, 5)]),
        ("lhand", "left", [(f"{f}.Left", {}) for f in _FINGERS]),
        ("rhand", "right", [(f"{f}.Right", {}) for f in _FINGERS]),
    ]
    for side, name in (("right", "rarm"), ("left", "larm")):
        s = name[0]
        groups.append((name, side, [(f"{s}{part}", _mirrored(limits, side)) for part, limits in _ARM.items()]))
    for side in ("left", "right"):
        groups.append(
            (
                f"{side[0]}leg",
                side,
                [(f"{part}.{side.title()}", _mirrored(limits, side)) for part, limits in _LEG.items()],
            )
        )
    return groups


def _mirrored(limits: dict, side: str) -> dict:
    """A left side's limits for ``side``: the right mirrors the Y and Z rotations."""
    if side == "left":
        return limits
    return {a: (-hi, -lo, g) if a in "YZ" else (lo, hi, g) for a, (lo, hi, g) in limits.items()}


#: The lips' centres where they meet (the midline vertices of the upper lip's lower edge and of
#: the lower lip's upper edge on the built mesh: 1.5 mm apart at rest, 34.5 mm per unit of
#: jawOpen), for tools and for the tests that measure the mouth's opening.
LANDMARKS = {"upperLip": 521, "lowerLip": 701}


def configuration(frames: dict[str, np.ndarray], mesh_morphs: set[str]) -> str:
    """The default character's configuration file."""
    lines = [
        '<?xml version="1.0" encoding="utf-8"?>',
        "<!-- The default character of EMBR for Python. Written by characters/default/builder/build.py;",
        "     edit the builder's tables, not this file. -->",
        '<characters xmlns:embr="urn:embr-python:character:1">',
        '  <character name="default">',
        "    <upVector>Z</upVector>",
        '    <embr:avatar file="default.glb"/>',
        '    <embr:rest pose="neutral"/>',
        *(f'    <embr:landmark name="{name}" vertex="{vertex}"/>' for name, vertex in LANDMARKS.items()),
    ]
    for embr, ours in ALIASES.items():
        q = frames[embr]
        lines.append(f'    <embr:alias name="{embr}" joint="{ours}" frame="{" ".join(f"{v:.6f}" for v in q)}"/>')
    lines += ["    <kinematics>", "      <jointGroups>"]
    for name, side, joints in _groups():
        sym = f' sym="{side}"' if side else ""
        solver = f' embr:solver="{SOLVER_OF_GROUP[name]}"' if name in SOLVER_OF_GROUP else ""
        lines.append(f'        <jointGroup id="{name}"{sym}{solver}>')
        lines.append("          <joints>")
        for joint, limits in joints:
            if not limits:
                lines.append(f'            <joint id="{joint}"/>')
                continue
            lines.append(f'            <joint id="{joint}">')
            lines.append("              <DOFS>")
            for axis, (lo, hi, gain) in limits.items():
                lines.append(
                    f'                <DOF axis="{axis}axis" lowerLimit="{lo}" upperLimit="{hi}" gain="{gain}"/>'
                )
            lines.append("              </DOFS>")
            lines.append("            </joint>")
        lines.append("          </joints>")
        lines.append("        </jointGroup>")
    lines += [
        "      </jointGroups>",
        "      <kinematicProperties>",
        '        <HALStructure ref="rarm"/>',
        '        <HALStructure ref="larm"/>',
        '        <iterativeIKStructure ref="spine"/>',
        '        <swivel ref="rarm"/>',
        '        <swivel ref="larm"/>',
        "      </kinematicProperties>",
        "    </kinematics>",
    ]
    for name, mix in MORPHS.items():
        missing = set(mix) - mesh_morphs
        if missing:
            raise SystemExit(f"morph {name} mixes unknown mesh morphs {sorted(missing)}")
        lines.append(f'    <embr:morph name="{name}" min="0" max="{DEFAULT_MORPH_MAXIMUM:g}">')
        lines += [f'      <embr:mix morph="{m}" weight="{w}"/>' for m, w in mix.items()]
        lines.append("    </embr:morph>")
    lines.append(
        f'    <embr:morph name="inspire" min="0" max="{DEFAULT_MORPH_MAXIMUM:g}"><embr:mix morph="inspire" '
        'weight="1"/></embr:morph>'
    )
    lines += [
        "    <shaders>",
        "      <shaderParameters>",
        '        <shaderParameter name="blushing" initialValue="0.0" embr:min="0" embr:max="1" embr:region="cheeks"/>',
        '        <shaderParameter name="paling" initialValue="0.0" embr:min="0" embr:max="1" embr:region="face"/>',
        "      </shaderParameters>",
        "    </shaders>",
        "    <behaviors>",
        "      <autonomousParameters>",
    ]
    for name, value in (
        ("breathingFrequency", 0.35),
        ("breathingAmplitude", 0.1),
        ("blinkIntensity", 1.0),
        ("blinkProbability", 4000.0),
        ("idleIntensity", 1.0),
        ("startleIntensity", 1.0),
    ):
        lines.append(f'        <autonomousParameter name="{name}" initialValue="{value}"/>')
    lines += [
        "      </autonomousParameters>",
        "      <!-- event-based: a startle when the event 'startle' fires (Engine.trigger, a FEEDBACK_ID) -->",
        '      <autonomousBehavior name="startle" type="event" frequency="startle" embr:duration="1200">',
        '        <actuatorMorphAnimation value="startleIntensity">',
        *(
            f'          <morphKey name="{morph}" relativeKey="{at}" value="{value}"/>'
            for morph, keys in (
                ("ExpSurprise", ((0.0, 0.0), (0.1, 1.0), (0.45, 0.7), (1.0, 0.0))),
                ("inspire", ((0.0, 0.0), (0.15, 0.8), (1.0, 0.0))),
            )
            for at, value in keys
        ),
        "        </actuatorMorphAnimation>",
        "      </autonomousBehavior>",
        "    </behaviors>",
        '    <embr:compound name="breathing">',
        '      <embr:sequential><embr:clip name="inspire"/><embr:reverse><embr:clip name="inspire"/>'
        "</embr:reverse></embr:sequential>",
        "    </embr:compound>",
        '    <embr:setting name="spatial_scale" value="0.8"/>',
        "  </character>",
        "</characters>",
        "",
    ]
    return "\n".join(lines)
