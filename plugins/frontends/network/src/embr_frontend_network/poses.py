"""The pose stream: a character's pose as binary WebSocket frames at the rate a client asks for,
each with its absolute engine time, so a viewer can buffer and draw at the right moment.

After ``subscribe {poses: {character, fps}}`` the client gets a JSON ``pose_header`` (the joint
names, parents, rest offsets, morph and shader names, and the sizes below), then frames::

    "EMBP"  version u16  character u16  frame u32  time f64      (little-endian, 20 bytes)
    float32 × (4J + 3 + M + S): local rotations x y z w per joint, the root's translation (m),
                                morph weights, shader values

Latest wins: while more than ``backlog`` frames wait to be sent to a client, new ones are
skipped and counted (``state`` shows them); events are never skipped.
"""

from __future__ import annotations

import struct
from typing import Any

import numpy as np

from embr_kernel.core.character import Character
from embr_kernel.core.pose import Pose

MAGIC, VERSION = b"EMBP", 1
HEAD = struct.Struct("<4sHHId")
BACKLOG = 8  # pose frames waiting for a client before new ones are skipped


def header(name: str, index: int, character: Character, fps: float) -> dict[str, Any]:
    layout, skeleton = character.layout, character.skeleton
    rest = character.rest_pose()
    root = int(np.flatnonzero(skeleton.parents < 0)[0])
    return {
        "type": "pose_header",
        "character": name,
        "index": index,
        "fps": fps,
        "version": VERSION,
        "joints": list(layout.joint_names),
        "parents": [int(p) for p in skeleton.parents],
        "offsets": np.round(rest.translation, 6).tolist(),
        "root": root,
        "morphs": list(layout.morph_names),
        "shaders": list(layout.shader_names),
        "floats": 4 * len(layout.joint_names) + 3 + len(layout.morph_names) + len(layout.shader_names),
    }


def frame(index: int, number: int, time: float, pose: Pose, root: int) -> bytes:
    """One binary frame of ``pose`` (see the module's layout)."""
    values = np.concatenate([pose.rotation.ravel(), pose.translation[root], pose.morph, pose.shader]).astype(
        "<f4", copy=False
    )
    return HEAD.pack(MAGIC, VERSION, index, number, time) + values.tobytes()


def decode(data: bytes, header: dict[str, Any]) -> dict[str, Any]:
    """A frame back into arrays (what a client does): ``time``, ``frame``, ``rotation`` (J, 4),
    ``root`` (3,), ``morph``, ``shader``."""
    magic, version, index, number, time = HEAD.unpack_from(data)
    if magic != MAGIC or version != VERSION:
        raise ValueError(f"not a version-{VERSION} EMBP pose frame")
    values = np.frombuffer(data, "<f4", offset=HEAD.size)
    joints, morphs = len(header["joints"]), len(header["morphs"])
    if len(values) != header["floats"]:
        raise ValueError(f"a frame of {len(values)} values, the header says {header['floats']}")
    return {
        "index": index,
        "frame": number,
        "time": time,
        "rotation": values[: 4 * joints].reshape(joints, 4),
        "root": values[4 * joints : 4 * joints + 3],
        "morph": values[4 * joints + 3 : 4 * joints + 3 + morphs],
        "shader": values[4 * joints + 3 + morphs :],
    }
