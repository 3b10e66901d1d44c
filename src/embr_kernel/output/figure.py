"""The figure drawn for a character without a mesh: a mannequin of capsules.

Bones are capsules (their radius by role and length: a thick torso, limbs tapering toward the
hands and feet, thin fingers), joints are spheres, and the head is an ellipsoid with eyes and a
nose. The nose points along the head's look direction (``headEnd``'s EMBR +Y, the lever the
look-at solver aims) and each eye's pupil along that eye's (``leyeEnd``/``reyeEnd``), so a viewer
reads where the character looks. Everything is one :class:`~embr_kernel.core.character.Mesh`, built
once in the rest pose from a single unit capsule instanced per part and skinned rigidly (one
joint per vertex): renderers draw it on their ordinary skinning path, with no work per bone
per frame.
"""

from __future__ import annotations

import functools

import numpy as np

from embr_kernel.core import quaternion
from embr_kernel.core.character import Character, Material, Mesh, Submesh
from embr_kernel.core.conventions import FORWARD, UP

#: The materials, in drawing order: a slate mannequin, darker joints, a lighter head, the face.
MATERIALS = (
    Material("figure", (0.56, 0.62, 0.72, 1.0), roughness=0.55),
    Material("figure joints", (0.42, 0.47, 0.56, 1.0), roughness=0.55),
    Material("figure head", (0.86, 0.78, 0.70, 1.0), roughness=0.6),
    Material("figure eyes", (0.95, 0.95, 0.93, 1.0), roughness=0.3),
    Material("figure pupils", (0.05, 0.05, 0.07, 1.0), roughness=0.3),
    Material("figure nose", (0.88, 0.40, 0.22, 1.0), roughness=0.5),
)
BODY, JOINTS, HEAD, EYES, PUPILS, NOSE = range(len(MATERIALS))

#: The torso's radius as a fraction of its length (spine1 to neck).
TORSO_RADIUS = 0.16
_TORSO = ("spine1", "spine2", "spine3", "spine4", "neck")
#: The radius of the bone that ends at an EMBR-named joint, in torso radii.
BONE_RADIUS = {
    **{name: 1.0 for name in _TORSO},
    "head": 0.5,
    **{f"{s}{bone}": r for s in "lr" for bone, r in (("humerus", 0.45), ("radius", 0.45), ("hand", 0.4))},
    **{
        f"{bone}.{s}": r
        for s in ("Left", "Right")
        for bone, r in (("hip", 1.0), ("femur", 0.7), ("tibia", 0.75), ("foot", 0.6))
    },
}
#: Any other bone: this fraction of its length, within these bounds (torso radii).
LIMB_RADIUS, LIMB_BOUNDS = 0.13, (0.1, 0.8)
#: Bones beyond a hand: this fraction of their length, at most this many torso radii.
FINGER_RADIUS, FINGER_MAX = 0.25, 0.1
#: A joint's sphere: this much wider than the widest bone that meets there.
JOINT_SCALE = 1.06
#: The head, in units of the distance between the eyes: semi-axes (side, front, up), the centre
#: behind and above the eyes, the eyeballs and pupils, the nose (below the eyes, its length, radius).
HEAD_AXES, HEAD_BEHIND, HEAD_ABOVE = (1.2, 1.45, 1.65), 1.25, 0.1
EYE_RADIUS, PUPIL_RADIUS, PUPIL_AHEAD = 0.2, 0.5, 0.7  # the pupil's in eye radii
NOSE_BELOW, NOSE_LENGTH, NOSE_RADIUS = 0.5, 0.5, 0.16
#: A head without eyes: the distance between them in torso radii, and where their middle would be
#: (above the head joint, ahead of it) in that distance.
HEAD_SIZE, EYES_ABOVE, EYES_AHEAD = 0.9, 2.0, 1.4


@functools.lru_cache(maxsize=8)  # built once per character: the camera and each renderer ask
def figure_mesh(character: Character, rings: int = 6, segments: int = 16) -> Mesh:
    """The character's capsule figure, in its rest pose (``rings`` per half capsule, ``segments``
    around it)."""
    rest = character.rest_pose()
    world = character.skeleton.world_matrices(rest.rotation, rest.translation)
    head = _find(character, "head")
    torso = _torso_radius(character, world[:, :3, 3])
    parts = [_bones_and_joints(character, world[:, :3, 3], head, torso)]
    if head is not None:
        parts.append(_head(character, world, head, torso))
    origin, frame, scale, length, joint, material = (np.concatenate(a) for a in zip(*parts, strict=True))
    order = np.argsort(material, kind="stable")  # one run of triangles per material
    origin, frame, scale, length, joint, material = (a[order] for a in (origin, frame, scale, length, joint, material))

    unit, top, triangles = _capsule(rings, segments)
    local = scale[:, None, :] * unit + top[:, None] * length[:, None, None] * np.array([0.0, 0.0, 1.0])
    positions = np.einsum("nab,nvb->nva", frame, local) + origin[:, None, :]
    normals = np.einsum("nab,nvb->nva", frame, unit / scale[:, None, :])
    normals /= np.linalg.norm(normals, axis=-1, keepdims=True)
    per = len(unit)
    indices = (triangles + per * np.arange(len(origin))[:, None, None]).reshape(-1, 3)
    count = len(origin) * per
    joints = np.zeros((count, 4), np.int64)
    joints[:, 0] = np.repeat(joint, per)
    weights = np.zeros((count, 4), np.float32)
    weights[:, 0] = 1.0
    runs = np.searchsorted(material, np.arange(len(MATERIALS) + 1)) * len(triangles)
    submeshes = tuple(
        Submesh(m.name, int(runs[k]), int(runs[k + 1] - runs[k]), k)
        for k, m in enumerate(MATERIALS)
        if runs[k + 1] > runs[k]
    )
    return Mesh(
        positions.reshape(-1, 3).astype(np.float32),
        normals.reshape(-1, 3).astype(np.float32),
        indices.astype(np.uint32),
        joints,
        weights,
        np.linalg.inv(world),
        submeshes=submeshes,
        materials=MATERIALS,
        masks={"skin": np.repeat(material == HEAD, per).astype(np.float32)},
    )


def _capsule(rings: int, segments: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A unit sphere cut at its equator (the equator ring twice): its points (V, 3), which lie in
    the upper half (V,) and outward-facing triangles (T, 3). Moving the upper half up by L makes a
    capsule of length L along +Z; L = 0 leaves the sphere."""
    latitude = np.concatenate([np.linspace(-np.pi / 2, 0, rings + 1)[1:], np.linspace(0, np.pi / 2, rings + 1)[:-1]])
    longitude = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    ring = np.stack(
        [
            np.cos(latitude)[:, None] * np.cos(longitude),
            np.cos(latitude)[:, None] * np.sin(longitude),
            np.repeat(np.sin(latitude)[:, None], segments, axis=1),
        ],
        axis=-1,
    ).reshape(-1, 3)
    points = np.concatenate([[[0.0, 0.0, -1.0]], ring, [[0.0, 0.0, 1.0]]])
    top = np.concatenate([[0.0], np.repeat(np.arange(2 * rings) >= rings, segments), [1.0]])
    here, east = np.arange(segments), (np.arange(segments) + 1) % segments
    row = 1 + segments * np.arange(2 * rings - 1)[:, None]  # each ring's first point but the last ring's
    a, b = row + here, row + east
    c, d = b + segments, a + segments
    last = 1 + segments * (2 * rings - 1)
    triangles = np.concatenate(
        [
            np.stack([np.zeros(segments, int), 1 + east, 1 + here], axis=1),
            np.stack([a, b, c], axis=-1).reshape(-1, 3),
            np.stack([a, c, d], axis=-1).reshape(-1, 3),
            np.stack([last + here, last + east, np.full(segments, len(points) - 1)], axis=1),
        ]
    )
    return points, top, triangles


def _bones_and_joints(character: Character, position: np.ndarray, head: int | None, torso: float):
    """A capsule per bone (from each joint's parent, moving with the parent) and a sphere per
    joint, as wide as the widest bone there; nothing inside the head, which is drawn whole."""
    parents = character.skeleton.parents
    inside = _subtree(parents, head) if head is not None else np.zeros(len(parents), bool)
    child = np.flatnonzero(parents >= 0)
    parent = parents[child]
    axis = position[child] - position[parent]
    length = np.linalg.norm(axis, axis=1)
    keep = (length > 1e-4) & ~inside[parent]
    child, parent, axis, length = child[keep], parent[keep], axis[keep], length[keep]

    radius = np.clip(LIMB_RADIUS * length, *(np.array(LIMB_BOUNDS) * torso))
    for name, share in BONE_RADIUS.items():
        named = _find(character, name)
        if named is not None:
            radius[child == named] = share * torso
    for hand in (_find(character, "lhand"), _find(character, "rhand")):
        if hand is not None:
            fingers = _subtree(parents, hand)[parent]
            radius[fingers] = np.minimum(FINGER_RADIUS * length[fingers], FINGER_MAX * torso)

    sphere = np.full(len(parents), LIMB_BOUNDS[0] * torso)  # a joint no bone meets is still seen
    np.maximum.at(sphere, parent, radius)
    np.maximum.at(sphere, child, radius)
    joint = np.flatnonzero(~inside | (np.arange(len(parents)) == head))
    sphere = JOINT_SCALE * sphere[joint]
    return (
        np.concatenate([position[parent], position[joint]]),
        np.concatenate([_frames(axis / length[:, None]), np.tile(np.eye(3), (len(joint), 1, 1))]),
        np.concatenate([np.repeat(radius[:, None], 3, axis=1), np.repeat(sphere[:, None], 3, axis=1)]),
        np.concatenate([length, np.zeros(len(joint))]),
        np.concatenate([parent, joint]),
        np.concatenate([np.full(len(parent), BODY), np.full(len(joint), JOINTS)]),
    )


def _head(character: Character, world: np.ndarray, head: int, torso: float):
    """The head's ellipsoid (moving with ``head``), the eyeballs and pupils (with the eye joints)
    and the nose (with ``headEnd``), placed from the eyes and the head's look direction."""
    position = world[:, :3, 3]
    end = _find(character, "headEnd")
    gaze = _embr_y(character, world, end) if end is not None else FORWARD.astype(float)
    up = UP - (UP @ gaze) * gaze
    up = up / np.linalg.norm(up) if np.linalg.norm(up) > 1e-6 else np.cross(gaze, [1.0, 0.0, 0.0])
    left, right = _find(character, "leye"), _find(character, "reye")
    eyes: list[int] = []
    if left is not None and right is not None:
        eyes = [left, right]
        size = float(np.linalg.norm(position[left] - position[right]))
        middle = position[eyes].mean(axis=0)
    else:  # no eyes to measure: a head in proportion to the torso, eyes where Amber has them
        size = HEAD_SIZE * torso
        middle = position[head] + size * (EYES_ABOVE * up + EYES_AHEAD * gaze)
    frame = np.stack([np.cross(gaze, up), gaze, up], axis=1)
    parts = [
        (middle + size * (HEAD_ABOVE * up - HEAD_BEHIND * gaze), frame, size * np.array(HEAD_AXES), 0.0, head, HEAD)
    ]
    radius = EYE_RADIUS * size
    for eye, end_name in zip(eyes, ("leyeEnd", "reyeEnd"), strict=False):  # no eyes: none drawn
        looks = _find(character, end_name)
        direction = _embr_y(character, world, looks) if looks is not None else gaze
        parts += [
            (position[eye], frame, np.full(3, radius), 0.0, eye, EYES),
            (
                position[eye] + PUPIL_AHEAD * radius * direction,
                frame,
                np.full(3, PUPIL_RADIUS * radius),
                0.0,
                eye,
                PUPILS,
            ),
        ]
    parts.append(
        (
            middle - NOSE_BELOW * size * up,
            _frames(gaze[None])[0],
            np.full(3, NOSE_RADIUS * size),
            NOSE_LENGTH * size,
            end if end is not None else head,
            NOSE,
        )
    )
    return tuple(np.array(column) for column in zip(*parts, strict=True))


def _torso_radius(character: Character, position: np.ndarray) -> float:
    """From the torso's length (spine1 up to the neck) where both are named, else the height."""
    bottom, top = _find(character, "spine1"), _find(character, "neck")
    parents = character.skeleton.parents
    if bottom is not None and top is not None and _subtree(parents, bottom)[top]:
        length, joint = 0.0, top
        while joint != bottom:
            length += float(np.linalg.norm(position[joint] - position[parents[joint]]))
            joint = parents[joint]
        return TORSO_RADIUS * length
    return 0.045 * max(float(np.ptp(position[:, 2])), 0.1)


def _frames(axis: np.ndarray) -> np.ndarray:
    """Rotations (N, 3, 3) whose +Z is each unit ``axis`` (N, 3)."""
    helper = np.where(np.abs(axis[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    x = np.cross(helper, axis)
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    return np.stack([x, np.cross(axis, x), axis], axis=-1)


def _embr_y(character: Character, world: np.ndarray, joint: int) -> np.ndarray:
    """Where the joint's EMBR +Y points (for head and eye ends: where they look)."""
    direction = world[joint, :3, :3] @ quaternion.to_matrix(character.embr_frame(joint))[:, 1]
    return direction / np.linalg.norm(direction)


def _subtree(parents: np.ndarray, joint: int) -> np.ndarray:
    """Which joints are ``joint`` or below it (joints are stored parents first)."""
    inside = np.zeros(len(parents), bool)
    inside[joint] = True
    for j in range(joint + 1, len(parents)):  # once per build, not per frame
        inside[j] = parents[j] >= 0 and inside[parents[j]]
    return inside


def _find(character: Character, name: str) -> int | None:
    try:
        return character.joint(name)
    except LookupError:
        return None
