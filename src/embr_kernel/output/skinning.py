"""Linear-blend skinning and morph targets on the CPU (for renderers without
GPU skinning, and for tests). The moderngl renderer does the same in its
vertex shader."""

from __future__ import annotations

import numpy as np

from embr_kernel.core.character import Character, Mesh
from embr_kernel.core.face import FaceUnits
from embr_kernel.core.pose import Pose


def joint_matrices(
    character: Character, pose: Pose, placement: np.ndarray | None = None, mesh: Mesh | None = None
) -> np.ndarray:
    """(J, 4, 4): bind space → world, per joint (FK · inverse bind; then the placement), for
    ``mesh`` (default: the character's own)."""
    mesh = mesh if mesh is not None else character.mesh
    if mesh is None:
        raise ValueError(f"character '{character.name}' has no mesh to skin")
    world = character.skeleton.world_matrices(pose.rotation, pose.translation)
    matrices = world @ mesh.inverse_bind
    return matrices if placement is None else placement @ matrices


class MeshWeights:
    """A character's logical morph weights → its mesh morphs' weights: each logical morph's mix
    added, then the face's units kept in their ranges (:class:`embr_kernel.core.face.FaceUnits`)."""

    def __init__(self, character: Character):
        self.matrix = character.morph_matrix()
        self.units = FaceUnits(character.mesh.morph_names if character.mesh is not None else ())

    def __call__(self, morph: np.ndarray) -> np.ndarray:
        return self.units(morph @ self.matrix) if len(morph) else np.zeros(self.matrix.shape[1])


def mesh_morph_weights(character: Character, pose: Pose) -> np.ndarray:
    """The mesh morphs' weights for the pose's logical morph weights (:class:`MeshWeights`)."""
    return MeshWeights(character)(pose.morph)


def skin(mesh: Mesh, matrices: np.ndarray, morph_weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Deformed positions and normals (V, 3) in world space."""
    positions = mesh.positions.astype(np.float64)
    active = np.flatnonzero(np.abs(morph_weights) > 1e-6)
    if len(active):
        positions = positions + np.tensordot(morph_weights[active], mesh.morph_deltas[active], axes=1)
    blended = np.einsum("vk,vkab->vab", mesh.weights, matrices[mesh.joints])  # (V, 4, 4)
    world = np.einsum("vab,vb->va", blended[:, :3, :3], positions) + blended[:, :3, 3]
    normals = np.einsum("vab,vb->va", blended[:, :3, :3], mesh.normals)
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    return world, normals


def landmarks(character: Character, poses: list[Pose], names: list[str]) -> np.ndarray:
    """(len(poses), len(names), 3): the named landmark vertices (``Character.landmarks``) skinned
    and morphed at each pose, in agent space (metres); only those vertices are computed."""
    mesh = character.mesh
    missing = [n for n in names if n not in character.landmarks]
    if mesh is None or missing:
        raise ValueError(f"character '{character.name}' names no landmark {', '.join(missing) or ', '.join(names)}")
    vertices = np.array([character.landmarks[n] for n in names])
    weights = MeshWeights(character)
    found = np.empty((len(poses), len(names), 3))
    for f, pose in enumerate(poses):
        matrices = joint_matrices(character, pose)[mesh.joints[vertices]]  # (N, 4, 4, 4)
        morphed = mesh.positions[vertices] + np.tensordot(weights(pose.morph), mesh.morph_deltas[:, vertices], axes=1)
        blended = np.einsum("nk,nkab->nab", mesh.weights[vertices], matrices)
        found[f] = np.einsum("nab,nb->na", blended[:, :3, :3], morphed) + blended[:, :3, 3]
    return found
