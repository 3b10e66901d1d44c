"""Poses and clips added to a character's libraries after it is built: a folder of BVH files
(``--poses``), or builders borrowed from an installed character package; each is built on first use
for the character it was added to."""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Literal, TypeVar, overload

import attrs

from embr_kernel.assets.bvh import read_bvh
from embr_kernel.assets.character_spec import LibrarySpec
from embr_kernel.assets.retarget import clip_from_bvh, pose_from_bvh
from embr_kernel.core.animation import Clip, Library, StoredPose
from embr_kernel.core.character import Character
from embr_kernel.core.errors import AssetError

T = TypeVar("T")


def with_bvh_folders(character: Character, folders: Iterable[Path]) -> Character:
    """``character`` with every BVH file of ``folders`` added both as a stored pose and as a clip
    under its name, in the original's joint frames (``frames="embr"``); a file replaces an entry
    of that name. The original's ``hands_*`` shapes and postures, on any rig."""
    folders = [Path(f) for f in folders]
    if not folders:
        return character
    poses: dict[str, Callable[[Character], StoredPose]] = {}
    clips: dict[str, Callable[[Character], Clip]] = {}
    for folder in folders:
        if not folder.is_dir():
            raise AssetError(str(folder), "not a folder (expected a folder of BVH files for --poses)")
        files = sorted(folder.glob("*.bvh"))
        if not files:
            raise AssetError(str(folder), "the folder holds no .bvh files")
        for file in files:
            poses[file.stem] = bvh_entry(file, file.stem, "pose", str(folder), None)
            clips[file.stem] = bvh_entry(file, file.stem, "clip", str(folder), None)
    return _with_entries(character, poses, clips, replace=True)


def with_builders(
    character: Character,
    poses: Mapping[str, Callable[[Character], StoredPose]],
    clips: Mapping[str, Callable[[Character], Clip]],
) -> Character:
    """``character`` with the stored poses and clips of ``poses`` / ``clips`` (name → builder of a
    character) that it lacks, built on first use for this character."""
    return _with_entries(character, poses, clips, replace=False)


def _with_entries(
    character: Character,
    poses: Mapping[str, Callable[[Character], StoredPose]],
    clips: Mapping[str, Callable[[Character], Clip]],
    replace: bool,
) -> Character:
    """``character`` with library entries (name → builder of a character) built on first use for
    the new character; ``replace``: an entry replaces one of its name, else only names the
    character lacks are added."""
    box: list[Character] = []  # the new character, once it exists
    result = attrs.evolve(
        character,
        poses=_extended(character.poses, poses, box, replace),
        clips=_extended(character.clips, clips, box, replace),
    )
    box.append(result)
    return result


def _extended(
    own: Library[T], builders: Mapping[str, Callable[[Character], T]], box: list[Character], replace: bool
) -> Library[T]:
    """``own``'s entries (taken from it on first use, so loading nothing now) and ``builders``'."""
    library = Library({n: functools.partial(own.__getitem__, n) for n in own})
    for name, build in builders.items():
        if replace or name not in own:
            library.add(name, functools.partial(_build, build, box))
    return library


def _build(build: Callable[[Character], T], box: list[Character]) -> T:
    return build(box[0])


@overload
def bvh_entry(
    path: Path, name: str, kind: Literal["pose"], source: str, line: int | None, library: LibrarySpec | None = None
) -> Callable[[Character], StoredPose]: ...
@overload
def bvh_entry(
    path: Path, name: str, kind: Literal["clip"], source: str, line: int | None, library: LibrarySpec | None = None
) -> Callable[[Character], Clip]: ...
@overload
def bvh_entry(
    path: Path, name: str, kind: str, source: str, line: int | None, library: LibrarySpec | None = None
) -> Callable[[Character], StoredPose | Clip]: ...


def bvh_entry(
    path: Path, name: str, kind: str, source: str, line: int | None, library: LibrarySpec | None = None
) -> Callable[[Character], StoredPose | Clip]:
    """The loader of one pose or clip from a BVH file, retargeted when first used."""
    frames, up, scale = (library.frames, library.up, library.scale) if library else ("embr", "Z", 1.0)
    mapping = dict(library.mapping) if library else {}
    reference_name = library.reference if library else None

    def load(character: Character) -> StoredPose | Clip:
        if not path.is_file():
            raise AssetError(source, f"{kind} '{name}': {path} does not exist", line)
        bvh = read_bvh(path, scale)
        # the rest pose itself is retargeted over the bind pose, every other entry over the rest pose
        base = character.bind_pose().rotation if name == character.rest_pose_name else None
        reference = character.reference_rotation(reference_name) if reference_name is not None else None
        convert = pose_from_bvh if kind == "pose" else clip_from_bvh
        return convert(bvh, character, name, mapping, frames, up, base=base, reference=reference)

    return load
