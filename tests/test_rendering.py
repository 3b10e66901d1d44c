"""Pixel tests of both renderers, headless and small: figure, detail, light, shader parameters,
morphs, poses, and the two renderers agreeing."""

import numpy as np
import pytest

from embr_kernel import Channel, Kernel
from embr_kernel.core.placement import Placement
from embr_kernel.output.camera import Camera

from .rendering import SIZE, draw, figure, luminance, region

pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")


def renderer_available(name):
    return name in Kernel().renderers


@pytest.fixture(scope="module")
def amber():
    return Kernel().character("Amber")


def camera(amber, preset):
    return Camera.preset(preset, [(amber, Placement())])


@pytest.mark.parametrize("renderer", ["moderngl", "pyvista"])
def test_the_rest_pose_draws_a_lit_detailed_figure(amber, renderer):
    if not renderer_available(renderer):
        pytest.skip(f"embr-renderer-{renderer} is not installed")
    (image,) = draw(renderer, amber, [amber.rest_pose()], "full")
    inside = figure(image)
    positions, _ = amber.skeleton.world(amber.rest_pose().rotation)
    rows, columns = region(camera(amber, "full"), positions, pad=12)
    box = np.zeros_like(inside)
    box[rows, columns] = True
    assert 0.05 < inside.mean() < 0.5 and inside[~box].mean() < 0.01  # a figure, where the skeleton is
    light = luminance(image)[inside]
    assert light.std() > 18  # surface detail: eyes, lips, hair, clothes, shading
    rows_with_figure = np.flatnonzero(inside.any(1))
    torso = slice(rows_with_figure[0] + len(rows_with_figure) // 4, rows_with_figure[0] + len(rows_with_figure) // 2)
    columns = np.flatnonzero(inside[torso].any(0))
    middle = (columns[0] + columns[-1]) // 2
    lum = luminance(image)
    left, right = (
        lum[torso, columns[0] : middle][inside[torso, columns[0] : middle]],
        lum[torso, middle : columns[-1]][inside[torso, middle : columns[-1]]],
    )
    assert abs(left.mean() - right.mean()) > 4  # the key light comes from one side


def shader_pose(amber, name, value):
    pose = amber.rest_pose()
    pose.shader[amber.layout.indices(Channel.SHADER, [name])] = value
    return pose


@pytest.mark.parametrize("renderer", ["moderngl", "pyvista"])
def test_blushing_reddens_the_cheeks(amber, renderer):
    if not renderer_available(renderer):
        pytest.skip(f"embr-renderer-{renderer} is not installed")
    plain, blush = draw(renderer, amber, [shader_pose(amber, "blushing", 0), shader_pose(amber, "blushing", 1)], "face")
    cheeks = amber.mesh.positions[amber.mesh.masks["cheeks"] > 0.6]
    rows, columns = region(camera(amber, "face"), cheeks, pad=0)

    def redness(image):
        patch = image[rows, columns].astype(float)
        return (patch[..., 0] - (patch[..., 1] + patch[..., 2]) / 2).mean()

    assert redness(blush) > redness(plain) + 8
    forehead = (slice(rows.start - 30, rows.start - 20), columns)
    assert np.abs(blush[forehead].astype(float) - plain[forehead]).mean() < 1  # only the cheeks


def test_paling_desaturates_the_face(amber):
    plain, pale = draw("moderngl", amber, [shader_pose(amber, "paling", 0), shader_pose(amber, "paling", 1)], "face")
    skin = figure(plain) & (luminance(plain) > 120)

    def saturation(image):
        pixels = image[skin].astype(float)
        return (pixels.max(1) - pixels.min(1)).mean()

    assert saturation(pale) < saturation(plain) - 10


@pytest.mark.parametrize("renderer", ["moderngl", "pyvista"])
def test_a_smile_changes_the_mouth(amber, renderer):
    if not renderer_available(renderer):
        pytest.skip(f"embr-renderer-{renderer} is not installed")
    smile = amber.rest_pose()
    smile.morph[amber.morph("ExpSmileOpen")] = 1.0
    plain, smiling = draw(renderer, amber, [amber.rest_pose(), smile], "face")
    moved = amber.morph_matrix()[amber.morph("ExpSmileOpen")] @ amber.mesh.morph_deltas.reshape(
        len(amber.mesh.morph_names), -1
    )
    mouth = amber.mesh.positions[np.linalg.norm(moved.reshape(-1, 3), axis=1) > 0.003]
    rows, columns = region(camera(amber, "face"), mouth)
    changed = np.abs(smiling[rows, columns].astype(float) - plain[rows, columns]).sum(-1) > 30
    assert changed.mean() > 0.1


def test_a_raised_arm_moves_pixels_where_the_arm_goes(amber):
    raised = amber.rest_pose()
    amber.apply(raised, amber.pose("tpose"))
    rest, tpose = draw("moderngl", amber, [amber.rest_pose(), raised], "full")
    positions, _ = amber.skeleton.world(raised.rotation)
    elbow = camera(amber, "full").project(positions[amber.joint("lradius")], SIZE)[0].astype(int)
    patch = (slice(elbow[1] - 2, elbow[1] + 3), slice(elbow[0] - 2, elbow[0] + 3))
    assert figure(tpose)[patch].mean() > 0.8 and figure(rest)[patch].mean() < 0.2


def test_moderngl_and_pyvista_silhouettes_agree(amber):
    if not renderer_available("pyvista"):
        pytest.skip("embr-renderer-pyvista is not installed")
    pose = amber.rest_pose()
    amber.apply(pose, amber.pose("joy"))
    (gl,) = draw("moderngl", amber, [pose], "full")
    (vtk,) = draw("pyvista", amber, [pose], "full")
    a, b = figure(gl), figure(vtk)
    assert (a & b).sum() / (a | b).sum() >= 0.9


def test_a_character_brings_its_own_shader_effect(tmp_path):
    from embr_kernel.assets.loader import load_character

    from .avatars import chain_skeleton, write_avatar

    skeleton = chain_skeleton(["root", "spine", "head"], [-1, 0, 1], [[0, 0, 0.9], [0, 0, 0.3], [0, 0, 0.4]])
    write_avatar(tmp_path / "tiny.glb", skeleton)
    (tmp_path / "green.glsl").write_text("colour = mix(colour, vec3(0.0, 1.0, 0.0), clamp(value * mask, 0.0, 1.0));")
    (tmp_path / "tiny.xml").write_text(
        '<characters xmlns:embr="urn:embr-python:character:1"><character name="Tiny"><upVector>Z</upVector>'
        '<embr:avatar file="tiny.glb"/><shaders><shaderParameters>'
        '<shaderParameter name="greening" initialValue="0" embr:region="cheeks" embr:glsl="green.glsl"/>'
        "</shaderParameters></shaders></character></characters>"
    )
    tiny = load_character(tmp_path / "tiny.xml")
    view = Camera((0.3, -2.5, 1.6), (0.0, 0.0, 1.6), fov=40)
    plain, green = tiny.bind_pose(), tiny.bind_pose()
    green.shader[0] = 1.0
    images = draw("moderngl", tiny, [plain, green], view)
    inside = figure(images[0])
    greenness = [(im[inside][:, 1].astype(float) - im[inside][:, 0]).mean() for im in images]
    assert inside.any() and greenness[1] > greenness[0] + 20
