"""Tiny skinned avatars built in tests (a box per bone), written as glTF."""

from __future__ import annotations

import numpy as np

from embr_kernel.assets.gltf_writer import write_glb
from embr_kernel.core.character import Material, Mesh, Submesh
from embr_kernel.core.skeleton import Skeleton


def box_mesh(skeleton: Skeleton, morphs: dict[str, tuple[int, tuple[float, float, float]]] | None = None) -> Mesh:
    """Two quads per joint, skinned fully to it; ``morphs``: name → (joint, delta of its vertices)."""
    world, _ = skeleton.rest_world()
    positions, joints, indices = [], [], []
    for j, p in enumerate(world):
        base = len(positions)
        positions += [p + d for d in ([-0.02, 0, 0], [0.02, 0, 0], [0.02, 0, 0.04], [-0.02, 0, 0.04])]
        joints += [[j, 0, 0, 0]] * 4
        indices += [[base, base + 1, base + 2], [base, base + 2, base + 3]]
    positions = np.array(positions, dtype=np.float32)
    inverse_bind = np.tile(np.eye(4), (len(skeleton), 1, 1))
    inverse_bind[:, :3, 3] = -world
    names = tuple(morphs or {})
    deltas = np.zeros((len(names), len(positions), 3), np.float32)
    for m, (joint, delta) in enumerate((morphs or {}).values()):
        deltas[m, 4 * joint : 4 * joint + 4] = delta
    return Mesh(
        positions,
        np.tile([0, -1, 0], (len(positions), 1)).astype(np.float32),
        np.array(indices, np.uint32),
        np.array(joints),
        np.tile([1.0, 0, 0, 0], (len(positions), 1)).astype(np.float32),
        inverse_bind,
        uvs=np.zeros((len(positions), 2), np.float32),
        morph_names=names,
        morph_deltas=deltas,
        submeshes=(Submesh("body", 0, len(indices), 0),),
        materials=(Material("skin", (0.8, 0.6, 0.5, 1.0)),),
        masks={"cheeks": np.linspace(0, 1, len(positions)).astype(np.float32)},
    )


def chain_skeleton(names: list[str], parents: list[int], offsets: list[list[float]]) -> Skeleton:
    return Skeleton(names, parents, np.tile([0, 0, 0, 1.0], (len(names), 1)), offsets)


def write_avatar(path, skeleton: Skeleton, morphs=None) -> Mesh:
    mesh = box_mesh(skeleton, morphs)
    write_glb(path, skeleton, mesh)
    return mesh


#: A humanoid in Mixamo's naming scheme, arms down, in agent space (metres).
MIXAMO = [
    ("mixamorig:Hips", -1, [0, 0, 0]),
    ("mixamorig:Spine", 0, [0, 0, 0.1]),
    ("mixamorig:Spine1", 1, [0, 0, 0.12]),
    ("mixamorig:Spine2", 2, [0, 0, 0.12]),
    ("mixamorig:Neck", 3, [0, 0, 0.14]),
    ("mixamorig:Head", 4, [0, -0.01, 0.1]),
    ("mixamorig:HeadTop_End", 5, [0, -0.02, 0.18]),
    ("mixamorig:LeftEye", 5, [0.03, -0.08, 0.07]),
    ("mixamorig:RightEye", 5, [-0.03, -0.08, 0.07]),
    ("mixamorig:LeftEyeEnd", 7, [0, -0.02, 0]),
    ("mixamorig:RightEyeEnd", 8, [0, -0.02, 0]),
    ("mixamorig:LeftShoulder", 3, [0.05, 0, 0.1]),
    ("mixamorig:LeftArm", 11, [0.12, 0, 0]),
    ("mixamorig:LeftForeArm", 12, [0.02, 0, -0.26]),
    ("mixamorig:LeftHand", 13, [0.0, -0.02, -0.25]),
    ("mixamorig:RightShoulder", 3, [-0.05, 0, 0.1]),
    ("mixamorig:RightArm", 15, [-0.12, 0, 0]),
    ("mixamorig:RightForeArm", 16, [-0.02, 0, -0.26]),
    ("mixamorig:RightHand", 17, [0.0, -0.02, -0.25]),
]

MIXAMO_MAP = {
    "spine1": "Spine",
    "spine2": "Spine1",
    "spine3": "Spine1",
    "spine4": "Spine2",
    "neck": "Neck",
    "head": "Head",
    "headEnd": "HeadTop_End",
    "leye": "LeftEye",
    "reye": "RightEye",
    "leyeEnd": "LeftEyeEnd",
    "reyeEnd": "RightEyeEnd",
    "lclavicle": "LeftShoulder",
    "lhumerus": "LeftArm",
    "lradius": "LeftForeArm",
    "lhand": "LeftHand",
    "rclavicle": "RightShoulder",
    "rhumerus": "RightArm",
    "rradius": "RightForeArm",
    "rhand": "RightHand",
}


def mixamo_configuration(avatar: str, skip: str | None = None) -> str:
    aliases = "\n".join(
        f'    <embr:alias name="{embr}" joint="mixamorig:{ours}"/>'
        for embr, ours in MIXAMO_MAP.items()
        if embr != skip and embr != "spine3"
    )
    groups = {
        "rarm": ["rclavicle", "rhumerus", "rradius", "rhand"],
        "larm": ["lclavicle", "lhumerus", "lradius", "lhand"],
        "rhand": ["rhand"],
        "lhand": ["lhand"],
        "head": ["head", "headEnd"],
        "headNeck": ["neck", "head", "headEnd"],
        "headThorax": ["spine4", "neck", "head", "headEnd"],
        "headAbdomen": ["spine1", "spine4", "neck", "head"],
        "spine": ["spine1", "spine2", "spine4"],
        "leye": ["leye", "leyeEnd"],
        "reye": ["reye", "reyeEnd"],
    }
    body = "\n".join(
        f'        <jointGroup id="{g}"><joints>'
        + "".join(
            f'<joint id="{j}"><DOFS><DOF axis="Xaxis" lowerLimit="-90" upperLimit="90"/></DOFS></joint>' for j in joints
        )
        + "</joints></jointGroup>"
        for g, joints in groups.items()
    )
    return f"""<characters xmlns:embr="urn:embr-python:character:1">
  <character name="Mixy">
    <upVector>Z</upVector>
    <embr:avatar file="{avatar}"/>
{aliases}
    <kinematics><jointGroups>
{body}
    </jointGroups><kinematicProperties/></kinematics>
  </character>
</characters>
"""
