"""The EMBR character configuration XML: safe parsing, the corpus files, located errors, extensions."""

import numpy as np
import pytest

from embr_kernel.assets.bvh import read_bvh
from embr_kernel.assets.embr_config import parse_config, read_config
from embr_kernel.assets.loader import build_character, load_character
from embr_kernel.core.errors import AssetError
from embr_kernel.core.face import FaceUnits
from embr_kernel.core.skeleton import Skeleton
from embr_kernel.output.skinning import MeshWeights, landmarks

from .avatars import box_mesh
from .conftest import run_embr

CORPUS = [
    "BenSignLanguage-characterConfiguration.xml",
    "linuxBuild-characterConfiguration.xml",
    "macBuild-characterConfiguration.xml",
    "win32Build-characterConfiguration.xml",
]


@pytest.fixture
def amber_skeleton(shared):
    return read_bvh(shared / "corpus/embr/bvh/poseNeutral.bvh").skeleton()


@pytest.mark.parametrize("name", CORPUS)
def test_corpus_configurations_load_on_the_amber_skeleton(shared, amber_skeleton, name):
    path = shared / "corpus/embr/config" / name
    for spec in read_config(path):
        character = load_character(path, spec.name, skeleton=amber_skeleton)
        assert {"rarm", "larm", "leye", "reye", "head", "headNeck", "lhand", "rhand", "all", "eyes"} <= set(
            character.groups
        )
        assert character.chains["rarm"].solver == "analytic-arm" and character.chains["rarm"].swivel
        assert character.chains["leye"].solver == "look-at"
        assert "lhand" not in character.chains  # a hand is a group, not a chain
        assert character.autonomous_defaults["blinkProbability"] == 4000.0
        assert "blushing" in character.layout.shader_names
        assert any(b.name == "blinking" and b.trigger == "random" for b in character.behaviours)


def test_limits_are_read_in_radians_per_axis(shared, amber_skeleton):
    character = load_character(
        shared / "corpus/embr/config/macBuild-characterConfiguration.xml", "Amber", skeleton=amber_skeleton
    )
    arm = character.chains["rarm"]
    names = [character.skeleton.joint_names[j] for j in arm.joints]
    assert names == ["rclavicle", "rhumerus", "rradius", "rhand"]
    humerus = names.index("rhumerus")
    assert np.allclose(np.degrees(arm.limits.lower[humerus]), [-60, -120, 15])
    assert np.allclose(np.degrees(arm.limits.upper[humerus]), [75, 120, 100])
    radius = names.index("rradius")
    assert list(arm.limits.free[radius]) == [False, True, True]


def test_the_older_rig_finger_names_are_read_with_a_warning(shared, amber_skeleton):
    character = load_character(
        shared / "corpus/embr/config/linuxBuild-characterConfiguration.xml", skeleton=amber_skeleton
    )
    assert character.skeleton.joint_names[character.group("lhand").joints[0]].endswith(".Left")
    assert any("'l1Mcp' (the older Amber rig's name) read as '1Mcp.Left'" in w for w in character.warnings)


def test_linux_build_breathing_is_read(shared, amber_skeleton):
    character = load_character(
        shared / "corpus/embr/config/linuxBuild-characterConfiguration.xml", skeleton=amber_skeleton
    )
    breathing = next(b for b in character.behaviours if b.name == "breathing")
    assert breathing.trigger == "periodic" and breathing.frequency == "breathingFrequency"
    keys = breathing.morph_animations[0].keys
    assert [(m, t, v) for m, t, v in keys] == [
        ("inspire", 0.0, 0.5),
        ("inspire", 0.25, 1.0),
        ("inspire", 0.75, 0.0),
        ("inspire", 1.0, 0.5),
    ]


def test_the_malformed_corpus_file_fails_with_file_and_line(shared):
    path = shared / "corpus/embr/config/BenSignLanguage-characterConfiguration-CorrelationMap.xml"
    with pytest.raises(AssetError) as error:
        read_config(path)
    assert str(error.value).startswith(f"{path}:322:22: not well-formed XML: Opening and ending tag mismatch")


def test_external_entities_are_refused(tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("password")
    path = tmp_path / "xxe.xml"
    path.write_text(
        f'<?xml version="1.0"?>\n<!DOCTYPE characters [<!ENTITY leak SYSTEM "file://{secret}">]>\n'
        '<characters><character name="&leak;"><upVector>Z</upVector></character></characters>\n'
    )
    with pytest.raises(AssetError, match=r"xxe.xml:2:23: the document declares entities .* refused"):
        read_config(path)


def test_entity_expansion_bombs_are_refused(tmp_path):
    entities = '<!ENTITY lol "lol">' + "".join(
        f'<!ENTITY lol{i} "{"&lol" + str(i - 1) + ";" if i > 1 else "&lol;"}'
        f'{("&lol" + str(i - 1) + ";") * 9 if i > 1 else "&lol;" * 9}">'
        for i in range(1, 10)
    )
    path = tmp_path / "laughs.xml"
    path.write_text(
        f'<?xml version="1.0"?>\n<!DOCTYPE characters [{entities}]>\n'
        '<characters><character name="&lol9;"/></characters>\n'
    )
    with pytest.raises(AssetError, match="declares entities"):
        read_config(path)


SMALL = """<characters xmlns:embr="urn:embr-python:character:1">
  <character name="Tiny">
    <upVector>Z</upVector>
    <embr:alias name="rhand" joint="hand_r"/>
    <kinematics>
      <jointGroups>
        <jointGroup id="rarm">
          <joints>
            <joint id="shoulder_r"><DOFS><DOF axis="Zaxis" lowerLimit="0" upperLimit="90"/></DOFS></joint>
            <joint id="rhand"/>
          </joints>
        </jointGroup>
      </jointGroups>
      <kinematicProperties/>
    </kinematics>
  </character>
</characters>
"""


def tiny_skeleton():
    return Skeleton(
        ["root", "shoulder_r", "elbow_r", "hand_r"],
        [-1, 0, 1, 2],
        np.tile([0, 0, 0, 1.0], (4, 1)),
        [[0, 0, 0], [0.2, 0, 0.5], [0, 0, -0.3], [0, 0, -0.3]],
    )


def test_aliases_resolve_and_chains_span_the_path():
    (spec,) = parse_config(SMALL.encode(), "tiny.xml")
    character = build_character(spec, tiny_skeleton())
    assert character.joint("rhand") == 3
    chain = character.chains["rarm"]
    assert chain.joints == (1, 2, 3) and chain.solver == "analytic-arm"
    assert list(chain.limits.free[:, 2]) == [True, False, False]  # the elbow is locked: not listed
    assert np.isclose(chain.limits.gain[0, 2], 1.0)  # the original's default gain


def test_unknown_names_are_all_reported_with_lines_and_the_closest():
    text = SMALL.replace('joint id="shoulder_r"', 'joint id="shoulderr"').replace('joint="hand_r"', 'joint="handr"')
    (spec,) = parse_config(text.encode(), "tiny.xml")
    with pytest.raises(AssetError) as error:
        build_character(spec, tiny_skeleton())
    lines = str(error.value).splitlines()
    assert (
        lines[0]
        == "tiny.xml:4: alias 'rhand' names joint 'handr', which the given skeleton lacks (did you mean 'hand_r'?)"
    )
    assert lines[1].startswith(
        "tiny.xml:9: unknown joint 'shoulderr' in joint group 'rarm' (did you mean 'shoulder_r'?)"
    )


@pytest.mark.parametrize(
    "change, line, message",
    [
        (('axis="Zaxis"', 'axis="Waxis"'), 9, "DOF axis must be Xaxis, Yaxis or Zaxis, got 'Waxis'"),
        (('lowerLimit="0"', 'lowerLimit="zero"'), 9, "attribute lowerLimit of <DOF> must be a number, got 'zero'"),
        (
            ('<embr:alias name="rhand" joint="hand_r"/>', "<embr:aliass/>"),
            4,
            "unknown element <embr:aliass> in <character>",
        ),
        (("<upVector>Z</upVector>", "<upVector>Y</upVector>"), 3, "upVector 'Y' is not supported; agent space is Z up"),
    ],
)
def test_malformed_elements_are_located(change, line, message):
    with pytest.raises(AssetError) as error:
        parse_config(SMALL.replace(*change).encode(), "tiny.xml")
    assert str(error.value) == f"tiny.xml:{line}: {message}"


def test_check_runs_on_a_configuration_file(shared, tmp_path):
    result = run_embr(
        "character",
        "check",
        str(shared / "corpus/embr/config/macBuild-characterConfiguration.xml"),
        "--skeleton",
        str(shared / "corpus/embr/bvh/poseNeutral.bvh"),
    )
    assert result.returncode == 0, result.stderr
    assert "Amber: every EMBR name the original scripts need resolves" in result.stdout
    bad = run_embr(
        "character",
        "check",
        str(shared / "corpus/embr/config/BenSignLanguage-characterConfiguration-CorrelationMap.xml"),
    )
    assert bad.returncode == 2 and ":322:22: not well-formed XML" in bad.stderr and "Traceback" not in bad.stderr


FACE = SMALL.replace(
    '<embr:alias name="rhand" joint="hand_r"/>',
    '<embr:alias name="rhand" joint="hand_r"/>\n'
    '    <embr:landmark name="chin" vertex="5"/>\n'
    '    <embr:morph name="Phonaah"><embr:mix morph="jawOpen" weight="0.6"/></embr:morph>\n'
    '    <embr:morph name="PhonB,M,P"><embr:mix morph="mouthClose" weight="0.7"/></embr:morph>\n'
    '    <embr:morph name="ExpSmileOpen" max="1.51"><embr:mix morph="mouthSmileLeft" weight="0.8"/>'
    '<embr:mix morph="jawOpen" weight="0.5"/></embr:morph>',
)


def _face():
    skeleton = tiny_skeleton()
    morphs = {"jawOpen": (1, (0, 0, -0.01)), "mouthClose": (1, (0, 0, 0.01)), "mouthSmileLeft": (1, (0.01, 0, 0))}
    (spec,) = parse_config(FACE.encode(), "tiny.xml")
    return spec, skeleton, box_mesh(skeleton, morphs)


def test_landmarks_name_mesh_vertices_and_are_skinned_at_any_pose():
    spec, skeleton, mesh = _face()
    character = build_character(spec, skeleton, mesh)
    assert character.landmarks == {"chin": 5} and character.describe()["mesh"]["landmarks"] == {"chin": 5}
    rest = character.rest_pose()
    turned = character.rest_pose()
    turned.rotation[0] = [0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)]  # the root a quarter turn about Z
    (at_rest, moved), *_ = landmarks(character, [rest, turned], ["chin"]).transpose(1, 0, 2)
    assert np.allclose(at_rest, mesh.positions[5]) and np.allclose(moved[:2], [-at_rest[1], at_rest[0]])
    with pytest.raises(ValueError, match="names no landmark nose"):
        landmarks(character, [rest], ["nose"])


@pytest.mark.parametrize(
    "vertex, message",
    [("99", "tiny.xml:5: landmark 'chin': vertex 99 is not in the mesh (16 vertices)"), ("1.5", "must be a vertex")],
)
def test_a_landmark_off_the_mesh_is_a_located_error(vertex, message):
    skeleton = tiny_skeleton()
    with pytest.raises(AssetError, match=message.replace("(", r"\(").replace(")", r"\)")):
        (spec,) = parse_config(FACE.replace('vertex="5"', f'vertex="{vertex}"').encode(), "tiny.xml")
        build_character(spec, skeleton, box_mesh(skeleton, {"jawOpen": (1, (0, 0, -0.01))}))


def test_visemes_and_expressions_add_per_face_unit_clamped():
    spec, skeleton, mesh = _face()
    character = build_character(spec, skeleton, mesh)
    weights = MeshWeights(character)
    names, units = character.layout.morph_names, list(mesh.morph_names)
    pose = np.zeros(len(names))
    pose[names.index("ExpSmileOpen")] = 1.0
    smile = weights(pose)
    pose[names.index("Phonaah")] = 1.0  # speaking while smiling: the jaw adds, the smile stays
    both = weights(pose)
    assert both[units.index("mouthSmileLeft")] == pytest.approx(smile[units.index("mouthSmileLeft")]) == 0.8
    assert both[units.index("jawOpen")] == pytest.approx(1.0)  # 0.5 + 0.6, clamped to ARKit's range
    pose[:] = 0.0
    pose[names.index("PhonB,M,P")] = 1.0  # a bilabial alone: mouthClose has no jaw to close
    assert weights(pose)[units.index("mouthClose")] == 0.0
    pose[names.index("Phonaah")] = 0.5
    assert weights(pose)[units.index("mouthClose")] == pytest.approx(0.3)  # closes what the jaw opened
    plain = FaceUnits(["mouth-open", "custom"])  # no ARKit units: mixed weights as they are
    assert np.array_equal(plain(np.array([[1.7, -0.2]])), [[1.7, -0.2]])
