"""Retargeting poses and clips from another skeleton onto a character.

Rotations are transferred in world (agent) space, joint by joint, through a
fixed offset A per mapped joint: ``R_target = R_source · A``; joints the
mapping leaves out keep the character's reference pose. Two ways to know A:

``frames="embr"``
    The source follows the original EMBR joint-frame convention (the Amber
    / Alfonse / Max BVH files: local +Y along the bone toward the child), so
    A = C⁻¹ with C the character's ``embr_frames`` entry. Each skeleton's rest
    pose may differ (an A-pose hand shape lands right on a T- or A-pose avatar).
``frames="rest"``
    The source's zero-rotation rest pose and the character's reference pose
    are the same posture (e.g. both T-poses, as most mocap), so
    A = (source rest)⁻¹ · (target reference).

``up="Y"`` says the source's world is Y up and faces +Z (most mocap), and
converts it into agent space first.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np

from embr_kernel.assets.bvh import Bvh
from embr_kernel.assets.gltf import GLTF_TO_AGENT
from embr_kernel.core import quaternion
from embr_kernel.core.animation import Clip, StoredPose
from embr_kernel.core.character import Character
from embr_kernel.core.skeleton import Skeleton

_Y_UP = quaternion.from_matrix(GLTF_TO_AGENT)


def joint_mapping(
    source: Skeleton, character: Character, explicit: Mapping[str, str] | Iterable[tuple[str, str]] = ()
) -> dict[int, int]:
    """Source joint index → character joint index: ``explicit`` pairs first
    (source name → EMBR or joint name), then every source joint whose name is
    an EMBR alias or a joint of the character."""
    pairs = dict(explicit)
    mapping: dict[int, int] = {}
    for s, name in enumerate(source.joint_names):
        target = pairs.get(name, name)
        try:
            t = character.joint(target)
        except LookupError:
            if name in pairs:
                raise
            continue
        if t not in mapping.values():
            mapping[s] = t
    return mapping


def retarget(
    source: Skeleton,
    rotation: np.ndarray,
    character: Character,
    mapping: Mapping[int, int],
    frames: str = "embr",
    up: str = "Z",
    base: np.ndarray | None = None,
    reference: np.ndarray | None = None,
) -> np.ndarray:
    """Character local rotations (F, J, 4) for source local rotations
    (F, Js, 4). Unmapped character joints keep ``base`` (default: the
    character's rest pose); with ``frames="rest"``, ``reference`` is the
    character's pose matching the source's rest pose (default: ``base``)."""
    source_world = source.world(rotation)[1]
    if up == "Y":
        source_world = quaternion.multiply(_Y_UP, source_world)
    if base is None:
        base = character.rest_pose().rotation
    reference_world = character.skeleton.world(base if reference is None else reference)[1]
    if frames == "embr":
        offset = {t: quaternion.conjugate(character.embr_frame(t)) for t in mapping.values()}
    elif frames == "rest":
        rest_world = source.world(source.rest_rotation)[1]
        if up == "Y":
            rest_world = quaternion.multiply(_Y_UP, rest_world)
        offset = {
            t: quaternion.multiply(quaternion.conjugate(rest_world[s]), reference_world[t]) for s, t in mapping.items()
        }
    else:
        raise ValueError(f"frames must be 'embr' or 'rest', got {frames!r}")
    by_target = {t: s for s, t in mapping.items()}
    skeleton = character.skeleton
    frames_count = rotation.shape[0]
    world = np.empty((frames_count, len(skeleton), 4))
    local = np.empty_like(world)
    for j in range(len(skeleton)):  # offline conversion: a loop over joints is fine here
        parent = skeleton.parents[j]
        if j in by_target:
            world[:, j] = quaternion.multiply(source_world[:, by_target[j]], offset[j])
            local[:, j] = (
                world[:, j] if parent < 0 else quaternion.multiply(quaternion.conjugate(world[:, parent]), world[:, j])
            )
        else:
            local[:, j] = base[j]
            world[:, j] = local[:, j] if parent < 0 else quaternion.multiply(world[:, parent], local[:, j])
    return quaternion.normalize(local)


def pose_from_bvh(
    bvh: Bvh,
    character: Character,
    name: str,
    explicit: Mapping[str, str] | Iterable[tuple[str, str]] = (),
    frames: str = "embr",
    up: str = "Z",
    frame: int = 0,
    base: np.ndarray | None = None,
    reference: np.ndarray | None = None,
) -> StoredPose:
    """One frame of ``bvh`` as a stored pose of the character's mapped joints."""
    source = bvh.skeleton()
    mapping = joint_mapping(source, character, explicit)
    local = retarget(source, bvh.local_rotation()[frame : frame + 1], character, mapping, frames, up, base, reference)[
        0
    ]
    targets = sorted(mapping.values())
    return StoredPose(name, [character.skeleton.joint_names[t] for t in targets], local[targets], bvh.source)


def clip_from_bvh(
    bvh: Bvh,
    character: Character,
    name: str,
    explicit: Mapping[str, str] | Iterable[tuple[str, str]] = (),
    frames: str = "embr",
    up: str = "Z",
    base: np.ndarray | None = None,
    reference: np.ndarray | None = None,
) -> Clip:
    """All frames of ``bvh`` as a clip of the character's mapped joints, with
    the root's displacement (relative to the first frame) in agent space."""
    source = bvh.skeleton()
    mapping = joint_mapping(source, character, explicit)
    local = retarget(source, bvh.local_rotation(), character, mapping, frames, up, base, reference)
    targets = sorted(mapping.values())
    translation = np.broadcast_to(
        character.skeleton.rest_translation[targets], (bvh.frame_count, len(targets), 3)
    ).copy()
    for column, t in enumerate(targets):
        s = next(s for s, tt in mapping.items() if tt == t)
        if character.skeleton.parents[t] < 0 and source.parents[s] < 0:
            moved = bvh.local_translation()[:, s] - bvh.local_translation()[0, s]
            translation[:, column] += moved @ (GLTF_TO_AGENT.T if up == "Y" else np.eye(3))
    return Clip(
        name,
        np.arange(bvh.frame_count) * bvh.frame_time,
        [character.skeleton.joint_names[t] for t in targets],
        local[:, targets],
        translation,
        source=bvh.source,
    )
