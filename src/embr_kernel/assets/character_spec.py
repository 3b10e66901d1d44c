"""What a character configuration says, as read (names unresolved, each with its line): the
reader (:mod:`embr_kernel.assets.embr_config`) makes these; the builder
(:mod:`embr_kernel.assets.character_builder`) resolves them against a skeleton and an avatar."""

from __future__ import annotations

from pathlib import Path

import attrs


@attrs.frozen
class DofSpec:
    axis: str  # "X", "Y" or "Z"
    lower: float  # degrees, relative to rest
    upper: float
    gain: float
    line: int


@attrs.frozen
class GroupJointSpec:
    name: str
    dofs: tuple[DofSpec, ...]
    line: int


@attrs.frozen
class GroupSpec:
    name: str
    side: str | None
    joints: tuple[GroupJointSpec, ...]
    solver: str | None
    line: int


@attrs.frozen
class ShaderSpec:
    name: str
    initial: float
    minimum: float | None
    maximum: float | None
    region: str | None
    line: int
    glsl: Path | None = None


@attrs.frozen
class MorphKeySpec:
    morph: str
    time: float
    value: float
    line: int


@attrs.frozen
class MorphAnimationSpec:
    weight: str
    keys: tuple[MorphKeySpec, ...]
    line: int


@attrs.frozen
class SkeletalAnimationSpec:
    clip: str
    group: str
    use_velocity: bool
    weight: str
    line: int


@attrs.frozen
class BehaviourSpec:
    name: str
    trigger: str
    frequency: str
    morph_animations: tuple[MorphAnimationSpec, ...]
    skeletal_animations: tuple[SkeletalAnimationSpec, ...]
    line: int
    duration: float | None = None  # embr:duration, ms: how long one run of an event behaviour lasts


@attrs.frozen
class CorrelationSpec:
    target: tuple[str, str, float, float]  # joint, type, min, max
    source: tuple[str, str, float, float]
    line: int


@attrs.frozen
class AliasSpec:
    name: str
    joint: str
    frame: tuple[float, float, float, float] | None
    line: int


@attrs.frozen
class MorphSpec:
    name: str
    components: tuple[tuple[str, float], ...]
    minimum: float
    maximum: float
    line: int


@attrs.frozen
class LibrarySpec:
    kind: str  # "poses" or "clips"
    path: Path  # a directory of BVH files, or one file
    name: str | None  # for a single file
    frames: str  # "embr": the source skeleton follows the original's joint frames; "rest": its rest pose matches ours
    scale: float
    mapping: tuple[tuple[str, str], ...]
    line: int
    up: str = "Z"  # the source's up axis: "Z" (EMBR, Blender) or "Y" (most mocap)
    reference: str | None = None  # frames="rest": the character's stored pose matching the source's rest pose


@attrs.frozen
class CompoundSpec:
    name: str
    tree: tuple  # ("clip", name) | ("sequential"|"parallel", (children…)) | ("reverse", child)
    line: int


@attrs.frozen
class CharacterSpec:
    name: str
    source: str
    line: int
    up: str = "Z"
    groups: tuple[GroupSpec, ...] = ()
    solvers: tuple[tuple[str, str, int], ...] = ()  # (element, group, line)
    animations: tuple[tuple[str, Path, int], ...] = ()
    shaders: tuple[ShaderSpec, ...] = ()
    autonomous: tuple[tuple[str, float, int], ...] = ()
    behaviours: tuple[BehaviourSpec, ...] = ()
    correlations: tuple[CorrelationSpec, ...] = ()
    avatar: tuple[Path, int] | None = None
    skeleton: tuple[Path, int, int] | None = None  # (BVH file, frame, line): the rest pose without an avatar
    aliases: tuple[AliasSpec, ...] = ()
    morphs: tuple[MorphSpec, ...] = ()
    libraries: tuple[LibrarySpec, ...] = ()
    compounds: tuple[CompoundSpec, ...] = ()
    rest_pose: tuple[str, int] | None = None
    settings: tuple[tuple[str, float, int], ...] = ()
    landmarks: tuple[tuple[str, int, int], ...] = ()  # (name, mesh vertex, line)
    warnings: tuple[str, ...] = ()
