"""From a character configuration (and its avatar or skeleton) to a :class:`Character`.

Every name the configuration uses is resolved here, against the avatar's (or
the BVH skeleton's) joints and the avatar's morphs; all unknown names are
reported together, each with its line and the closest valid name. A
character without a mesh (skeleton-only, like the original Amber on
poseNeutral.bvh) has the morph and shader channels its configuration
declares, or else the original Amber's.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path

import attrs
import numpy as np

from embr_kernel.assets.bvh import read_bvh
from embr_kernel.assets.embr_config import CharacterSpec, GroupSpec, LibrarySpec, read_config
from embr_kernel.assets.gltf import read_gltf
from embr_kernel.assets.retarget import clip_from_bvh, pose_from_bvh
from embr_kernel.core import animation
from embr_kernel.core.animation import Clip, Library
from embr_kernel.core.character import (
    BehaviourDefinition,
    BodyGroup,
    Character,
    DofLimits,
    KinematicChain,
    LogicalMorph,
    Mesh,
    MorphKeyAnimation,
    ShaderParameter,
    SkeletalAnimation,
)
from embr_kernel.core.errors import AssetError, did_you_mean
from embr_kernel.core.skeleton import Skeleton

_LEGACY_FINGER = re.compile(r"^([lr])([1-5])(Mcp|Prox|Dist)$")


def legacy_name(name: str) -> str | None:
    """The 71-joint Amber name for a finger joint of the older rig (``l1Mcp`` → ``1Mcp.Left``)."""
    match = _LEGACY_FINGER.match(name)
    if match is None:
        return None
    side, finger, part = match.groups()
    return f"{finger}{part}.{'Left' if side == 'l' else 'Right'}"


_SOLVER_OF = {"HALStructure": "analytic-arm", "CCDStructure": "ccd", "iterativeIKStructure": "iterative"}
_SOLVER_RANK = {"analytic-arm": 0, "analytic-leg": 1, "look-at": 2, "ccd": 3, "iterative": 4}


#: The morph channels of the original Amber and Alfonse (their front-end registered these and
#: ``inspire``): what a skeleton-only configuration that declares no morph accepts, so that the
#: original scripts run on the original rig.
ORIGINAL_MORPHS = (
    "ExpSmileClosed",
    "ExpAnger",
    "ExpDisgust",
    "ExpFear",
    "ExpSad",
    "ExpSurprise",
    "ExpSmileOpen",
    "ModBlinkLeft",
    "ModBlinkRight",
    "ModBrowDownLeft",
    "ModBrowDownRight",
    "ModBrowInLeft",
    "ModBrowInRight",
    "ModBrowUpLeft",
    "ModBrowUpRight",
    "ModEarsOut",
    "ModEyeSquintLeft",
    "ModEyeSquintRight",
    "ModLookDown",
    "ModLookLeft",
    "ModLookRight",
    "ModLookUp",
    "Phonaah",
    "PhonB,M,P",
    "Phonbigaah",
    "Phonch,J,sh",
    "PhonD,S,T",
    "Phonee",
    "Phoneh",
    "PhonF,V",
    "Phoni",
    "PhonK",
    "PhonN",
    "Phonoh",
    "Phonooh,Q",
    "PhonR",
    "Phonth",
    "PhonW",
    "inspire",
)
#: The shader parameter of the original Amber, for a skeleton-only configuration that declares none.
ORIGINAL_SHADERS = ("blushing",)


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
        spec = next((s for s in specs if s.name == name), None)
        if spec is None:
            raise AssetError(
                str(path),
                f"no character '{name}'{did_you_mean(name, [s.name for s in specs])}; "
                f"the file defines {', '.join(s.name for s in specs)}",
            )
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
    builder = _Builder(spec)
    if spec.avatar is not None:
        avatar_path, line = spec.avatar
        if not avatar_path.is_file():
            raise AssetError(spec.source, f"avatar file {avatar_path} does not exist", line)
        skeleton, mesh, warnings = read_gltf(avatar_path)
        builder.warnings.extend(warnings)
        skeleton_source = "the avatar"
    elif spec.skeleton is not None:
        skeleton = _configured_skeleton(spec)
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


def _configured_skeleton(spec: CharacterSpec) -> Skeleton:
    path, frame, line = spec.skeleton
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
            entries["poses"][file.stem] = _bvh_entry(file, file.stem, "pose", str(folder), None)
            entries["clips"][file.stem] = _bvh_entry(file, file.stem, "clip", str(folder), None)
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


def _bvh_entry(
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


class _Builder:
    def __init__(self, spec: CharacterSpec):
        self.spec = spec
        self.problems: list[tuple[int, str]] = []
        self.warnings = list(spec.warnings)
        self.skeleton_source = "the given skeleton"  # where the skeleton came from, for messages

    def problem(self, line: int, message: str) -> None:
        self.problems.append((line, message))

    def build(self, skeleton: Skeleton, mesh: Mesh | None, extra_poses, extra_clips) -> Character:
        spec = self.spec
        self.skeleton = skeleton
        aliases: dict[str, str] = {}
        frames: dict[str, np.ndarray] = {}
        for alias in spec.aliases:
            if alias.joint not in skeleton._index:
                close = did_you_mean(alias.joint, skeleton.joint_names)
                self.problem(
                    alias.line,
                    f"alias '{alias.name}' names joint '{alias.joint}', which {self.skeleton_source} lacks{close}",
                )
                continue
            aliases[alias.name] = alias.joint
            if alias.frame is not None:
                frames[alias.joint] = np.array(alias.frame) / np.linalg.norm(alias.frame)
        self.aliases = aliases

        groups = {"all": BodyGroup("all", tuple(range(len(skeleton))))}
        limits: dict[str, DofLimits] = {}
        chains: dict[str, KinematicChain] = {}
        solvers = self.solvers()
        for group in spec.groups:
            resolved = self.group(group)
            if resolved is None:
                continue
            body, limit = resolved
            groups[group.name] = body
            limits[group.name] = limit
            chain = self.chain(group, body, limit, solvers)
            if chain is not None:
                chains[group.name] = chain
        self.warn_rest_outside_limits()
        if "eyes" not in groups:
            eyes = [j for g in ("leye", "reye") if g in groups for j in groups[g].joints]
            if not eyes:
                eyes = [
                    skeleton._index[aliases.get(n, n)] for n in ("leye", "reye") if aliases.get(n, n) in skeleton._index
                ]
            if eyes:
                groups["eyes"] = BodyGroup("eyes", tuple(sorted(set(eyes))))

        morphs = self.morphs(mesh)
        shaders = self.shaders(mesh)
        autonomous = {name: value for name, value, _ in spec.autonomous}
        behaviours = self.behaviours({m.name for m in morphs}, autonomous)
        poses, clips = Library(), Library()
        character_box: list[Character] = []  # loaders run after the character exists

        def later(build):
            return lambda: build(character_box[0])

        for name, make in extra_poses.items():  # the package's own first: configured files may replace them
            poses.add(name, later(make))
        for name, make in extra_clips.items():
            clips.add(name, later(make))
        for name, path, line in spec.animations:  # the original: one name for pose and clip alike
            if not path.is_file():
                self.warnings.append(f"{spec.source}:{line}: warning: animation '{name}': {path} does not exist")
            poses.add(name, later(self.bvh_loader(path, name, "pose", line)))
            clips.add(name, later(self.bvh_loader(path, name, "clip", line)))
        for library in spec.libraries:
            self.library(library, poses if library.kind == "poses" else clips, later)
        for compound in spec.compounds:
            self.check_compound(compound.tree, clips, compound.line)
            clips.add(compound.name, later(lambda c, tree=compound.tree: _compound(tree, c)))
        rest = None
        if spec.rest_pose is not None:
            rest, line = spec.rest_pose
            if rest not in poses:
                self.problem(line, f"rest pose '{rest}' is not a stored pose{did_you_mean(rest, poses)}")
        settings = {name: value for name, value, _ in spec.settings}
        if self.problems:
            (line, message), *more = sorted(self.problems)
            raise AssetError(spec.source, message, line, more)
        character = Character(
            spec.name,
            skeleton,
            aliases,
            frames,
            groups,
            limits,
            chains,
            morphs,
            shaders,
            autonomous,
            behaviours,
            poses,
            clips,
            rest,
            mesh,
            settings,
            spec.source,
            tuple(self.warnings),
        )
        character_box.append(character)
        return character

    # -- kinematics -----------------------------------------------------------
    def joint(self, name: str, line: int, where: str) -> int | None:
        real = self.aliases.get(name, name)
        index = self.skeleton._index.get(real)
        if index is None and legacy_name(name) is not None:
            modern = legacy_name(name)
            index = self.skeleton._index.get(self.aliases.get(modern, modern))
            if index is not None:
                self.warnings.append(
                    f"{self.spec.source}:{line}: warning: '{name}' (the older Amber rig's name) read as '{modern}'"
                )
        if index is None:
            candidates = [*self.skeleton.joint_names, *self.aliases]
            self.problem(
                line,
                f"unknown joint '{name}' in {where}{did_you_mean(name, candidates)}: "
                f"{self.skeleton_source} has no such joint",
            )
        return index

    def group(self, group: GroupSpec):
        indices, lower, upper, gain, free = [], [], [], [], []
        for joint in group.joints:
            index = self.joint(joint.name, joint.line, f"joint group '{group.name}'")
            if index is None:
                continue
            lo, hi, g, f = np.zeros(3), np.zeros(3), np.ones(3), np.zeros(3, dtype=bool)
            for dof in joint.dofs:
                axis = "XYZ".index(dof.axis)
                lo[axis], hi[axis] = math.radians(dof.lower), math.radians(dof.upper)
                g[axis], f[axis] = dof.gain, True
            indices.append(index)
            lower.append(lo), upper.append(hi), gain.append(g), free.append(f)
        if len(indices) < len(group.joints):
            return None
        order = np.argsort(indices, kind="stable")
        joints = np.array(indices)[order]

        def pick(rows):
            return np.array(rows).reshape(-1, 3)[order]

        limit = DofLimits(joints, pick(lower), pick(upper), pick(gain), pick(free).astype(bool))
        return BodyGroup(group.name, tuple(int(j) for j in joints), group.side), limit

    def warn_rest_outside_limits(self) -> None:
        """One warning per character naming every DOF whose range leaves out the rest pose (0): the
        limits bound IK solutions, so such an arm is shown at rest until a key moves it into the
        range (see docs/characters.md)."""
        outside = [
            (joint.name, dof)
            for group in self.spec.groups
            for joint in group.joints
            for dof in joint.dofs
            if dof.lower > 0 or dof.upper < 0
        ]
        if not outside:
            return
        seen = list(dict.fromkeys(f"{name} {dof.axis}axis {dof.lower:g}..{dof.upper:g}°" for name, dof in outside))
        self.warnings.append(
            f"{self.spec.source}:{outside[0][1].line}: warning: character '{self.spec.name}': the limits of "
            f"{', '.join(seen)} leave out the rest pose; IK solutions keep to them and the rest pose is shown "
            f"as it is (the arm moves from it into the range when a key asks)"
        )

    def solvers(self) -> dict[str, tuple[str | None, bool]]:
        chosen: dict[str, tuple[str | None, bool]] = {}
        names = {g.name for g in self.spec.groups}
        for element, group, line in self.spec.solvers:
            if group not in names:
                self.problem(line, f"<{element} ref='{group}'> names no joint group{did_you_mean(group, names)}")
                continue
            solver, swivel = chosen.get(group, (None, False))
            if element == "swivel":
                swivel = True
            else:
                new = _SOLVER_OF[element]
                if solver is None or _SOLVER_RANK[new] < _SOLVER_RANK[solver]:
                    solver = new
            chosen[group] = (solver, swivel)
        return chosen

    def chain(self, group: GroupSpec, body: BodyGroup, limit: DofLimits, solvers) -> KinematicChain | None:
        joints = list(body.joints)
        top, bottom = joints[0], joints[-1]
        try:
            path = self.skeleton.chain(top, bottom)
        except ValueError:
            return None  # not a single chain (a hand, both clavicles): a body group only
        if not set(joints) <= set(path) or not limit.free.any():
            return None
        solver, swivel = solvers.get(group.name, (None, False))
        if group.solver is not None:
            if group.solver not in _SOLVER_RANK:
                self.problem(group.line, f"embr:solver '{group.solver}' is not one of {', '.join(_SOLVER_RANK)}")
            solver = group.solver
        if solver is None:  # the original's rules: arms analytic with swivel, eyes aim, the rest iterative
            if "arm" in group.name:
                solver, swivel = "analytic-arm", True
            elif "eye" in group.name:
                solver = "look-at"
            else:
                solver = "iterative"
        if "arm" in group.name:
            swivel = True
        full = self.path_limits(path, limit)
        return KinematicChain(group.name, tuple(path), full, solver, swivel)

    def path_limits(self, path: list[int], limit: DofLimits) -> DofLimits:
        """Limits along the whole path; joints the group does not list are locked."""
        count = len(path)
        lower, upper, gain, free = (
            np.zeros((count, 3)),
            np.zeros((count, 3)),
            np.ones((count, 3)),
            np.zeros((count, 3), dtype=bool),
        )
        for row, joint in enumerate(limit.joints):
            k = path.index(int(joint))
            lower[k], upper[k], gain[k], free[k] = limit.lower[row], limit.upper[row], limit.gain[row], limit.free[row]
        return DofLimits(np.array(path), lower, upper, gain, free)

    # -- morphs, shaders, behaviours ------------------------------------------
    def morphs(self, mesh: Mesh | None) -> tuple[LogicalMorph, ...]:
        if mesh is None and not self.spec.morphs:  # the original Amber's channels
            return tuple(LogicalMorph(name, ()) for name in ORIGINAL_MORPHS)
        mesh_names = list(mesh.morph_names) if mesh is not None else []
        index = {n: i for i, n in enumerate(mesh_names)}
        logical = []
        for morph in self.spec.morphs:
            components = []
            for mesh_morph, weight in morph.components:
                if mesh is None:
                    self.problem(
                        morph.line,
                        f"morph '{morph.name}' mixes '{mesh_morph}', but the character has "
                        "no mesh: without one, declare the channel alone (<embr:morph name=…/>)",
                    )
                elif mesh_morph not in index:
                    self.problem(
                        morph.line,
                        f"morph '{morph.name}' mixes '{mesh_morph}', which the avatar "
                        f"lacks{did_you_mean(mesh_morph, mesh_names)}",
                    )
                else:
                    components.append((index[mesh_morph], weight))
            logical.append(LogicalMorph(morph.name, tuple(components), morph.minimum, morph.maximum))
        defined = {m.name for m in logical}
        logical += [LogicalMorph(n, ((i, 1.0),)) for i, n in enumerate(mesh_names) if n not in defined]
        return tuple(logical)

    def shaders(self, mesh: Mesh | None) -> tuple[ShaderParameter, ...]:
        if mesh is None and not self.spec.shaders:  # the original Amber's
            return tuple(ShaderParameter(name) for name in ORIGINAL_SHADERS)
        masks = set(mesh.masks) if mesh is not None else set()
        result = []
        for shader in self.spec.shaders:
            if shader.region is not None and mesh is not None and shader.region not in masks:
                self.problem(
                    shader.line,
                    f"shader parameter '{shader.name}': region '{shader.region}' is not a "
                    f"mask of the avatar{did_you_mean(shader.region, masks)}",
                )
            glsl = None
            if shader.glsl is not None:
                try:
                    glsl = shader.glsl.read_text()
                except OSError as error:
                    self.problem(
                        shader.line, f"shader parameter '{shader.name}': cannot read {shader.glsl}: {error.strerror}"
                    )
            result.append(
                ShaderParameter(
                    shader.name,
                    shader.initial,
                    -math.inf if shader.minimum is None else shader.minimum,
                    math.inf if shader.maximum is None else shader.maximum,
                    shader.region,
                    glsl,
                )
            )
        return tuple(result)

    def behaviours(self, morph_names: set[str], parameters: Mapping[str, float]) -> tuple[BehaviourDefinition, ...]:
        result = []
        for b in self.spec.behaviours:
            if b.trigger != "event" and b.frequency not in parameters:
                self.problem(
                    b.line,
                    f"behaviour '{b.name}': frequency parameter '{b.frequency}' is not an "
                    f"autonomousParameter{did_you_mean(b.frequency, parameters)}",
                )
            morph = []
            for animation_spec in b.morph_animations:
                if animation_spec.weight not in parameters:
                    self.problem(
                        animation_spec.line,
                        f"behaviour '{b.name}': weight parameter "
                        f"'{animation_spec.weight}' is not an autonomousParameter"
                        f"{did_you_mean(animation_spec.weight, parameters)}",
                    )
                for key in animation_spec.keys:
                    if key.morph not in morph_names and morph_names:
                        self.problem(
                            key.line,
                            f"behaviour '{b.name}': unknown morph '{key.morph}'{did_you_mean(key.morph, morph_names)}",
                        )
                morph.append(
                    MorphKeyAnimation(
                        animation_spec.weight, tuple((k.morph, k.time, k.value) for k in animation_spec.keys)
                    )
                )
            skeletal = tuple(
                SkeletalAnimation(s.clip, s.group, s.weight, s.use_velocity) for s in b.skeletal_animations
            )
            result.append(
                BehaviourDefinition(
                    b.name,
                    b.trigger,
                    b.frequency,
                    tuple(morph),
                    skeletal,
                    None if b.duration is None else b.duration / 1000.0,
                    b.line,
                )
            )
        return tuple(result)

    # -- libraries ------------------------------------------------------------
    def bvh_loader(self, path: Path, name: str, kind: str, line: int, library: LibrarySpec | None = None):
        return _bvh_entry(path, name, kind, self.spec.source, line, library)

    def library(self, library: LibrarySpec, target: Library, later) -> None:
        kind = "pose" if library.kind == "poses" else "clip"
        if library.path.is_dir():
            files = sorted(library.path.glob("*.bvh"))
            if not files:
                self.warnings.append(f"{self.spec.source}:{library.line}: warning: no .bvh files in {library.path}")
            for file in files:
                target.add(file.stem, later(self.bvh_loader(file, file.stem, kind, library.line, library)))
        elif library.path.is_file():
            name = library.name or library.path.stem
            target.add(name, later(self.bvh_loader(library.path, name, kind, library.line, library)))
        else:
            where = f"line {library.line}" if library.line else "configured"
            self.problem(library.line, f"{library.kind} {library.path} ({where}) is neither a folder nor a file")

    def check_compound(self, tree: tuple, clips: Library, line: int) -> None:
        if tree[0] == "clip":
            if tree[1] not in clips:
                self.problem(tree[2], f"compound animation uses unknown clip '{tree[1]}'{did_you_mean(tree[1], clips)}")
        elif tree[0] == "reverse":
            self.check_compound(tree[1], clips, line)
        else:
            for child in tree[1]:
                self.check_compound(child, clips, line)


def _compound(tree: tuple, character: Character) -> Clip:
    kind = tree[0]
    if kind == "clip":
        return character.clip(tree[1])
    if kind == "reverse":
        return animation.reverse(_compound(tree[1], character))
    parts = [_compound(child, character) for child in tree[1]]
    return animation.sequential(parts) if kind == "sequential" else animation.parallel(parts)
