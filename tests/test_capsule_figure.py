"""A character without a mesh is drawn as a capsule figure: its geometry (rigid, closed, in
proportion, the nose and pupils where the head and eyes look), the camera presets framing it,
and both renderers drawing it, on a small synthetic skeleton and on the original Amber rig."""

import numpy as np
import pytest

from embr_kernel import Kernel
from embr_kernel.core import quaternion
from embr_kernel.core.character import Character
from embr_kernel.core.placement import Placement
from embr_kernel.core.pose import Pose
from embr_kernel.core.skeleton import Skeleton
from embr_kernel.output.camera import PRESETS, Camera
from embr_kernel.output.figure import BODY, EYES, HEAD, NOSE, PUPILS, figure_mesh
from embr_kernel.output.skinning import joint_matrices, skin

from .rendering import draw, figure

SIZE = (160, 120)
RENDERERS = ["moderngl", "pyvista"]
#: (joint, parent, offset from the parent) in agent space (Z up, facing −Y, left +X), metres.
TINY = [
    ("root", None, (0, 0, 1.0)),
    ("spine1", "root", (0, 0, 0.06)),
    ("spine4", "spine1", (0, 0, 0.32)),
    ("neck", "spine4", (0, 0, 0.12)),
    ("head", "neck", (0, 0, 0.1)),
    ("headEnd", "head", (0, -0.1, 0.13)),
    ("leye", "head", (0.033, -0.08, 0.13)),
    ("leyeEnd", "leye", (0, -0.04, 0)),
    ("reye", "head", (-0.033, -0.08, 0.13)),
    ("reyeEnd", "reye", (0, -0.04, 0)),
]
for _s, _side, _x in (("l", "Left", 1), ("r", "Right", -1)):
    TINY += [
        (f"{_s}clavicle", "spine4", (0.02 * _x, 0, 0.1)),
        (f"{_s}humerus", f"{_s}clavicle", (0.15 * _x, 0, 0)),
        (f"{_s}radius", f"{_s}humerus", (0.02 * _x, 0, -0.26)),
        (f"{_s}hand", f"{_s}radius", (0, 0, -0.24)),
        (f"2Mcp.{_side}", f"{_s}hand", (0, 0, -0.08)),
        (f"2Dist.{_side}", f"2Mcp.{_side}", (0, 0, -0.05)),
        (f"hip.{_side}", "root", (0.05 * _x, 0, -0.02)),
        (f"femur.{_side}", f"hip.{_side}", (0.04 * _x, 0, -0.04)),
        (f"tibia.{_side}", f"femur.{_side}", (0, 0, -0.44)),
        (f"foot.{_side}", f"tibia.{_side}", (0, 0, -0.42)),
    ]
#: The head and eye ends look along their EMBR +Y: forward (−Y) through a half turn about Z.
LOOK_FORWARD = np.array([0.0, 0.0, 1.0, 0.0])


def renderer_available(name):
    return name in Kernel().renderers


@pytest.fixture(scope="module")
def tiny() -> Character:
    names = [n for n, _, _ in TINY]
    parents = [names.index(p) if p else -1 for _, p, _ in TINY]
    skeleton = Skeleton(names, parents, np.tile([0, 0, 0, 1.0], (len(TINY), 1)), [o for _, _, o in TINY])
    return Character("Tiny", skeleton, embr_frames={n: LOOK_FORWARD for n in ("headEnd", "leyeEnd", "reyeEnd")})


@pytest.fixture(scope="module")
def amber(shared) -> Character:
    """The original Amber rig: macBuild's configuration on poseNeutral's skeleton, at rest in its frame."""
    from embr_kernel.assets.bvh import read_bvh
    from embr_kernel.assets.loader import load_character

    bvh = read_bvh(shared / "corpus/embr/bvh/poseNeutral.bvh")
    skeleton = Skeleton(bvh.joint_names, bvh.parents, bvh.local_rotation()[0], bvh.local_translation()[0])
    return load_character(shared / "corpus/embr/config/macBuild-characterConfiguration.xml", "Amber", skeleton=skeleton)


def turned(character: Character, joint: str, euler_xyz_degrees) -> Pose:
    """The rest pose with ``joint`` turned in agent space (about its own position)."""
    pose = character.rest_pose()
    j = character.joint(joint)
    _, world = character.skeleton.world(pose.rotation)
    turn = quaternion.from_euler("xyz", [euler_xyz_degrees])[0]
    parent = world[character.skeleton.parents[j]]
    pose.rotation[j] = quaternion.multiply(quaternion.conjugate(parent), quaternion.multiply(turn, world[j]))
    return pose


def part(mesh, material: int) -> np.ndarray:
    """The vertices of one material's run of triangles."""
    (sub,) = [s for s in mesh.submeshes if s.material == material]
    return np.unique(mesh.indices[sub.start : sub.start + sub.count])


def skinned(character, pose, mesh):
    positions, _ = skin(mesh, joint_matrices(character, pose, mesh=mesh), np.zeros(0))
    return positions


def look(character, pose, joint: str) -> np.ndarray:
    """Where a joint's EMBR +Y points in ``pose``."""
    _, world = character.skeleton.world(pose.rotation)
    j = character.joint(joint)
    return quaternion.rotate(quaternion.multiply(world[j], character.embr_frame(j)), [0.0, 1.0, 0.0])


def test_the_figure_is_one_closed_rigidly_skinned_mesh(tiny):
    mesh = figure_mesh(tiny)
    assert np.all(mesh.weights[:, 0] == 1) and np.all(mesh.weights[:, 1:] == 0)  # one joint per vertex
    assert mesh.indices.max() < mesh.vertex_count and {s.material for s in mesh.submeshes} >= {BODY, HEAD, NOSE}
    a, b, c = (mesh.positions[mesh.indices[:, k]].astype(float) for k in range(3))
    face = np.cross(b - a, c - a)
    area = np.linalg.norm(face, axis=1)
    outward = np.einsum("ta,ta->t", face, mesh.normals[mesh.indices].sum(1))
    assert np.all(outward[area > 1e-9] > 0)  # every triangle faces out (renderers cull back faces)
    assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1, atol=1e-5)
    pose = tiny.rest_pose()
    assert np.allclose(skinned(tiny, pose, mesh), mesh.positions, atol=1e-5)  # built in the rest pose


def test_proportions_come_from_the_skeleton(tiny):
    mesh = figure_mesh(tiny)
    position, _ = tiny.skeleton.world(tiny.rest_pose().rotation)
    body = np.zeros(mesh.vertex_count, bool)
    body[part(mesh, BODY)] = True

    def radius(parent: str, child: str) -> float:
        """The widest a bone's capsule is about the line between its joints."""
        a, b = position[tiny.joint(parent)], position[tiny.joint(child)]
        points = mesh.positions[body & (mesh.joints[:, 0] == tiny.joint(parent))]
        along = np.clip((points - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)
        return float(np.linalg.norm(points - (a + along[:, None] * (b - a)), axis=1).max())

    torso, thigh = radius("spine1", "spine4"), radius("femur.Left", "tibia.Left")
    upper_arm, finger = radius("lhumerus", "lradius"), radius("2Mcp.Left", "2Dist.Left")
    assert torso > thigh > upper_arm > 3 * finger and finger < 0.01
    head = mesh.positions[part(mesh, HEAD)][:, 2]
    assert head.min() > position[tiny.joint("neck"), 2] and head.max() > position[tiny.joint("leye"), 2] + 0.08


def test_the_nose_and_pupils_point_where_the_head_and_eyes_look(tiny):
    mesh = figure_mesh(tiny)
    pose = turned(tiny, "head", (10, 0, 50))  # up a little and to the character's left
    eye = tiny.joint("leye")
    _, world = tiny.skeleton.world(pose.rotation)
    pose.rotation[eye] = quaternion.multiply(
        quaternion.multiply(
            quaternion.conjugate(world[tiny.joint("head")]), quaternion.from_euler("xyz", [[0, 0, -30]])[0]
        ),
        world[eye],
    )  # the left eye turned back toward the right
    at = skinned(tiny, pose, mesh)
    nose = at[part(mesh, NOSE)]
    axis = np.linalg.svd(nose - nose.mean(0))[2][0]
    assert abs(axis @ look(tiny, pose, "headEnd")) > np.cos(np.radians(1))
    pupils, eyes = part(mesh, PUPILS), part(mesh, EYES)
    left = mesh.joints[pupils, 0] == eye
    direction = at[pupils[left]].mean(0) - at[eyes[mesh.joints[eyes, 0] == eye]].mean(0)
    assert direction / np.linalg.norm(direction) @ look(tiny, pose, "leyeEnd") > np.cos(np.radians(1))
    assert look(tiny, pose, "leyeEnd") @ look(tiny, pose, "reyeEnd") < np.cos(np.radians(20))  # the eyes differ


@pytest.mark.parametrize("preset", PRESETS)
def test_the_camera_presets_frame_a_figure_without_a_mesh(tiny, preset):
    camera = Camera.preset(preset, [(tiny, Placement())])
    mesh = figure_mesh(tiny)
    surface, head = camera.project(mesh.positions, SIZE), camera.project(mesh.positions[part(mesh, HEAD)], SIZE)
    assert head[:, 1].min() >= 0 and head[:, 0].min() >= 0 and head[:, 0].max() <= SIZE[0]  # the whole head
    if preset == "full":
        assert surface[:, 1].min() >= 0 and surface[:, 1].max() <= SIZE[1]
        assert np.ptp(surface[:, 1]) > 0.8 * SIZE[1]  # filling the frame's height
    if preset == "face":
        assert head[:, 1].max() <= SIZE[1] and np.ptp(head[:, 1]) > 0.5 * SIZE[1]


@pytest.mark.parametrize("preset", PRESETS)
def test_the_presets_frame_every_character_of_a_scene(tiny, preset):
    placements = [Placement((0.7, 0, 0)), Placement((-0.7, 0, 0))]
    camera = Camera.preset(preset, [(tiny, p) for p in placements])
    mesh = figure_mesh(tiny)
    for placement in placements:
        head = mesh.positions[part(mesh, HEAD)] @ placement.matrix()[:3, :3].T + placement.position
        pixels = camera.project(head, SIZE)
        assert np.all((pixels >= 0) & (pixels <= SIZE)), placement  # each whole head in the frame


def colours(image):
    r, g, b = (image[..., k].astype(int) for k in range(3))
    inside = figure(image)
    return {"nose": inside & (r - b > 70) & (r - g > 40), "head": inside & (r - b > 12), "body": inside & (b - r > 12)}


def check_drawn(character, rest, camera):
    """A figure-shaped drawing of the rest pose: in a band of coverage, where the figure is, a warm
    head above blue hips, a nose."""
    inside = figure(rest)
    assert 0.03 < inside.mean() < 0.4
    box = camera.project(figure_mesh(character).positions, SIZE)
    (c0, r0), (c1, r1) = box.min(0).astype(int) - 3, box.max(0).astype(int) + 3
    outside = inside.copy()
    outside[max(r0, 0) : r1, max(c0, 0) : c1] = False
    assert not outside.any()
    parts = colours(rest)
    hips = camera.project(character.skeleton.world(character.rest_pose().rotation)[0][character.joint("spine1")], SIZE)[
        0
    ]
    head_rows = np.flatnonzero(parts["head"].any(1))
    assert len(head_rows) and head_rows.max() < hips[1] and parts["body"][int(hips[1]) :].any()
    assert parts["nose"].sum() > 0


@pytest.mark.parametrize("renderer", RENDERERS)
def test_both_renderers_draw_a_skeleton_only_character_and_follow_its_pose(tiny, renderer):
    if not renderer_available(renderer):
        pytest.skip(f"embr-renderer-{renderer} is not installed")
    camera = Camera.preset("full", [(tiny, Placement())])
    raised = turned(tiny, "lhumerus", (0, -100, 0))  # the left arm up to the side
    images = draw(renderer, tiny, [tiny.rest_pose(), raised], camera, SIZE)
    check_drawn(tiny, images[0], camera)
    positions, _ = tiny.skeleton.world(raised.rotation)
    for joint in ("lradius", "lhand"):
        column, row = camera.project(positions[tiny.joint(joint)], SIZE)[0].astype(int)
        patch = (slice(row - 1, row + 2), slice(column - 1, column + 2))
        assert figure(images[1])[patch].all() and not figure(images[0])[patch].any()


@pytest.mark.parametrize("renderer", RENDERERS)
def test_the_nose_shows_which_way_the_head_turns(tiny, renderer):
    if not renderer_available(renderer):
        pytest.skip(f"embr-renderer-{renderer} is not installed")
    camera = Camera.preset("face", [(tiny, Placement())])
    images = draw(renderer, tiny, [turned(tiny, "head", (0, 0, a)) for a in (-40, 0, 40)], camera, SIZE)
    noses = [np.nonzero(colours(image)["nose"])[1].mean() for image in images]
    assert noses[0] < noses[1] - 3 < noses[2] - 6  # right, ahead, left: the character's left is the image's right


@pytest.mark.parametrize("renderer", RENDERERS)
def test_the_original_amber_rig_is_drawn_as_a_figure(amber, renderer):
    if not renderer_available(renderer):
        pytest.skip(f"embr-renderer-{renderer} is not installed")
    assert amber.mesh is None
    camera = Camera.preset("upper", [(amber, Placement())])
    raised = turned(amber, "lhumerus", (0, -100, 0))
    images = draw(renderer, amber, [amber.rest_pose(), raised], camera, SIZE)
    check_drawn(amber, images[0], camera)
    hand = camera.project(amber.skeleton.world(raised.rotation)[0][amber.joint("lradius")], SIZE)[0].astype(int)
    assert figure(images[1])[hand[1], hand[0]] and not figure(images[0])[hand[1], hand[0]]
