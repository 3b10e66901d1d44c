"""Poses and clips added to a character's libraries after it is built: a folder of BVH files
(``--poses``), or builders borrowed from an installed character package; each is built on first use
for the character it was added to."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from pathlib import Path

import attrs

from embr_kernel.assets.bvh import read_bvh
from embr_kernel.assets.character_spec import LibrarySpec
from embr_kernel.assets.retarget import clip_from_bvh, pose_from_bvh
from embr_kernel.core.animation import Library
from embr_kernel.core.character import Character
from embr_kernel.core.errors import AssetError


def with_bvh_folders(character: Character, folders: Iterable[Path]) -> Character:
    """``character`` with every BVH file of ``folders`` added both as a stored pose and as a clip
    under its name, in the original's joint frames (``frames="embr"``); a file replaces an entry
    of that name. The original's ``hands_*`` shapes and postures, on any rig."""
    folders = [Path(f) for f in folders]
    if not folders:
        return character
    entries: dict[str, dict[str, Callable[[Character], object]]] = {"poses": {}, "clips": {}}
    for folder in folders:
        if not folder.is_dir():
            raise AssetError(str(folder), "not a folder (expected a folder of BVH files for --poses)")
        files = sorted(folder.glob("*.bvh"))
        if not files:
            raise AssetError(str(folder), "the folder holds no .bvh files")
        for file in files:
            entries["poses"][file.stem] = bvh_entry(file, file.stem, "pose", str(folder), None)
            entries["clips"][file.stem] = bvh_entry(file, file.stem, "clip", str(folder), None)
    return _with_entries(character, entries, replace=True)


def with_builders(
    character: Character,
    poses: Mapping[str, Callable[[Character], object]],
    clips: Mapping[str, Callable[[Character], object]],
) -> Character:
    """``character`` with the stored poses and clips of ``poses`` / ``clips`` (name → builder of a
    character) that it lacks, built on first use for this character."""
    return _with_entries(character, {"poses": poses, "clips": clips}, replace=False)


def _with_entries(
    character: Character, entries: Mapping[str, Mapping[str, Callable[[Character], object]]], replace: bool
) -> Character:
    """``character`` with library entries (``"poses"`` / ``"clips"`` → name → builder of a
    character) built on first use for the new character; ``replace``: an entry replaces one of its
    name, else only names the character lacks are added."""
    box: list[Character] = []
    libraries = {}
    for kind, builders in entries.items():
        own = getattr(character, kind)
        library = Library({n: (lambda n=n, own=own: own[n]) for n in own})
        for name, build in builders.items():
            if replace or name not in own:
                library.add(name, lambda build=build: build(box[0]))
        libraries[kind] = library
    result = attrs.evolve(character, **libraries)
    box.append(result)
    return result


def bvh_entry(
    path: Path, name: str, kind: str, source: str, line: int | None, library: LibrarySpec | None = None
) -> Callable[[Character], object]:
    """The loader of one pose or clip from a BVH file, retargeted when first used."""
    frames, up, scale = (library.frames, library.up, library.scale) if library else ("embr", "Z", 1.0)
    mapping = dict(library.mapping) if library else {}
    reference_name = library.reference if library else None

    def load(character: Character):
        if not path.is_file():
            raise AssetError(source, f"{kind} '{name}': {path} does not exist", line)
        bvh = read_bvh(path, scale)
        # the rest pose itself is retargeted over the bind pose, every other entry over the rest pose
        base = character.bind_pose().rotation if name == character.rest_pose_name else None
        reference = character.reference_rotation(reference_name) if reference_name is not None else None
        convert = pose_from_bvh if kind == "pose" else clip_from_bvh
        return convert(bvh, character, name, mapping, frames, up, base=base, reference=reference)

    return load
