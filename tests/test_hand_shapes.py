"""The default character's hand shapes: the original's 77 and the project's thumbUp, from the
project's own table, matching the original's BVHs and reading as what they are."""

import numpy as np
import pytest

from embr_kernel import Kernel
from embr_kernel.assets.bvh import read_bvh
from embr_kernel.assets.retarget import joint_mapping, retarget
from embr_kernel.core import quaternion

pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")

ASL = (
    "1CL 2CL 3CL 4CL 5aCL 5bCL A ACL B BCL C CCL CbCL D E F FCL G H I ICL ILYCL J K L M N O P Q R SCL T TCL "
    "U V VaCL VbCL W X Y YCL Z"
).split()
DGS = "A B C D E F G H I J K L M N O P Q R SCH T U V W X Y Z".split()
OTHERS = "claw fist index open-relaxed open-spread open-straight purse ring".split()
ORIGINAL = [f"hands_ASL_{n}" for n in ASL] + [f"hands_DGS_{n}" for n in DGS] + [f"hands_{n}" for n in OTHERS]
FINGERS = range(1, 6)


@pytest.fixture(scope="module")
def amber():
    return Kernel().character("Amber")


def finger_joints(side):
    return [f"{n}{p}.{side}" for n in FINGERS for p in ("Cp", "Mcp", "Prox", "Dist")]


def with_shapes(character, shapes):
    """Local rotations (N, J, 4): the rest pose with each stored pose's joints."""
    rotation = np.repeat(character.rest_pose().rotation[None], len(shapes), axis=0)
    for k, shape in enumerate(shapes):
        character.apply_to(rotation[k], shape)
    return rotation


def hand_points(character, rotation, side="Left"):
    """Wrist-frame positions (N, 5, 3) of the knuckles and the fingertips of one hand, in its EMBR
    frame (+X the thumb side on the left, +Y toward the fingers, +Z the back of the hand)."""
    positions, rotations = character.skeleton.world(rotation)
    hand = character.joint("lhand" if side == "Left" else "rhand")
    frame = quaternion.to_matrix(quaternion.multiply(rotations[:, hand], character.embr_frame(hand)))

    def local(points):
        return np.einsum("nab,nfa->nfb", frame, points - positions[:, hand, None])

    knuckles = positions[:, [character.joint(f"{n}Mcp.{side}") for n in FINGERS]]
    last = [character.joint(f"{n}Dist.{side}") for n in FINGERS]
    tips = positions[:, last] + quaternion.rotate(rotations[:, last], np.array([0.0, 0.02, 0.0]))
    return local(knuckles), local(tips)


def angles(a, b):
    cos = np.sum(a * b, axis=-1) / (np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1))
    return np.degrees(np.arccos(np.clip(cos, -1, 1)))


def test_every_shape_of_the_original_and_thumb_up_is_a_stored_pose_of_both_hands(amber):
    assert len(ORIGINAL) == 77
    for name in ORIGINAL + ["hands_thumbUp"]:
        pose = amber.pose(name)
        assert pose.source == "embr-character-default"  # the package's table, not a BVH read at run time
        assert {amber.joint(j) for j in finger_joints("Left") + finger_joints("Right")} <= set(
            amber.skeleton.indices(pose.joint_names)
        ), name
    assert sum(name.startswith("hands_") for name in amber.poses) == 78


def test_the_table_is_the_packages_own():
    from embr_character_default import hand_shapes

    assert set(hand_shapes.SHAPES) == set(ORIGINAL) | {"hands_thumbUp"}
    assert all(len(rows) == len(hand_shapes.JOINTS) == 20 for rows in hand_shapes.SHAPES.values())


@pytest.fixture(scope="module")
def corpus(amber, shared):
    """The original's BVHs retargeted onto the character: local rotations (77, J, 4)."""
    bvhs = [read_bvh(shared / "corpus/embr/bvh" / f"{name}.bvh") for name in ORIGINAL]
    source = bvhs[0].skeleton()
    return retarget(source, np.concatenate([b.local_rotation()[:1] for b in bvhs]), amber, joint_mapping(source, amber))


@pytest.mark.parametrize("side", ["Left", "Right"])
def test_fingertips_point_as_in_the_original_bvhs_retargeted(amber, corpus, side):
    theirs = amber.rest_pose().rotation[None].repeat(len(ORIGINAL), axis=0)
    fingers = [amber.joint(j) for j in finger_joints(side)]
    theirs[:, fingers] = corpus[:, fingers]
    ours = with_shapes(amber, [amber.pose(name) for name in ORIGINAL])
    error = angles(hand_points(amber, ours, side)[1], hand_points(amber, theirs, side)[1])
    worst = np.unravel_index(np.argmax(error), error.shape)
    assert error.max() < 10, f"{ORIGINAL[worst[0]]}, finger {worst[1] + 1}: {error.max():.1f}°"


def reach(character, name):
    """Knuckles and fingertips of ``name``'s left hand, and how far each fingertip is beyond its
    knuckle, seen from the wrist (negative: curled back toward the wrist)."""
    knuckles, tips = (points[0] for points in hand_points(character, with_shapes(character, [character.pose(name)])))
    return knuckles, tips, np.linalg.norm(tips, axis=1) - np.linalg.norm(knuckles, axis=1)


def test_the_index_shape_points_the_index_and_curls_the_others(amber):
    knuckles, tips, out = reach(amber, "hands_index")
    straight = reach(amber, "hands_open-straight")[2]
    assert out[1] > 0.9 * straight[1] and angles(tips[1], knuckles[1]) < 15  # the index straight, along the palm
    assert np.all(out[2:] < -0.01) and np.all(tips[2:, 2] < 0)  # the others curled back into the palm


def test_the_fist_closes(amber):
    knuckles, tips, out = reach(amber, "hands_fist")
    assert np.all(out[1:] < -0.01) and np.all(tips[1:, 2] < 0)  # every finger curled into the palm
    assert tips[0, 0] < knuckles[1, 0]  # the thumb folded over them, not out to the side


def test_open_spread_spreads_the_fingers_in_the_palms_plane(amber):
    straight, spread = (
        hand_points(amber, with_shapes(amber, [amber.pose(n)]))[1][0]
        for n in ("hands_open-straight", "hands_open-spread")
    )
    fan = angles(spread[1] * [1, 1, 0], spread[4] * [1, 1, 0])
    assert fan > angles(straight[1] * [1, 1, 0], straight[4] * [1, 1, 0]) + 10
    assert np.all(np.abs(np.degrees(np.arcsin(spread[1:, 2] / np.linalg.norm(spread[1:], axis=1)))) < 25)
