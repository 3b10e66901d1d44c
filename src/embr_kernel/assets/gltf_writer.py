"""A character written as a GLB (skin, hierarchy, sparse morph targets, materials, textures), in
glTF's space (:data:`embr_kernel.assets.gltf.AGENT_TO_GLTF`): the default character's builder and
the tests' avatars are made with it."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pygltflib

from embr_kernel.assets.gltf import AGENT_TO_GLTF, GLTF_TO_AGENT_4X4
from embr_kernel.core import quaternion
from embr_kernel.core.character import Mesh, Submesh
from embr_kernel.core.skeleton import Skeleton


def write_glb(
    path: str | Path, skeleton: Skeleton, mesh: Mesh, name: str = "character", extras: dict | None = None
) -> None:
    """Write a skinned, morphing character (agent space) as GLB; morph targets
    are stored as sparse accessors (only the vertices each one moves)."""
    writer = _GltfWriter()
    gltf = writer.gltf
    gltf.asset = pygltflib.Asset(version="2.0", generator="embr-kernel")
    # joints: one node each, in skeleton order; roots go into glTF space
    for j, joint_name in enumerate(skeleton.joint_names):
        rotation, translation = skeleton.rest_rotation[j], skeleton.rest_translation[j]
        if skeleton.parents[j] < 0:
            to_gltf = quaternion.from_matrix(AGENT_TO_GLTF)
            rotation = quaternion.multiply(to_gltf, rotation)
            translation = AGENT_TO_GLTF @ translation
        rotation = np.clip(quaternion.normalize(rotation), -1.0, 1.0)
        gltf.nodes.append(
            pygltflib.Node(
                name=joint_name, rotation=[float(v) for v in rotation], translation=[float(v) for v in translation]
            )
        )
    for j, parent in enumerate(skeleton.parents):
        if parent >= 0:
            gltf.nodes[parent].children.append(j)
    ibm = np.array([m @ GLTF_TO_AGENT_4X4 for m in mesh.inverse_bind])  # glTF space → joint space
    skin = pygltflib.Skin(
        joints=list(range(len(skeleton))),
        inverseBindMatrices=writer.add(ibm.transpose(0, 2, 1).reshape(-1, 16).astype(np.float32), "MAT4"),
        skeleton=int(np.flatnonzero(skeleton.parents < 0)[0]),
    )
    gltf.skins.append(skin)

    positions = (mesh.positions @ AGENT_TO_GLTF.T).astype(np.float32)
    attributes = pygltflib.Attributes(
        POSITION=writer.add(positions, "VEC3", bounds=True),
        NORMAL=writer.add((mesh.normals @ AGENT_TO_GLTF.T).astype(np.float32), "VEC3"),
        JOINTS_0=writer.add(np.where(mesh.weights > 0, mesh.joints, 0).astype(np.uint16), "VEC4"),
        WEIGHTS_0=writer.add(mesh.weights.astype(np.float32), "VEC4"),
    )
    if mesh.uvs is not None:
        attributes.TEXCOORD_0 = writer.add(mesh.uvs.astype(np.float32), "VEC2")
    if mesh.colors is not None:
        attributes.COLOR_0 = writer.add(mesh.colors.astype(np.float32), "VEC4")
    for mask_name, values in sorted(mesh.masks.items()):
        setattr(attributes, f"_MASK_{mask_name.upper()}", writer.add(values.astype(np.float32), "SCALAR"))
    targets = []
    for m in range(len(mesh.morph_names)):
        delta = (mesh.morph_deltas[m] @ AGENT_TO_GLTF.T).astype(np.float32)
        moved = np.flatnonzero(np.any(np.abs(delta) > 1e-7, axis=1)).astype(np.uint32)
        targets.append({"POSITION": writer.add_sparse(delta, moved)})
    for material in mesh.materials:
        pbr = pygltflib.PbrMetallicRoughness(
            baseColorFactor=[float(c) for c in material.base_color],
            metallicFactor=0.0,
            roughnessFactor=float(material.roughness),
        )
        if material.texture is not None:
            pbr.baseColorTexture = pygltflib.TextureInfo(index=writer.add_texture(material.texture))
        gltf.materials.append(
            pygltflib.Material(
                name=material.name,
                pbrMetallicRoughness=pbr,
                alphaMode="BLEND" if material.base_color[3] < 1 else "OPAQUE",
            )
        )
    submeshes = mesh.submeshes or (Submesh("mesh", 0, len(mesh.indices), 0),)
    primitives = []
    for sub in submeshes:
        indices = mesh.indices[sub.start : sub.start + sub.count].astype(np.uint32).reshape(-1)
        primitives.append(
            pygltflib.Primitive(
                attributes=attributes,
                indices=writer.add(indices, "SCALAR", target=34963),
                material=sub.material if mesh.materials else None,
                targets=targets or None,
                extras={"name": sub.name},
            )
        )
    gltf.meshes.append(
        pygltflib.Mesh(
            name=name,
            primitives=primitives,
            extras={"targetNames": list(mesh.morph_names)},
            weights=[0.0] * len(mesh.morph_names) or None,
        )
    )
    gltf.nodes.append(pygltflib.Node(name=name, mesh=0, skin=0))
    roots = [int(r) for r in np.flatnonzero(skeleton.parents < 0)] + [len(gltf.nodes) - 1]
    gltf.scenes.append(pygltflib.Scene(name=name, nodes=roots))
    gltf.scene = 0
    if extras:
        gltf.extras = extras
    writer.finish(path)


class _GltfWriter:
    def __init__(self):
        self.gltf = pygltflib.GLTF2()
        self.blob = bytearray()

    def _view(self, data: bytes, target: int | None = None) -> int:
        while len(self.blob) % 4:
            self.blob.append(0)
        self.gltf.bufferViews.append(
            pygltflib.BufferView(buffer=0, byteOffset=len(self.blob), byteLength=len(data), target=target)
        )
        self.blob.extend(data)
        return len(self.gltf.bufferViews) - 1

    def add(self, array: np.ndarray, kind: str, bounds: bool = False, target: int | None = 34962) -> int:
        component = {
            np.dtype(np.float32): 5126,
            np.dtype(np.uint16): 5123,
            np.dtype(np.uint32): 5125,
            np.dtype(np.uint8): 5121,
        }[array.dtype]
        view = self._view(np.ascontiguousarray(array).tobytes(), target if kind != "MAT4" else None)
        flat = array.reshape(len(array), -1)
        accessor = pygltflib.Accessor(bufferView=view, componentType=component, count=len(array), type=kind)
        if bounds:
            accessor.min, accessor.max = flat.min(axis=0).tolist(), flat.max(axis=0).tolist()
        self.gltf.accessors.append(accessor)
        return len(self.gltf.accessors) - 1

    def add_sparse(self, values: np.ndarray, moved: np.ndarray) -> int:
        accessor = pygltflib.Accessor(
            componentType=5126,
            count=len(values),
            type="VEC3",
            byteOffset=None,
            min=values.min(axis=0).tolist() if len(values) else [0, 0, 0],
            max=values.max(axis=0).tolist() if len(values) else [0, 0, 0],
        )
        if len(moved):
            accessor.sparse = pygltflib.Sparse(
                count=len(moved),
                indices=pygltflib.AccessorSparseIndices(bufferView=self._view(moved.tobytes()), componentType=5125),
                values=pygltflib.AccessorSparseValues(
                    bufferView=self._view(np.ascontiguousarray(values[moved]).tobytes())
                ),
            )
        self.gltf.accessors.append(accessor)
        return len(self.gltf.accessors) - 1

    def add_texture(self, image: np.ndarray) -> int:
        from PIL import Image

        out = io.BytesIO()
        Image.fromarray(image).save(out, format="PNG", optimize=True)
        self.gltf.images.append(pygltflib.Image(bufferView=self._view(out.getvalue()), mimeType="image/png"))
        if not self.gltf.samplers:
            self.gltf.samplers.append(pygltflib.Sampler(magFilter=9729, minFilter=9987, wrapS=10497, wrapT=10497))
        self.gltf.textures.append(pygltflib.Texture(sampler=0, source=len(self.gltf.images) - 1))
        return len(self.gltf.textures) - 1

    def finish(self, path: str | Path) -> None:
        while len(self.blob) % 4:
            self.blob.append(0)
        self.gltf.buffers.append(pygltflib.Buffer(byteLength=len(self.blob)))
        self.gltf.set_binary_blob(bytes(self.blob))
        self.gltf.save_binary(str(path))
