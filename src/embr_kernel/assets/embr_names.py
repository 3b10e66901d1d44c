"""The names the original EMBR scripts and engine use, for checking a character.

``REQUIRED`` must resolve on a character for the original scripts (and the
engine's look-at and arm IK) to run at all; ``USED`` are further names real
scripts use: a script naming one the character lacks is rejected, not the
character.
"""

from __future__ import annotations

import re

REQUIRED = {
    "joint": (
        "rhand",
        "lhand",
        "rhumerus",
        "lhumerus",
        "rradius",
        "lradius",
        "rclavicle",
        "lclavicle",
        "head",
        "headEnd",
        "neck",
        "spine1",
        "spine4",
        "leye",
        "reye",
        "leyeEnd",
        "reyeEnd",
    ),
    "body group": (
        "rarm",
        "larm",
        "rhand",
        "lhand",
        "headNeck",
        "eyes",
        "spine",
        "headThorax",
        "headAbdomen",
        "head",
        "all",
    ),
}

USED = {
    "joint": tuple(f"{n}{p}.{s}" for s in ("Left", "Right") for n in range(1, 6) for p in ("Cp", "Mcp", "Prox", "Dist"))
    + ("root", "spine2", "spine3", "headDir"),
    "morph": (
        "ExpSmileClosed",
        "ExpSmileOpen",
        "ExpAnger",
        "ExpDisgust",
        "ExpFear",
        "ExpSad",
        "ModBlinkLeft",
        "ModBlinkRight",
        "ModEyeSquintLeft",
        "ModEyeSquintRight",
        "ModBrowUpLeft",
        "ModBrowUpRight",
        "ModBrowDownLeft",
        "ModBrowDownRight",
        "ModBrowInLeft",
        "ModBrowInRight",
        "ModLookDown",
        "inspire",
        "Phonoh",
        "Phonbigaah",
        "Phonaah",
        "PhonW",
        "Phonch,J,sh",
        "PhonB,M,P",
        "Phoneh",
        "PhonD,S,T",
        "Phonee",
        "Phonth",
        "Phonooh,Q",
        "PhonN",
        "Phoni",
        "PhonF,V",
        "PhonK",
        "PhonR",
    ),
    "shader parameter": ("blushing",),
    "autonomous parameter": ("breathingFrequency", "breathingAmplitude", "blinkIntensity", "blinkProbability"),
    "pose": (
        "hands_open-relaxed",
        "hands_open-straight",
        "hands_open-spread",
        "hands_fist",
        "hands_index",
        "hands_purse",
        "hands_claw",
        "hands_ring",
        "hands_thumbUp",
        "default",
        "joy",
        "fear",
        "shy",
        "shame2",
    ),
    "clip": ("idle2", "idle3", "idle4", "idle6", "poseNeutral"),
}


def missing_names(character) -> dict[str, dict[str, list[str]]]:
    """``{"required": {kind: [names]}, "used": {kind: [names]}}`` the character lacks."""
    have = {
        "joint": lambda n: _has(character.joint, n),
        "body group": lambda n: n in character.groups,
        "morph": lambda n: n in character.layout.morph_names,
        "shader parameter": lambda n: n in character.layout.shader_names,
        "autonomous parameter": lambda n: n in character.layout.autonomous_names,
        "pose": lambda n: n in character.poses,
        "clip": lambda n: n in character.clips,
    }
    return {
        level: {kind: [n for n in names if not have[kind](n)] for kind, names in table.items()}
        for level, table in (("required", REQUIRED), ("used", USED))
    }


def _has(lookup, name: str) -> bool:
    try:
        lookup(name)
        return True
    except LookupError:
        return False


#: The morph channels of the original Amber and Alfonse (their front-end registered these and
#: ``inspire``): what a skeleton-only configuration that declares no morph accepts, so that the
#: original scripts run on the original rig.
ORIGINAL_MORPHS = tuple(
    (
        "ExpSmileClosed ExpAnger ExpDisgust ExpFear ExpSad ExpSurprise ExpSmileOpen ModBlinkLeft "
        "ModBlinkRight ModBrowDownLeft ModBrowDownRight ModBrowInLeft ModBrowInRight ModBrowUpLeft "
        "ModBrowUpRight ModEarsOut ModEyeSquintLeft ModEyeSquintRight ModLookDown ModLookLeft ModLookRight "
        "ModLookUp Phonaah PhonB,M,P Phonbigaah Phonch,J,sh PhonD,S,T Phonee Phoneh PhonF,V Phoni PhonK PhonN "
        "Phonoh Phonooh,Q PhonR Phonth PhonW inspire"
    ).split()
)
#: The shader parameter of the original Amber, for a skeleton-only configuration that declares none.
ORIGINAL_SHADERS = ("blushing",)

_LEGACY_FINGER = re.compile(r"^([lr])([1-5])(Mcp|Prox|Dist)$")


def legacy_name(name: str) -> str | None:
    """The 71-joint Amber name for a finger joint of the older rig (``l1Mcp`` → ``1Mcp.Left``)."""
    match = _LEGACY_FINGER.match(name)
    if match is None:
        return None
    side, finger, part = match.groups()
    return f"{finger}{part}.{'Left' if side == 'l' else 'Right'}"
