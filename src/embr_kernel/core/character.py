"""Characters: the body a script drives, and the package that provides it.

A :class:`Character` is the data the engine needs, structure-of-arrays where it
is per joint or per vertex: the skeleton, body groups (the original's joint
groups, plus the built-ins ``all`` and ``eyes``), per-group DOF limits and IK
gains, kinematic chains with the solver assigned to each, logical morphs (an
EMBR name → a weighted sum of mesh morphs), shader parameters with the mesh
region they act on, autonomous-parameter defaults and behaviour definitions,
libraries of stored poses and clips, and the skinned mesh.

Scripts use the original's names (``rhand``, ``spine4``, ``leye``, …);
:meth:`Character.joint` resolves them through the character's aliases, so a
script written for Amber runs on any character that maps those names. Each
aliased joint may carry ``embr_frames``: the fixed rotation C from the joint's
own frame to the original's joint-frame convention (local +Y along the bone
toward the child), so that R_embr = R_joint · C.

A plugin registers a :class:`CharacterPackage`; ``load`` builds the character.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Protocol, runtime_checkable

import attrs
import numpy as np

from embr_kernel.core.animation import Clip, Library, StoredPose
from embr_kernel.core.conventions import IDENTITY_QUATERNION
from embr_kernel.core.errors import UnknownNameError
from embr_kernel.core.pose import Channel, Pose, PoseLayout
from embr_kernel.core.skeleton import Skeleton

AXES = ("X", "Y", "Z")
SOLVERS = ("analytic-arm", "analytic-leg", "iterative", "ccd", "look-at")
#: The original engine's largest morph weight: a morph's maximum where its configuration gives none.
DEFAULT_MORPH_MAXIMUM = 1.51
#: The original engine's morph weight range.
DEFAULT_MORPH_RANGE = (0.0, DEFAULT_MORPH_MAXIMUM)


@runtime_checkable
class CharacterPackage(Protocol):
    name: str
    aliases: tuple[str, ...]

    def load(self, options: Mapping[str, Any] | None = None) -> Character:
        """Read the character (configuration, skeleton, mesh, libraries);
        ``options`` are its ``[characters.<name>]`` entries of embr.toml."""
        ...

    # Optional: ``builders() -> (poses, clips)``, name → function of a Character making that stored
    # pose or clip, for any character with the original's joint names. A character configured from
    # a file under a name this package answers to (the original macBuild ``Amber``) borrows the
    # ones it lacks, as the original's scripts expect them (``default``, postures, idle clips).


@attrs.frozen
class BodyGroup:
    name: str
    joints: tuple[int, ...]  # skeleton indices, parents first
    side: str | None = None  # "left" / "right" (the original's ``sym``)


@attrs.frozen(eq=False)
class DofLimits:
    """Per joint of a group and local axis X, Y, Z: rotation limits relative to
    the rest pose (radians) and the IK gain; an axis not ``free`` is locked."""

    joints: np.ndarray  # (K,) skeleton indices
    lower: np.ndarray  # (K, 3)
    upper: np.ndarray  # (K, 3)
    gain: np.ndarray  # (K, 3)
    free: np.ndarray  # (K, 3) bool


@attrs.frozen(eq=False)
class KinematicChain:
    """An IK chain over a body group: joints from its top to the end effector."""

    group: str
    joints: tuple[int, ...]
    limits: DofLimits
    solver: str  # one of SOLVERS
    swivel: bool = False

    @property
    def end_effector(self) -> int:
        return self.joints[-1]


@attrs.frozen
class LogicalMorph:
    """An EMBR morph name: a weighted sum of mesh morphs, with its weight range."""

    name: str
    components: tuple[tuple[int, float], ...]  # (mesh morph index, weight)
    minimum: float = DEFAULT_MORPH_RANGE[0]
    maximum: float = DEFAULT_MORPH_RANGE[1]


@attrs.frozen
class ShaderParameter:
    name: str
    default: float = 0.0
    minimum: float = 0.0
    maximum: float = 1.0
    #: Name of the per-vertex mask (``Mesh.masks``) the effect is confined to, or None for the whole skin.
    region: str | None = None
    #: The character's own effect: GLSL on ``colour``, ``value`` and ``mask`` (see embr_kernel.output.shading).
    glsl: str | None = None


@attrs.frozen
class MorphKeyAnimation:
    """Configuration behaviour part: keyed morph weights over the cycle (0..1),
    scaled by the autonomous parameter ``weight``."""

    weight: str
    keys: tuple[tuple[str, float, float], ...]  # (morph, relative time, value)


@attrs.frozen
class SkeletalAnimation:
    clip: str
    group: str
    weight: str
    use_velocity: bool = False


@attrs.frozen
class BehaviourDefinition:
    """An autonomous behaviour defined by the character configuration."""

    name: str
    trigger: str  # "periodic", "random" or "event"
    frequency: str  # the autonomous parameter: Hz (periodic), max gap in ms (random), event name (event)
    morph_animations: tuple[MorphKeyAnimation, ...] = ()
    skeletal_animations: tuple[SkeletalAnimation, ...] = ()
    duration: float | None = None  # seconds one run of an event behaviour lasts (None: its clips', or 1 s)
    line: int = 0


@attrs.frozen
class Material:
    name: str
    base_color: tuple[float, float, float, float] = (0.8, 0.8, 0.8, 1.0)
    texture: np.ndarray | None = attrs.field(default=None, eq=False)  # (H, W, 4) uint8
    roughness: float = 0.6


@attrs.frozen
class Submesh:
    """A run of ``Mesh.indices`` drawn with one material."""

    name: str
    start: int  # first triangle
    count: int  # triangles
    material: int


@attrs.frozen(eq=False)
class Mesh:
    """A skinned mesh in agent space, in its bind pose."""

    positions: np.ndarray  # (V, 3) float32
    normals: np.ndarray  # (V, 3) float32
    indices: np.ndarray  # (T, 3) uint32
    joints: np.ndarray  # (V, 4) skeleton indices
    weights: np.ndarray  # (V, 4), rows sum to 1
    inverse_bind: np.ndarray  # (J, 4, 4): agent space → joint space at bind
    uvs: np.ndarray | None = None  # (V, 2)
    colors: np.ndarray | None = None  # (V, 4) float32 vertex colours
    morph_names: tuple[str, ...] = ()
    morph_deltas: np.ndarray = attrs.field(factory=lambda: np.zeros((0, 0, 3), np.float32))  # (M, V, 3)
    submeshes: tuple[Submesh, ...] = ()
    materials: tuple[Material, ...] = ()
    masks: Mapping[str, np.ndarray] = attrs.field(factory=dict)  # name → (V,) in [0, 1]

    @property
    def vertex_count(self) -> int:
        return len(self.positions)


@attrs.frozen(eq=False)
class Character:
    name: str
    skeleton: Skeleton
    joint_aliases: Mapping[str, str] = attrs.field(factory=dict)  # EMBR name → joint name
    embr_frames: Mapping[str, np.ndarray] = attrs.field(factory=dict)  # joint name → C (x, y, z, w)
    groups: Mapping[str, BodyGroup] = attrs.field(factory=dict)
    limits: Mapping[str, DofLimits] = attrs.field(factory=dict)  # by group
    chains: Mapping[str, KinematicChain] = attrs.field(factory=dict)
    morphs: tuple[LogicalMorph, ...] = ()
    shaders: tuple[ShaderParameter, ...] = ()
    autonomous_defaults: Mapping[str, float] = attrs.field(factory=dict)
    behaviours: tuple[BehaviourDefinition, ...] = ()
    poses: Library[StoredPose] = attrs.field(factory=Library)
    clips: Library[Clip] = attrs.field(factory=Library)
    #: The stored pose the engine returns to (a neutral standing pose), or None for the bind pose.
    rest_pose_name: str | None = None
    mesh: Mesh | None = None
    #: Scalar settings, e.g. ``spatial_scale`` for expressivity (paper's Scale_morph).
    settings: Mapping[str, float] = attrs.field(factory=dict)
    source: str = ""
    #: What loading adapted or could not find (located), for ``embr character check``.
    warnings: tuple[str, ...] = ()
    #: EMBR's visemes on this face: viseme → {morph: weight} (empty: found from the morph names,
    #: :func:`embr_kernel.core.visemes.viseme_map`).
    visemes: Mapping[str, Mapping[str, float]] = attrs.field(factory=dict)
    #: Named vertices of its mesh (``<embr:landmark>``), e.g. ``upperLip``/``lowerLip``, the
    #: centres of the lips where they meet, by which tools and tests measure the face.
    landmarks: Mapping[str, int] = attrs.field(factory=dict)
    layout: PoseLayout = attrs.field(init=False)

    def __attrs_post_init__(self) -> None:
        object.__setattr__(
            self,
            "layout",
            PoseLayout(
                self.skeleton.joint_names,
                [m.name for m in self.morphs],
                [s.name for s in self.shaders],
                list(self.autonomous_defaults),
            ),
        )

    # -- names ----------------------------------------------------------------
    def joint(self, name: str) -> int:
        """The skeleton index of a joint, by its own or its EMBR name."""
        real = self.joint_aliases.get(name, name)
        if real in self.skeleton._index:
            return self.skeleton._index[real]
        raise UnknownNameError("joint", name, [*self.skeleton.joint_names, *self.joint_aliases])

    def joint_name(self, name: str) -> str:
        return self.skeleton.joint_names[self.joint(name)]

    def group(self, name: str) -> BodyGroup:
        try:
            return self.groups[name]
        except KeyError:
            raise UnknownNameError("body group", name, self.groups) from None

    def morph(self, name: str) -> int:
        return int(self.layout.indices(Channel.MORPH, [name])[0])

    def pose(self, name: str) -> StoredPose:
        try:
            return self.poses[name]
        except KeyError:
            raise UnknownNameError("pose", name, self.poses) from None

    def clip(self, name: str) -> Clip:
        try:
            return self.clips[name]
        except KeyError:
            raise UnknownNameError("clip", name, self.clips) from None

    def embr_frame(self, joint: int) -> np.ndarray:
        """C for ``joint``: R_embr = R_joint · C (identity unless configured)."""
        return self.embr_frames.get(self.skeleton.joint_names[joint], IDENTITY_QUATERNION)

    # -- poses ----------------------------------------------------------------
    def bind_pose(self) -> Pose:
        pose = Pose.rest(
            self.layout,
            self.skeleton.rest_translation,
            {
                Channel.SHADER: {s.name: s.default for s in self.shaders},
                Channel.AUTONOMOUS: dict(self.autonomous_defaults),
            },
        )
        pose.rotation[:] = self.skeleton.rest_rotation
        return pose

    def rest_pose(self) -> Pose:
        """The pose the engine starts from and returns to."""
        pose = self.bind_pose()
        if self.rest_pose_name is not None:
            self.apply(pose, self.pose(self.rest_pose_name))
        return pose

    def reference_rotation(self, name: str) -> np.ndarray:
        """Local rotations of a reference pose for retargeting: ``bind`` (the
        avatar's bind pose), or a stored pose applied over the rest pose."""
        if name == "bind":
            return self.skeleton.rest_rotation.copy()
        rotation = self.rest_pose().rotation
        self.apply_to(rotation, self.pose(name))
        return rotation

    def apply(self, pose: Pose, stored: StoredPose, joints: Sequence[int] | None = None) -> None:
        """Write ``stored``'s rotations into ``pose`` (only ``joints`` if given)."""
        self.apply_to(pose.rotation, stored, joints)

    def apply_to(self, rotation: np.ndarray, stored: StoredPose, joints: Sequence[int] | None = None) -> None:
        """Write ``stored``'s rotations into a (J, 4) array of local rotations."""
        indices = self.skeleton.indices(stored.joint_names)
        values = stored.rotation
        if joints is not None:
            keep = np.isin(indices, joints)
            indices, values = indices[keep], values[keep]
        rotation[indices] = values

    # -- morphs ---------------------------------------------------------------
    def morph_matrix(self) -> np.ndarray:
        """(logical morphs, mesh morphs): mesh weights = logical weights @ this."""
        mesh_count = len(self.mesh.morph_names) if self.mesh is not None else 0
        matrix = np.zeros((len(self.morphs), mesh_count))
        for row, morph in enumerate(self.morphs):
            for column, weight in morph.components:
                matrix[row, column] += weight
        return matrix

    def describe(self) -> dict[str, Any]:
        """A JSON-ready summary, for ``embr character info``."""
        return {
            "name": self.name,
            "source": self.source,
            "joints": list(self.skeleton.joint_names),
            "joint_aliases": dict(self.joint_aliases),
            "groups": {n: [self.skeleton.joint_names[j] for j in g.joints] for n, g in self.groups.items()},
            "chains": {
                n: {"joints": [self.skeleton.joint_names[j] for j in c.joints], "solver": c.solver, "swivel": c.swivel}
                for n, c in self.chains.items()
            },
            "morphs": {
                m.name: {
                    "range": [m.minimum, m.maximum],
                    "components": {self.mesh.morph_names[i]: w for i, w in m.components}
                    if self.mesh is not None
                    else {},
                }
                for m in self.morphs
            },
            "mesh_morphs": list(self.mesh.morph_names) if self.mesh is not None else [],
            "shaders": {
                s.name: {"default": s.default, "range": [s.minimum, s.maximum], "region": s.region}
                for s in self.shaders
            },
            "autonomous_parameters": dict(self.autonomous_defaults),
            "behaviours": [b.name for b in self.behaviours],
            "poses": list(self.poses),
            "clips": list(self.clips),
            "rest_pose": self.rest_pose_name,
            "mesh": None
            if self.mesh is None
            else {
                "vertices": self.mesh.vertex_count,
                "triangles": len(self.mesh.indices),
                "materials": [m.name for m in self.mesh.materials],
                "masks": sorted(self.mesh.masks),
                "landmarks": dict(self.landmarks),
            },
        }
