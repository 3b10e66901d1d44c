"""glTF 2.0 avatars (GLB or .gltf): skin, joint hierarchy, morph targets,
materials and base-colour textures, read into and written from agent space.

glTF is Y up with the asset facing +Z (its left is +X); agent space is Z up,
facing −Y, left +X. :data:`GLTF_TO_AGENT` is the one rotation between them
(+90° about X), applied here and nowhere else.

Per-vertex masks (e.g. the cheek region of the ``blushing`` shader) travel as
application-specific vertex attributes ``_MASK_<NAME>`` (float, 0..1).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pygltflib

from embr_kernel.assets.gltf_buffers import GltfBuffers
from embr_kernel.core import quaternion
from embr_kernel.core.character import Material, Mesh, Submesh
from embr_kernel.core.errors import AssetError, shown
from embr_kernel.core.skeleton import Skeleton

GLTF_TO_AGENT = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
AGENT_TO_GLTF = GLTF_TO_AGENT.T
#: The same rotation as a homogeneous 4x4 matrix.
GLTF_TO_AGENT_4X4 = np.eye(4)
GLTF_TO_AGENT_4X4[:3, :3] = GLTF_TO_AGENT


def read_gltf(path: str | Path) -> tuple[Skeleton, Mesh, list[str]]:
    """The skeleton of the first skin, every mesh it deforms merged into one
    :class:`Mesh`, and warnings about what was adapted."""
    path = Path(path)
    source = str(path)
    _check_document(path, source)
    try:
        gltf = pygltflib.GLTF2().load(str(path))
    except Exception as error:  # pygltflib raises many kinds for a broken file
        raise AssetError(source, f"not a readable glTF 2.0 file: {error}") from None
    if gltf is None:
        raise AssetError(source, "not a readable glTF 2.0 file")
    reader = _GltfReader(gltf, path)
    if not gltf.skins:
        raise AssetError(source, "the file has no skin: a character needs a skinned mesh (glTF 'skins')")
    warnings = [f"{source}: warning: only the first of {len(gltf.skins)} skins is used"] if len(gltf.skins) > 1 else []
    try:
        skeleton, order = reader.skeleton(gltf.skins[0])
        mesh = reader.mesh(0, order, warnings)
    except (TypeError, ValueError, KeyError, IndexError, AttributeError, OverflowError) as error:
        # pygltflib keeps what the JSON holds: a value of the wrong type or size surfaces here
        raise AssetError(source, f"not a valid glTF 2.0 character: {type(error).__name__}: {error}") from None
    return skeleton, mesh, warnings


def _check_document(path: Path, source: str) -> None:
    """A regular file within the input limit whose JSON (a .gltf, or a .glb's JSON chunk) is an
    object: checked before the glTF library reads it, which takes long over anything else."""
    import json
    import struct

    from embr_kernel.assets.files import read_bytes

    data = read_bytes(path)
    if data[:4] == b"glTF":
        length = struct.unpack_from("<I", data, 12)[0] if len(data) >= 20 else 0
        data = data[20 : 20 + length]
    try:
        root = json.loads(data)
    except (ValueError, RecursionError) as error:
        raise AssetError(
            source, f"not a readable glTF 2.0 file: its JSON does not parse ({str(error)[:120]})"
        ) from None
    if not isinstance(root, dict):
        raise AssetError(source, f"not a readable glTF 2.0 file: its JSON is a {type(root).__name__}, not an object")


class _GltfReader(GltfBuffers):
    """The skin, hierarchy and meshes of a glTF, in agent space."""

    def local_matrix(self, node: pygltflib.Node, index: int = 0) -> np.ndarray:
        if node.matrix is not None and len(node.matrix) == 16:
            return np.array(node.matrix, dtype=float).reshape(4, 4).T  # glTF is column-major
        m = np.eye(4)
        if node.rotation is not None:
            q = np.array(node.rotation, dtype=float)
            with np.errstate(over="ignore", invalid="ignore"):
                length = float(np.linalg.norm(q)) if q.shape == (4,) else 0.0
            if not 0.5 < length < 2.0:  # glTF's are unit quaternions (normalised here: exporters round)
                self.fail(f"node {index}'s rotation {shown(node.rotation)} is not a unit quaternion")
            m[:3, :3] = quaternion.to_matrix(q / length)
        if node.scale is not None:
            m[:3, :3] = m[:3, :3] * np.array(node.scale, dtype=float)
        if node.translation is not None:
            m[:3, 3] = node.translation
        return m

    def node_parents(self) -> dict[int, int]:
        parents = {}
        for i, node in enumerate(self.gltf.nodes):
            for child in node.children or []:
                parents[child] = i
        return parents

    def world_matrices(self) -> list[np.ndarray]:
        parents = self.node_parents()
        cache: dict[int, np.ndarray] = {}

        def world(i: int, depth: int = 0) -> np.ndarray:
            if depth > len(self.gltf.nodes):
                self.fail("the node hierarchy has a cycle")
            if i not in cache:
                local = self.local_matrix(self.gltf.nodes[i], i)
                with np.errstate(over="ignore", invalid="ignore"):  # checked just below, with the node named
                    cache[i] = world(parents[i], depth + 1) @ local if i in parents else local
                if not np.isfinite(cache[i]).all():
                    self.fail(f"node {i}'s transform (with its parents') is not finite: a value out of range")
            return cache[i]

        return [world(i) for i in range(len(self.gltf.nodes))]

    def skeleton(self, skin: pygltflib.Skin) -> tuple[Skeleton, np.ndarray]:
        joints = list(skin.joints or [])
        if not joints:
            self.fail("the skin has no joints")
        if any(j >= len(self.gltf.nodes) for j in joints):
            self.fail("the skin names a joint node that does not exist")
        parents = self.node_parents()
        worlds = self.world_matrices()
        joint_set = set(joints)

        def joint_parent(node: int) -> int | None:
            while node in parents:
                node = parents[node]
                if node in joint_set:
                    return node
            return None

        def depth(node: int) -> int:
            parent = joint_parent(node)
            return 0 if parent is None else 1 + depth(parent)

        ordered = sorted(joints, key=lambda n: (depth(n), joints.index(n)))  # parents first
        position = {node: i for i, node in enumerate(ordered)}
        names, parent_index, rotation, translation = [], [], [], []
        for node in ordered:
            name = self.gltf.nodes[node].name or f"joint{node}"
            if name in names:
                self.fail(f"two joints are named '{name}'")
            names.append(name)
            parent = joint_parent(node)
            if parent is None:
                local = GLTF_TO_AGENT_4X4 @ worlds[node]  # roots carry everything above them, into agent space
                parent_index.append(-1)
            else:
                local = np.linalg.inv(worlds[parent]) @ worlds[node]
                parent_index.append(position[parent])
            scale = np.linalg.norm(local[:3, :3], axis=0)
            rotation.append(quaternion.from_matrix(local[:3, :3] / np.where(scale > 1e-12, scale, 1.0)))
            translation.append(local[:3, 3])
        order = np.array([position[n] for n in joints])  # skin joint index → skeleton index
        return Skeleton(names, parent_index, np.array(rotation), np.array(translation)), order

    def mesh(self, skin_index: int, order: np.ndarray, warnings: list[str]) -> Mesh:
        skin = self.gltf.skins[skin_index]
        skinned = [n for n in self.gltf.nodes if n.skin == skin_index and n.mesh is not None]
        if not skinned:
            self.fail("no mesh uses the skin")
        joint_count = len(order)
        if skin.inverseBindMatrices is not None:
            ibm = self.accessor(skin.inverseBindMatrices).reshape(-1, 4, 4).transpose(0, 2, 1)
            if len(ibm) != joint_count:
                self.fail("the skin has a different number of inverse bind matrices than joints")
        else:
            ibm = np.tile(np.eye(4), (joint_count, 1, 1))
        inverse_bind = np.empty_like(ibm)
        inverse_bind[order] = ibm @ np.linalg.inv(GLTF_TO_AGENT_4X4)

        parts: list[dict] = []  # one per distinct vertex set (primitives may share their attributes)
        triangles: list[tuple[str, int, np.ndarray, int]] = []  # (name, part, indices, material)
        morph_names: list[str] = []
        materials: list[Material] = []
        material_index: dict[int | None, int] = {}
        part_of: dict[tuple, int] = {}
        for node in skinned:
            mesh = self.gltf.meshes[node.mesh]
            names = list((mesh.extras or {}).get("targetNames", [])) if isinstance(mesh.extras, dict) else []
            for p, primitive in enumerate(mesh.primitives):
                label = (primitive.extras or {}).get("name") if isinstance(primitive.extras, dict) else None
                label = label or f"{mesh.name or 'mesh'}.{p}"
                if primitive.mode not in (None, 4):
                    warnings.append(f"{self.source}: warning: primitive '{label}' is not triangles; skipped")
                    continue
                key = tuple(sorted((k, v) for k, v in vars(primitive.attributes).items() if v is not None))
                if key not in part_of:
                    part = self.primitive(primitive, label, order, warnings)
                    part["targets"] = self.targets(primitive, names, mesh.name, morph_names)
                    part_of[key] = len(parts)
                    parts.append(part)
                part_index = part_of[key]
                indices = self.triangles(primitive, label, len(parts[part_index]["positions"]))
                if primitive.material not in material_index:
                    material_index[primitive.material] = len(materials)
                    materials.append(self.material(primitive.material))
                triangles.append((label, part_index, indices, material_index[primitive.material]))
        if not triangles:
            self.fail("the skinned mesh has no triangles")
        offsets = np.cumsum([0] + [len(p["positions"]) for p in parts])
        vertex_count = offsets[-1]
        deltas = np.zeros((len(morph_names), vertex_count, 3), np.float32)
        for part, start in zip(parts, offsets[:-1], strict=True):
            for name, delta in part["targets"].items():
                deltas[morph_names.index(name), start : start + len(delta)] = delta
        all_indices, submeshes, cursor = [], [], 0
        for label, part_index, indices, material in triangles:
            all_indices.append(indices + offsets[part_index])
            submeshes.append(Submesh(label, cursor, len(indices), material))
            cursor += len(indices)
        mask_names = sorted({m for p in parts for m in p["masks"]})
        masks = {
            m: np.concatenate([p["masks"].get(m, np.zeros(len(p["positions"]), np.float32)) for p in parts])
            for m in mask_names
        }
        has_uv, has_color = all(p["uvs"] is not None for p in parts), any(p["colors"] is not None for p in parts)
        return Mesh(
            positions=np.concatenate([p["positions"] for p in parts]).astype(np.float32),
            normals=np.concatenate([p["normals"] for p in parts]).astype(np.float32),
            indices=np.concatenate(all_indices).astype(np.uint32),
            joints=np.concatenate([p["joints"] for p in parts]),
            weights=np.concatenate([p["weights"] for p in parts]).astype(np.float32),
            inverse_bind=inverse_bind,
            uvs=np.concatenate([p["uvs"] for p in parts]).astype(np.float32) if has_uv else None,
            colors=np.concatenate(
                [
                    p["colors"] if p["colors"] is not None else np.ones((len(p["positions"]), 4), np.float32)
                    for p in parts
                ]
            )
            if has_color
            else None,
            morph_names=tuple(morph_names),
            morph_deltas=deltas,
            submeshes=tuple(submeshes),
            materials=tuple(materials),
            masks=masks,
        )

    def targets(self, primitive, names: list[str], mesh_name: str | None, morph_names: list[str]) -> dict:
        targets = {}
        for t, target in enumerate(primitive.targets or []):
            name = names[t] if t < len(names) else f"{mesh_name or 'mesh'}.{t}"
            accessor = target.get("POSITION") if isinstance(target, dict) else getattr(target, "POSITION", None)
            if accessor is not None:
                targets[name] = self.accessor(accessor) @ GLTF_TO_AGENT.T
                if name not in morph_names:
                    morph_names.append(name)
        return targets

    def triangles(self, primitive, name: str, count: int) -> np.ndarray:
        indices = (
            self.accessor(primitive.indices).astype(np.int64) if primitive.indices is not None else np.arange(count)
        )
        if len(indices) % 3 or (len(indices) and (indices.max() >= count or indices.min() < 0)):
            self.fail(f"primitive '{name}': triangle indices are out of range or not a multiple of 3")
        return indices.reshape(-1, 3)

    def primitive(self, primitive, name: str, order: np.ndarray, warnings: list[str]) -> dict:
        attributes = primitive.attributes
        if attributes.POSITION is None:
            self.fail(f"mesh '{name}' has a primitive without POSITION")
        positions = self.accessor(attributes.POSITION) @ GLTF_TO_AGENT.T
        count = len(positions)
        normals = (
            self.accessor(attributes.NORMAL) @ GLTF_TO_AGENT.T
            if attributes.NORMAL is not None
            else np.zeros((count, 3))
        )
        joint_sets = [a for a in ("JOINTS_0", "JOINTS_1") if getattr(attributes, a, None) is not None]
        if not joint_sets or attributes.WEIGHTS_0 is None:
            self.fail(f"mesh '{name}' is not skinned (no JOINTS_0 / WEIGHTS_0)")
        joints = np.concatenate([self.accessor(getattr(attributes, a)) for a in joint_sets], axis=1).astype(np.int64)
        weights = np.concatenate(
            [
                self.accessor(getattr(attributes, w))
                for w in ("WEIGHTS_0", "WEIGHTS_1")
                if getattr(attributes, w, None) is not None
            ],
            axis=1,
        )
        if joints.shape != weights.shape or joints.shape[0] != count:
            self.fail(f"mesh '{name}': JOINTS and WEIGHTS do not match")
        if joints.size and (joints.max() >= len(order) or joints.min() < 0):
            self.fail(f"mesh '{name}': a vertex names a joint outside the skin")
        if joints.shape[1] > 4:
            if np.any(np.sort(weights, axis=1)[:, :-4] > 0):
                warnings.append(
                    f"{self.source}: warning: mesh '{name}' has vertices with more than 4 influences; "
                    "kept the 4 largest and renormalised"
                )
            top = np.argsort(-weights, axis=1)[:, :4]
            joints = np.take_along_axis(joints, top, axis=1)
            weights = np.take_along_axis(weights, top, axis=1)
        total = weights.sum(axis=1, keepdims=True)
        weights = np.divide(weights, total, out=np.tile([1.0, 0, 0, 0], (count, 1)), where=total > 0)
        uvs = self.accessor(attributes.TEXCOORD_0) if attributes.TEXCOORD_0 is not None else None
        colors = None
        if attributes.COLOR_0 is not None:
            colors = self.accessor(attributes.COLOR_0)
            if colors.shape[1] == 3:
                colors = np.concatenate([colors, np.ones((count, 1))], axis=1)
        masks = {}
        extra = attributes.__dict__ if hasattr(attributes, "__dict__") else {}
        for key, accessor in extra.items():
            if key.startswith("_MASK_") and accessor is not None:
                masks[key[len("_MASK_") :].lower()] = self.accessor(accessor).astype(np.float32)
        return {
            "name": name,
            "positions": positions,
            "normals": normals,
            "joints": order[joints],
            "weights": weights,
            "uvs": uvs,
            "colors": colors,
            "masks": masks,
        }

    def material(self, index: int | None) -> Material:
        if index is None:
            return Material("default")
        material = self.gltf.materials[index]
        pbr = material.pbrMetallicRoughness
        color = tuple(pbr.baseColorFactor) if pbr and pbr.baseColorFactor else (1.0, 1.0, 1.0, 1.0)
        roughness = pbr.roughnessFactor if pbr and pbr.roughnessFactor is not None else 1.0
        texture = None
        if pbr and pbr.baseColorTexture is not None:
            texture = self.image(self.gltf.textures[pbr.baseColorTexture.index].source)
        return Material(material.name or f"material{index}", color, texture, roughness)
