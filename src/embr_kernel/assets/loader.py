"""From a character configuration (and its avatar or skeleton) to a :class:`Character`.

Every name the configuration uses is resolved here, against the avatar's (or
the BVH skeleton's) joints and the avatar's morphs; all unknown names are
reported together, each with its line and the closest valid name. A
character without a mesh (skeleton-only, like the original Amber on
poseNeutral.bvh) has the morph and shader channels its configuration
declares, or else the original Amber's.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from pathlib import Path

import attrs

from embr_kernel.assets.bvh import read_bvh
from embr_kernel.assets.character_builder import CharacterBuilder
from embr_kernel.assets.character_spec import CharacterSpec, LibrarySpec
from embr_kernel.assets.embr_config import read_config
from embr_kernel.assets.gltf import read_gltf
from embr_kernel.core.character import Character, Mesh
from embr_kernel.core.errors import AssetError, did_you_mean
from embr_kernel.core.skeleton import Skeleton


def is_configuration(reference: str) -> bool:
    """Whether a ``--character`` value names a configuration file rather than an installed character."""
    return reference.lower().endswith(".xml") or Path(reference).is_file()


def load_character(
    path: str | Path,
    name: str | None = None,
    skeleton: Skeleton | None = None,
    extra_poses: Mapping[str, Callable[[Character], object]] | None = None,
    extra_clips: Mapping[str, Callable[[Character], object]] | None = None,
    libraries: Iterable[tuple[str, Path]] = (),
    skeleton_source: str = "the given skeleton",
) -> Character:
    """The character ``name`` (default: the first) of configuration ``path``.

    Its avatar (``<embr:avatar>``) gives skeleton and mesh, ``<embr:skeleton>`` a skeleton only;
    with neither, pass ``skeleton`` (e.g. the original Amber's, ``read_skeleton("poseNeutral.bvh")``),
    which ``skeleton_source`` names in errors.
    ``extra_poses`` / ``extra_clips`` add library entries built from the
    character (a character package's own poses); ``libraries`` adds BVH
    folders or files, ``("poses" | "clips", path)``, in the original's joint frames."""
    specs = read_config(path)
    if name is None:
        spec = specs[0]
    else:
        found = next((s for s in specs if s.name == name), None)
        if found is None:
            raise AssetError(
                str(path),
                f"no character '{name}'{did_you_mean(name, [s.name for s in specs])}; "
                f"the file defines {', '.join(s.name for s in specs)}",
            )
        spec = found
    added = tuple(LibrarySpec(kind, Path(folder), None, "embr", 1.0, (), 0) for kind, folder in libraries)
    if added:
        spec = attrs.evolve(spec, libraries=spec.libraries + added)
    return build_character(
        spec, skeleton, extra_poses=extra_poses, extra_clips=extra_clips, skeleton_source=skeleton_source
    )


def build_character(
    spec: CharacterSpec,
    skeleton: Skeleton | None = None,
    mesh: Mesh | None = None,
    extra_poses=None,
    extra_clips=None,
    skeleton_source: str = "the given skeleton",
) -> Character:
    """The character of ``spec``: on its avatar, its ``<embr:skeleton>``, or else ``skeleton``."""
    builder = CharacterBuilder(spec)
    if spec.avatar is not None:
        avatar_path, line = spec.avatar
        if not avatar_path.is_file():
            raise AssetError(spec.source, f"avatar file {avatar_path} does not exist", line)
        skeleton, mesh, warnings = read_gltf(avatar_path)
        builder.warnings.extend(warnings)
        skeleton_source = "the avatar"
    elif spec.skeleton is not None:
        skeleton = _configured_skeleton(spec, spec.skeleton)
        skeleton_source = f"the skeleton of {spec.skeleton[0].name}"
    elif skeleton is None:
        raise AssetError(
            spec.source,
            f"character '{spec.name}' has no <embr:avatar> or <embr:skeleton> and no "
            "skeleton was given (--skeleton FILE.bvh[:FRAME])",
            spec.line,
        )
    builder.skeleton_source = skeleton_source
    return builder.build(skeleton, mesh, extra_poses or {}, extra_clips or {})


def _configured_skeleton(spec: CharacterSpec, configured: tuple[Path, int, int]) -> Skeleton:
    """The rest pose of ``spec``'s ``<embr:skeleton>`` (``configured``: its file, frame and line)."""
    path, frame, line = configured
    if not path.is_file():
        raise AssetError(spec.source, f"skeleton file {path} does not exist", line)
    bvh = read_bvh(path)
    if frame >= bvh.frame_count:
        raise AssetError(
            spec.source,
            f'<embr:skeleton frame="{frame}">: {path.name} has {bvh.frame_count} '
            f"frame{'s' if bvh.frame_count != 1 else ''} (0 to {bvh.frame_count - 1})",
            line,
        )
    return bvh.skeleton(frame)
