"""Linear-blend skinning and morph targets on the CPU (for renderers without
GPU skinning, and for tests). The moderngl renderer does the same in its
vertex shader."""

from __future__ import annotations

import numpy as np

from embr_kernel.core.character import Character, Mesh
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


def mesh_morph_weights(character: Character, pose: Pose) -> np.ndarray:
    """The mesh morphs' weights for the pose's logical morph weights."""
    return pose.morph @ character.morph_matrix()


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
