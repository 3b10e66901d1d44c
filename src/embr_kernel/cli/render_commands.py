"""``embr snapshot``, ``embr render``, ``embr view`` and ``embr track``: drawing characters and tracks
with the configured renderer."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import click

from embr_kernel.assets import files
from embr_kernel.cli.main import Checked, F, OutputPath, current_kernel
from embr_kernel.core.errors import ConfigError, EmbrError
from embr_kernel.core.pose import Channel, Pose
from embr_kernel.output.camera import Camera
from embr_kernel.output.renderer import SceneCharacter
from embr_kernel.output.track import Scene
from embr_kernel.plugin_system.config_keys import FPS_RANGE, MAX_SECONDS, Number, frame_size, parse_number
from embr_kernel.plugin_system.hookspecs import hookimpl

if TYPE_CHECKING:
    from embr_kernel.core.character import Character
    from embr_kernel.output.player import PoseSource
    from embr_kernel.output.renderer import RendererSession

#: ``--fps`` of the commands that draw or make tracks.
FPS = Checked(Number(*FPS_RANGE))


def parse_assignments(items: Iterable[str], what: str) -> dict[str, float]:
    """``NAME=VALUE`` items (``--morph``, ``--shader``) as {name: value}; each value a plain, finite number."""
    values: dict[str, float] = {}
    for item in items:
        name, sep, value = item.rpartition("=")
        if not sep or not name:
            raise ConfigError(f"--{what} expects NAME=VALUE, got '{item}'")
        values[name] = float(parse_number(value, f"--{what} {name}"))
    return values


def open_session(
    renderer: str | None, characters: Sequence[SceneCharacter], size: tuple[int, int], window: bool = False
) -> RendererSession:
    kernel = current_kernel()
    name = renderer or kernel.config["renderer"]
    implementation = kernel.renderers.get(name)
    return implementation.open(characters, size, kernel.options("renderer", name), window=window)


def character_options(help_text: str) -> Callable[[F], F]:
    """The --character, --skeleton and --poses options of every command that makes characters."""

    def decorate(function: F) -> F:
        for option in reversed(
            [
                click.option("--character", metavar="NAME|FILE.xml", help=help_text),
                click.option(
                    "--skeleton",
                    metavar="FILE.bvh[:FRAME]",
                    help="The skeleton of a configured character that names none: that BVH frame "
                    "(default 0) is its rest pose.",
                ),
                click.option(
                    "--poses",
                    multiple=True,
                    metavar="DIR",
                    help="A folder of BVH files, each added as a stored pose and a clip (repeatable).",
                ),
            ]
        ):
            function = option(function)
        return function

    return decorate


def _scene_characters(
    scene: Scene, character: str | None = None, skeleton: str | None = None, poses: Iterable[str | Path] = ()
) -> list[SceneCharacter]:
    """The characters to draw ``scene``'s tracks on: a track of an instance the options (or
    embr.toml) make from a configuration is drawn on that configuration's character, any other on
    the installed character of its type."""
    from embr_kernel.engine.scene import scene_from_config

    kernel = current_kernel()
    configured = {
        s.name: s for s in scene_from_config(kernel, character, skeleton, poses) if s.configuration is not None
    }
    characters: list[SceneCharacter] = []
    for track in scene.tracks:
        spec = configured.get(track.character)
        if spec is not None and spec.character == track.character_type:
            loaded = spec.load(kernel)
        else:
            loaded = kernel.character(track.character_type)
        problems = track.check(loaded)
        if problems:
            hint = (
                ""
                if spec is not None
                else (
                    " (a track baked on a character configuration is drawn with the "
                    "same --character FILE.xml and --skeleton)"
                )
            )
            raise EmbrError(f"track of '{track.character}': " + "; ".join(problems) + hint)
        characters.append(SceneCharacter(track.character, loaded, scene.placement(track.character)))
    return characters


def camera_for(text: str | None, characters: Sequence[SceneCharacter]) -> Camera:
    return Camera.parse(text or current_kernel().config["camera"], [(c.character, c.placement) for c in characters])


def render_options(function: F) -> F:
    """The --renderer, --size and --camera options of every command that draws."""
    for option in reversed(
        [
            click.option("--renderer", metavar="NAME", help="Renderer (default: embr.toml's renderer)."),
            click.option(
                "--size",
                metavar="WxH",
                type=Checked(frame_size, "size", keep_text=True),
                help="Frame size (default: embr.toml's size, 640x480).",
            ),
            click.option("--camera", metavar="PRESET|x,y,z@tx,ty,tz", help="upper, full, face, or position@target."),
        ]
    ):
        function = option(function)
    return function


def render_scene(
    scene: Scene,
    output: str | Path,
    fps: float | None = None,
    renderer: str | None = None,
    size: str | None = None,
    camera: str | None = None,
    characters: Sequence[SceneCharacter] | None = None,
    audio: bool = True,
) -> None:
    """Render every frame of ``scene`` to ``output`` (MP4, GIF, PNG or a folder), with a progress bar;
    ``characters``: the scene's (SceneCharacters), when the caller has them; a video has the
    tracks' audio as its sound unless ``audio`` is false."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    from embr_kernel.output.player import render_offline, scene_source
    from embr_kernel.output.soundtrack import scene_audio
    from embr_kernel.output.video import FrameWriter, kind_of

    kernel = current_kernel()
    characters = characters if characters is not None else _scene_characters(scene)
    pixels = frame_size(size or kernel.config["size"])
    rate = fps or scene.fps
    sound = scene_audio(scene) if audio and kind_of(output) == "video" else None
    session = open_session(renderer, characters, pixels)
    try:
        source = scene_source(scene, [c.character.layout for c in characters])
        with (
            FrameWriter(output, pixels, rate, sound) as writer,
            Progress(
                TextColumn("rendering"),
                BarColumn(),
                TextColumn("{task.completed}/{task.total} frames"),
                TimeRemainingColumn(),
                transient=True,
            ) as progress,
        ):
            task = progress.add_task("render", total=max(1, int(round(scene.duration * rate)) + 1))
            stats = render_offline(
                session,
                source,
                camera_for(camera, characters),
                scene.duration,
                rate,
                writer,
                lambda done, total: progress.update(task, completed=done),
            )
    finally:
        session.close()
    click.echo(
        f"wrote {output}: {stats.frames} frames, {stats.frames / rate:.2f} s at {rate:g} fps "
        f"(rendered at {stats.fps:.1f} fps){', with sound' if sound else ''}"
    )


def draw_still(
    character: SceneCharacter,
    pose: Pose,
    output: str | Path,
    renderer: str | None = None,
    size: str | None = None,
    camera: str | None = None,
) -> None:
    """Draw one pose of one character to a PNG."""
    from PIL import Image

    width, height = frame_size(size or current_kernel().config["size"])
    session = open_session(renderer, [character], (width, height))
    try:
        image = session.draw([pose], camera_for(camera, [character]))
    finally:
        session.close()
    assert image is not None  # an offscreen session returns the frame (a window's returns None)
    with files.replacing(output) as temporary:
        Image.fromarray(image).save(temporary, format="PNG")
    click.echo(f"wrote {output} ({width}x{height})")


def show_live(
    characters: Sequence[SceneCharacter],
    source: PoseSource,
    duration: float,
    loop: bool = True,
    seconds: float | None = None,
    renderer: str | None = None,
    size: str | None = None,
    camera: str | None = None,
    clock=None,
) -> None:
    """Play ``source`` (t → poses of ``characters``) in a window until it closes (or ``seconds``),
    timed by ``clock`` (seconds; default: the wall clock)."""
    from embr_kernel.output.player import play_live

    session = open_session(renderer, characters, frame_size(size or current_kernel().config["size"]), window=True)
    placed = [(c.character, c.placement) for c in characters]
    try:
        stats = play_live(
            session,
            source,
            camera_for(camera, characters),
            duration,
            lambda p: Camera.preset(p, placed),
            loop=loop,
            clock=clock or time.perf_counter,
            max_seconds=seconds,
        )
    finally:
        session.close()
    click.echo(f"shown {stats.frames} frames in {stats.seconds:.1f} s ({stats.fps:.1f} fps)")


@click.command("snapshot")
@character_options("Character (default: embr.toml's character); of a configuration FILE.xml, its first.")
@click.option("--pose", "pose_names", multiple=True, metavar="NAME", help="Stored pose(s) to apply, in order.")
@click.option("--morph", "morphs", multiple=True, metavar="NAME=W", help="A morph weight.")
@click.option("--shader", "shaders", multiple=True, metavar="NAME=V", help="A shader parameter, e.g. blushing=1.")
@render_options
@click.option("-o", "--output", type=OutputPath(), required=True, help="The PNG to write.")
def snapshot(
    character: str | None,
    skeleton: str | None,
    poses: tuple[str, ...],
    pose_names: tuple[str, ...],
    morphs: tuple[str, ...],
    shaders: tuple[str, ...],
    renderer: str | None,
    size: str | None,
    camera: str | None,
    output: Path,
) -> None:
    """Draw one still of a character (its rest pose, plus poses, morphs and shader values)."""
    from embr_kernel.engine.scene import character_instances

    files.check_output(output)
    kernel = current_kernel()
    spec = character_instances(kernel, character, skeleton, poses)[0]
    loaded = spec.load(kernel)
    pose = posed(loaded, pose_names, parse_assignments(morphs, "morph"), parse_assignments(shaders, "shader"))
    draw_still(SceneCharacter(spec.name, loaded), pose, output, renderer, size, camera)


def posed(
    character: Character, pose_names: Sequence[str], morphs: Mapping[str, float], shaders: Mapping[str, float]
) -> Pose:
    """``character``'s rest pose with its stored poses ``pose_names`` applied in order, then these
    morph weights and shader values."""
    pose = character.rest_pose()
    for name in pose_names:
        character.apply(pose, character.pose(name))
    for channel, values in ((Channel.MORPH, morphs), (Channel.SHADER, shaders)):
        if values:
            pose[channel][character.layout.indices(channel, values)] = list(values.values())
    return pose


@click.command("render")
@click.argument("track", type=click.Path(exists=True, path_type=Path))
@click.option(
    "-o",
    "--output",
    type=OutputPath(),
    required=True,
    help="out.mp4, out.gif, out.png (first frame) or a folder/ of PNGs.",
)
@click.option("--fps", type=FPS, help="Frames per second (default: the track's).")
@click.option("--no-audio", is_flag=True, help="A video without the tracks' sound.")
@render_options
@character_options(
    "For tracks baked on a character configuration: that FILE.xml (with --skeleton where it names none)."
)
def render(track, output, fps, no_audio, renderer, size, camera, character, skeleton, poses):
    """Render a pose track (or a scene folder of tracks) to video (with the tracks' sound), GIF or
    PNG frames."""
    from embr_kernel.output.video import kind_of

    files.check_output(output, folder=kind_of(output) == "frames")
    scene = Scene.load(track)
    characters = _scene_characters(scene, character, skeleton, poses)
    render_scene(scene, output, fps, renderer, size, camera, characters, audio=not no_audio)


@click.command("view")
@click.argument("track", type=click.Path(exists=True, path_type=Path))
@click.option(
    "--seconds",
    type=Checked(Number(0.0, MAX_SECONDS, unit=" s")),
    help="Close after this long (default: when the window closes).",
)
@render_options
@character_options(
    "For tracks baked on a character configuration: that FILE.xml (with --skeleton where it names none)."
)
def view(track, seconds, renderer, size, camera, character, skeleton, poses):
    """Play a pose track in a window (space pauses, 1/2/3 camera presets, drag orbits, q closes)."""
    from embr_kernel.output.player import scene_source

    scene = Scene.load(track)
    characters = _scene_characters(scene, character, skeleton, poses)
    show_live(
        characters,
        scene_source(scene, [c.character.layout for c in characters]),
        scene.duration,
        seconds=seconds,
        renderer=renderer,
        size=size,
        camera=camera,
    )


@hookimpl
def register_commands(cli: click.Group) -> None:
    for command in (snapshot, render, view):
        cli.add_command(command)
