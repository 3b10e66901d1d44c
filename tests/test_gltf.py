"""glTF 2.0 avatars: hierarchy, weights, morphs, materials; errors; bring your own avatar."""

import warnings

import numpy as np
import pygltflib
import pytest

from embr_kernel.assets.gltf import read_gltf
from embr_kernel.core.errors import AssetError
from embr_kernel.output.track import PoseTrack

from .avatars import MIXAMO, chain_skeleton, mixamo_configuration, write_avatar
from .conftest import run_embr

THREE = chain_skeleton(["root", "spine", "head"], [-1, 0, 1], [[0, 0, 0.9], [0, 0, 0.3], [0, 0, 0.4]])


def test_a_tiny_skinned_character_round_trips(tmp_path):
    mesh = write_avatar(
        tmp_path / "tiny.glb", THREE, {"smile": (2, (0.0, -0.01, 0.0)), "blink": (1, (0.0, 0.0, -0.005))}
    )
    skeleton, read, warnings = read_gltf(tmp_path / "tiny.glb")
    assert skeleton.joint_names == ("root", "spine", "head") and list(skeleton.parents) == [-1, 0, 1]
    assert np.allclose(skeleton.rest_world()[0], THREE.rest_world()[0], atol=1e-6)
    assert np.allclose(read.positions, mesh.positions, atol=1e-6)  # converted back into agent space
    assert np.array_equal(read.joints[:, 0], mesh.joints[:, 0]) and np.allclose(read.weights, mesh.weights)
    assert read.morph_names == ("smile", "blink") and np.allclose(read.morph_deltas, mesh.morph_deltas, atol=1e-7)
    assert np.allclose(read.inverse_bind, mesh.inverse_bind, atol=1e-6)
    assert read.materials[0].base_color == pytest.approx((0.8, 0.6, 0.5, 1.0))
    assert np.allclose(read.masks["cheeks"], mesh.masks["cheeks"]) and warnings == []


def test_the_file_is_y_up_facing_plus_z(tmp_path):
    write_avatar(tmp_path / "tiny.glb", THREE, {"smile": (2, (0.0, -0.01, 0.0))})
    gltf = pygltflib.GLTF2().load(str(tmp_path / "tiny.glb"))
    accessor = gltf.accessors[gltf.meshes[0].primitives[0].attributes.POSITION]
    assert accessor.max[1] > 1.5 and abs(accessor.max[2]) < 0.05  # agent Z (up) is glTF Y
    assert gltf.accessors[gltf.meshes[0].primitives[0].targets[0]["POSITION"]].sparse is not None


def test_a_file_without_a_skin_is_refused(tmp_path):
    gltf = pygltflib.GLTF2(scenes=[pygltflib.Scene(nodes=[0])], nodes=[pygltflib.Node(name="lonely")])
    gltf.save(str(tmp_path / "static.gltf"))
    with pytest.raises(AssetError, match=r"static.gltf: the file has no skin"):
        read_gltf(tmp_path / "static.gltf")


def test_broken_files_give_clear_errors(tmp_path):
    (tmp_path / "junk.glb").write_bytes(b"not a gltf at all")
    with pytest.raises(AssetError, match="junk.glb: not a readable glTF 2.0 file"):
        read_gltf(tmp_path / "junk.glb")
    write_avatar(tmp_path / "tiny.glb", THREE)
    gltf = pygltflib.GLTF2().load(str(tmp_path / "tiny.glb"))
    gltf.accessors[gltf.meshes[0].primitives[0].attributes.POSITION].count = 10**6
    gltf.save_binary(str(tmp_path / "broken.glb"))
    with pytest.raises(AssetError, match="broken.glb: accessor .* reads past the end of its buffer"):
        read_gltf(tmp_path / "broken.glb")


def test_a_transform_out_of_range_is_a_clear_error(tmp_path):
    # scales of 1e308 on a joint and its child overflow the world matrix: refused, no numpy warning
    write_avatar(tmp_path / "tiny.glb", THREE)
    gltf = pygltflib.GLTF2().load(str(tmp_path / "tiny.glb"))
    joints = gltf.skins[0].joints
    for node in joints[1:]:
        gltf.nodes[node].scale = [1e308, 1e308, 1e308]
    gltf.save_binary(str(tmp_path / "huge.glb"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(AssetError, match=r"huge.glb: node \d+'s transform .* is not finite: a value out of range"):
            read_gltf(tmp_path / "huge.glb")


def test_a_rotation_that_is_no_unit_quaternion_is_a_clear_error(tmp_path):
    # found by the glTF fuzz long run: 1e200 components overflowed in the matrix (a numpy warning)
    write_avatar(tmp_path / "tiny.glb", THREE)
    for rotation in ([1e200, 1e200, 1e200, 1e200], [0.0, 0.0, 0.0, 0.0]):
        gltf = pygltflib.GLTF2().load(str(tmp_path / "tiny.glb"))
        gltf.nodes[gltf.skins[0].joints[1]].rotation = rotation
        gltf.save_binary(str(tmp_path / "turned.glb"))
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            with pytest.raises(AssetError, match=r"turned.glb: node \d+'s rotation .* is not a unit quaternion"):
                read_gltf(tmp_path / "turned.glb")
    gltf.nodes[gltf.skins[0].joints[1]].rotation = [0.0, 0.0, 0.0, 1.0001]  # as exporters round: read
    gltf.save_binary(str(tmp_path / "turned.glb"))
    assert read_gltf(tmp_path / "turned.glb")[0].joint_names == ("root", "spine", "head")


def test_more_than_four_influences_keep_the_largest(tmp_path):
    write_avatar(tmp_path / "tiny.glb", THREE)
    gltf = pygltflib.GLTF2().load(str(tmp_path / "tiny.glb"))
    blob = bytearray(gltf.binary_blob())
    count = gltf.accessors[gltf.meshes[0].primitives[0].attributes.WEIGHTS_0].count
    extra_j = np.tile(np.array([1, 2, 0, 1], np.uint16), (count, 1))
    extra_w = np.tile(np.array([0.3, 0.2, 0.1, 0.05], np.float32), (count, 1))
    for array, kind, attribute in ((extra_j, 5123, "JOINTS_1"), (extra_w, 5126, "WEIGHTS_1")):
        gltf.bufferViews.append(pygltflib.BufferView(buffer=0, byteOffset=len(blob), byteLength=array.nbytes))
        blob.extend(array.tobytes())
        gltf.accessors.append(
            pygltflib.Accessor(bufferView=len(gltf.bufferViews) - 1, componentType=kind, count=count, type="VEC4")
        )
        setattr(gltf.meshes[0].primitives[0].attributes, attribute, len(gltf.accessors) - 1)
    gltf.buffers[0].byteLength = len(blob)
    gltf.set_binary_blob(bytes(blob))
    gltf.save_binary(str(tmp_path / "eight.glb"))
    _, mesh, warnings = read_gltf(tmp_path / "eight.glb")
    assert any("more than 4 influences" in w for w in warnings)
    assert np.allclose(mesh.weights.sum(1), 1) and np.allclose(mesh.weights[0], np.array([1, 0.3, 0.2, 0.1]) / 1.6)


def mixamo_avatar(tmp_path, skip=None, morphs=None):
    names, parents, offsets = zip(*MIXAMO, strict=True)
    write_avatar(tmp_path / "mixy.glb", chain_skeleton(list(names), list(parents), list(offsets)), morphs)
    (tmp_path / "mixy.xml").write_text(mixamo_configuration("mixy.glb", skip))
    return tmp_path / "mixy.xml"


def test_bring_your_own_avatar_passes_the_check(tmp_path):
    result = run_embr("character", "check", str(mixamo_avatar(tmp_path)))
    assert result.returncode == 0, result.stdout + result.stderr
    assert "Mixy: every EMBR name the original scripts need resolves" in result.stdout
    assert "missing poses (used by original scripts)" in result.stdout  # reported, not required


def test_an_unmapped_name_is_named_by_the_check(tmp_path):
    result = run_embr("character", "check", str(mixamo_avatar(tmp_path, skip="leyeEnd")))
    assert result.returncode != 0
    assert "unknown joint 'leyeEnd' in joint group 'leye'" in result.stderr


def test_text_gltf_with_an_external_buffer(tmp_path):
    write_avatar(tmp_path / "tiny.glb", THREE, {"smile": (2, (0.0, -0.01, 0.0))})
    gltf = pygltflib.GLTF2().load(str(tmp_path / "tiny.glb"))
    gltf.convert_buffers(pygltflib.BufferFormat.BINFILE)
    gltf.save(str(tmp_path / "tiny.gltf"))
    assert (tmp_path / "tiny.gltf").read_text().lstrip().startswith("{")
    skeleton, mesh, _ = read_gltf(tmp_path / "tiny.gltf")
    assert skeleton.joint_names == ("root", "spine", "head") and mesh.morph_names == ("smile",)


def test_an_avatar_with_arkit_shapes_lip_syncs_with_them(tmp_path):
    pytest.importorskip("embr_speech_espeak", reason="embr-speech-espeak is not installed")
    head = [name for name, *_ in MIXAMO].index("mixamorig:Head")
    shapes = {name: (head, (0.0, 0.0, -0.01)) for name in ("jawOpen", "mouthClose", "mouthFunnel", "mouthPucker")}
    config = mixamo_avatar(tmp_path, morphs=shapes)
    (tmp_path / "s.embr").write_text(
        "BEGIN SPEECH\n  SPEECH_ID:s CHARACTER:Mixy START:+200 VOICE:en-us\n  TEXT:Hello, I am Bob.\nEND\n"
    )
    result = run_embr("bake", str(tmp_path / "s.embr"), "-o", str(tmp_path / "t.npz"), "--character", str(config))
    assert result.returncode == 0, result.stderr
    track = PoseTrack.load(tmp_path / "t.npz")
    weights = {m: track.morph_weights[:, track.morph_names.index(m)] for m in shapes}
    assert weights["jawOpen"].max() >= 0.3 and weights["mouthClose"].max() >= 0.3  # "Hello", the /b/ of "Bob"
    assert weights["jawOpen"][0] == 0 and weights["jawOpen"][-1] <= 0.05  # from rest, back to rest
