"""A character configuration's names resolved against its skeleton and avatar: body groups, joint
limits, kinematic chains, morphs, shaders, behaviours and libraries, every unknown name reported
together (each with its line and the closest valid name)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from embr_kernel.assets.behaviour_definitions import behaviour_definitions
from embr_kernel.assets.character_spec import CharacterSpec, GroupSpec, LibrarySpec
from embr_kernel.assets.embr_names import ORIGINAL_MORPHS, ORIGINAL_SHADERS, legacy_name
from embr_kernel.assets.library_entries import bvh_entry
from embr_kernel.core import animation
from embr_kernel.core.animation import Clip, Library, StoredPose
from embr_kernel.core.character import (
    BodyGroup,
    Character,
    DofLimits,
    KinematicChain,
    LogicalMorph,
    Mesh,
    ShaderParameter,
)
from embr_kernel.core.errors import AssetError, did_you_mean
from embr_kernel.core.skeleton import Skeleton

_SOLVER_OF = {"HALStructure": "analytic-arm", "CCDStructure": "ccd", "iterativeIKStructure": "iterative"}
_SOLVER_RANK = {"analytic-arm": 0, "analytic-leg": 1, "look-at": 2, "ccd": 3, "iterative": 4}


class CharacterBuilder:
    """Builds one :class:`Character` from its configuration, collecting every problem before it raises."""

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
        behaviours = behaviour_definitions(self.spec.behaviours, self.problem, {m.name for m in morphs}, autonomous)
        poses: Library[StoredPose] = Library()
        clips: Library[Clip] = Library()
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
        vertices = mesh.vertex_count if mesh is not None else 0
        for name, vertex, line in spec.landmarks:
            if vertex >= vertices:
                self.problem(line, f"landmark '{name}': vertex {vertex} is not in the mesh ({vertices} vertices)")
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
            landmarks={name: vertex for name, vertex, _ in spec.landmarks},
        )
        character_box.append(character)
        return character

    # -- kinematics -----------------------------------------------------------
    def joint(self, name: str, line: int, where: str) -> int | None:
        real = self.aliases.get(name, name)
        index = self.skeleton._index.get(real)
        modern = legacy_name(name)
        if index is None and modern is not None:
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
            lower.append(lo)
            upper.append(hi)
            gain.append(g)
            free.append(f)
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

    # -- libraries ------------------------------------------------------------
    def bvh_loader(self, path: Path, name: str, kind: str, line: int, library: LibrarySpec | None = None):
        return bvh_entry(path, name, kind, self.spec.source, line, library)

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
