"""Every reader the project has, as the fuzz harness feeds it: its seed inputs (the outside corpus
where ``../shared`` is present, the project's own files and generated inputs always), how to
mutate one, and how to read one.

A reader may answer a case with a result or with one of the project's errors
(:class:`embr_kernel.core.errors.EmbrError` and its kinds); anything else is a finding.
"""

from __future__ import annotations

import json
import random
import tempfile
from collections.abc import Callable
from importlib import resources
from pathlib import Path

import attrs

from . import mutate

SHARED = Path(__file__).resolve().parents[2] / "shared" / "corpus"


@attrs.frozen
class Reader:
    name: str
    seeds: Callable[[], list]  # inputs to mutate (str, or bytes for binary readers)
    mutate: Callable[[object, random.Random], object]
    read: Callable[[object], object]
    script: bool = False  # a script an engine runs: a rejected one must leave the engine unchanged


def _files(folder: str, pattern: str, binary: bool = False) -> list:
    root = SHARED / folder
    return (
        [
            p.read_bytes() if binary else p.read_text(encoding="utf-8", errors="replace")
            for p in sorted(root.rglob(pattern))
        ]
        if root.is_dir()
        else []
    )


# -- EMBRScript ---------------------------------------------------------------------------------------
GENERATED_EMBR = """TIME_RESET
BEGIN NUCLEUS
  NUCLEUS_ID:1
  SPATIAL_EXTENT:0.5
END
BEGIN K_POSE_SEQUENCE
  CHARACTER:Amber
  START:+0
  FADE_IN:200
  BEGIN K_POSE
    TIME_POINT:+500
    HOLD:100
    NUCLEUS:1
    BEGIN POSITION_CONSTRAINT
      BODY_GROUP:rarm
      JOINT:rhand
      TARGET:-0.3;-0.2;0.5
      FEEDBACK_ID:up
    END
    BEGIN MORPH_TARGET
      MORPH_KEY:smile
      MORPH_VALUE:0.6
    END
  END
END
BEGIN SPEECH
  SPEECH_ID:greet CHARACTER:Amber START:+200 VOICE:en-us RATE:180 FEEDBACK_ID:greet
  TEXT:Hello, <mark name="wave"/>I am Amber, <break time="200ms"/>your guide. \\# one
END
BEGIN K_POSE_SEQUENCE
  CHARACTER:Amber
  START:greet:wave-100
  BEGIN K_POSE
    TIME_POINT:greet:end+50
    BEGIN MORPH_TARGET
      MORPH_KEY:ExpSmileOpen
      MORPH_VALUE:1
    END
  END
END
"""


def _embr_seeds() -> list[str]:
    demo = resources.files("embr_character_default") / "scripts" / "demo.embr"
    return [GENERATED_EMBR, demo.read_text(encoding="utf-8"), *_files("embr/scripts", "*.embr")]


def _embr_read(text: str):
    from embr_frontend_embrscript import parse

    return parse(text, "fuzz.embr")


# -- BML (1.0, pre-1.0, JSON) -------------------------------------------------------------------------
NS = 'xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:bmla="http://www.asap-project.org/bmla"'
GENERATED_BML = [
    f'<bml {NS} id="bml1" composition="APPEND"><speech id="s1"><text>Hello <sync id="t1"/> there.</text>'
    '</speech><gesture id="g1" lexeme="BEAT" stroke="s1:t1" repetition="2"/>'
    '<head id="h1" lexeme="NOD" start="g1:end+0.2"/><constraint id="c1"><synchronize ref="g1:stroke">'
    '<sync ref="h1:stroke"/></synchronize></constraint></bml>',
    f'<bml {NS} id="bml2" bmla:appendAfter="bml1"><gaze id="z1" target="camera" start="0.5" end="3"/>'
    '<faceLexeme id="f1" lexeme="happy" amount="0.7" start="1" end="2.5"/><wait id="w1" start="0" end="1"/>'
    '<postureShift id="p1"><stance type="SITTING"/></postureShift></bml>',
]
GENERATED_OLDER = [
    '<bml id="b1"><gesture id="g1" type="lexicalized" lexeme="BEAT" agent="Amber"/>'
    '<head id="h1" type="nod" start="g1:stroke"/></bml>'
]
GENERATED_JSON = [
    json.dumps(
        [
            {
                "type": "gesture",
                "start": 0.2,
                "attackPeak": 0.5,
                "end": 1.2,
                "handshape": "FLAT",
                "locationBodyArm": "chest",
                "hand": "right",
            }
        ]
    )
]


def _bml_read(text: str):
    from embr_frontend_bml import parse

    return parse(text, "fuzz.xml")


# -- character configuration XML --------------------------------------------------------------------
def _character_seeds() -> list[str]:
    own = resources.files("embr_character_default") / "data" / "character.xml"
    return [own.read_text(encoding="utf-8"), *_files("embr/config", "*.xml")]


def _character_read(text: str):
    from embr_kernel.assets.embr_config import parse_config

    return parse_config(text.encode("utf-8"), "fuzz.xml")


# -- TOML configuration -----------------------------------------------------------------------------
GENERATED_TOML = """fps = 30
character = "default"

[behaviours.blinking]
enabled = true

[scene.Amber]
character = "default"
position = [0.0, 0.0, 0.0]
heading = 0.0

[renderers.moderngl]
samples = 4
"""


def _toml_read(text: str):
    from embr_kernel import Config

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "embr.toml"
        path.write_text(text, encoding="utf-8")
        config = Config.load(path, environ={}, use_working_directory=False)
        config.scene()
        return config


# -- BVH --------------------------------------------------------------------------------------------
GENERATED_BVH = """HIERARCHY
ROOT hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT spine
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 10 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.033333
0 90 0 0 0 0 10 0 0
0 90 0 0 5 0 12 0 0
"""


def _bvh_read(text: str):
    from embr_kernel.assets.bvh import parse_bvh

    return parse_bvh(text, "fuzz.bvh")


# -- glTF (as JSON with its buffer inline) ------------------------------------------------------------
def _gltf_seeds() -> list[str]:
    """A tiny skinned character written by the project's own glTF writer, as a .gltf JSON text."""
    import numpy as np
    import pygltflib

    from embr_kernel.assets.gltf_writer import write_glb
    from embr_kernel.core.character import Mesh
    from embr_kernel.core.skeleton import Skeleton

    skeleton = Skeleton(
        ("root", "spine", "head"), [-1, 0, 1], [[1.0, 0, 0, 0]] * 3, [[0, 0, 0.9], [0, 0, 0.3], [0, 0, 0.4]]
    )
    world = np.array([[0, 0, 0.9], [0, 0, 1.2], [0, 0, 1.6]])
    positions = np.array([[0.1, 0, 0.9], [-0.1, 0, 0.9], [0.1, 0, 1.2], [-0.1, 0, 1.2], [0, 0, 1.6]], np.float32)
    inverse = np.repeat(np.eye(4)[None], 3, axis=0)
    inverse[:, :3, 3] = -world
    mesh = Mesh(
        positions,
        np.tile(np.array([[0, -1, 0]], np.float32), (5, 1)),
        np.array([[0, 1, 2], [1, 3, 2], [2, 3, 4]], np.uint32),
        np.array([[0, 0, 0, 0], [0, 0, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0], [2, 0, 0, 0]]),
        np.array([[1.0, 0, 0, 0]] * 5, np.float32),
        inverse,
        morph_names=("smile",),
        morph_deltas=np.zeros((1, 5, 3), np.float32),
    )
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "tiny.glb"
        write_glb(path, skeleton, mesh)
        gltf = pygltflib.GLTF2().load(str(path))
        gltf.convert_buffers(pygltflib.BufferFormat.DATAURI)
        return [gltf.to_json()]


def _gltf_read(text: str):
    from embr_kernel.assets.gltf import read_gltf

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "fuzz.gltf"
        path.write_text(text, encoding="utf-8")
        return read_gltf(path)


READERS = {
    r.name: r
    for r in (
        Reader("embrscript", _embr_seeds, mutate.text, _embr_read, script=True),
        Reader(
            "bml",
            lambda: GENERATED_BML + [t for t in _files("bml", "*.xml") if "bml-1.0" in t],
            mutate.xml,
            _bml_read,
            script=True,
        ),
        Reader(
            "bml-pre-1.0",
            lambda: GENERATED_OLDER + _files("bml/pre-1.0", "*.xml") + _files("bml/pre-1.0", "*.bml"),
            mutate.xml,
            _bml_read,
            script=True,
        ),
        Reader(
            "bml-json",
            lambda: GENERATED_JSON + _files("bml/json-bml", "*.bml"),
            mutate.json_values,
            _bml_read,
            script=True,
        ),
        Reader("character-xml", _character_seeds, mutate.xml, _character_read),
        Reader("toml", lambda: [GENERATED_TOML], mutate.text, _toml_read),
        Reader("bvh", lambda: [GENERATED_BVH, *_files("embr/bvh", "*.bvh")[:8]], mutate.text, _bvh_read),
        Reader("gltf", _gltf_seeds, mutate.json_values, _gltf_read),
    )
}
