"""The EMBR character configuration XML: safe parsing, the corpus files, located errors, extensions."""

import numpy as np
import pytest

from embr_kernel.assets.bvh import read_bvh
from embr_kernel.assets.embr_config import parse_config, read_config
from embr_kernel.assets.loader import build_character, load_character
from embr_kernel.core.errors import AssetError
from embr_kernel.core.skeleton import Skeleton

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
