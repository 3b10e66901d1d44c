"""``embr track``: pose tracks made from a BVH file or stored poses, and what a track holds."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from embr_kernel.assets import files
from embr_kernel.cli.main import Checked, OutputPath, current_kernel
from embr_kernel.cli.render_commands import FPS
from embr_kernel.core.errors import ConfigError, EmbrError
from embr_kernel.output.track import PoseTrack, Scene
from embr_kernel.plugin_system.config_keys import Number
from embr_kernel.plugin_system.hookspecs import hookimpl

if TYPE_CHECKING:
    from embr_kernel.plugin_system.kernel import Kernel


@click.group("track")
def track_group() -> None:
    """Pose tracks: make them from BVH files or stored poses, describe them."""


@track_group.command("from-bvh")
@click.argument("bvh", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("-o", "--output", type=OutputPath(), required=True, help="The .npz to write.")
@click.option("--character", metavar="NAME", help="Character to retarget onto (default: embr.toml's).")
@click.option(
    "--frames",
    type=click.Choice(["embr", "rest"]),
    default="embr",
    show_default=True,
    help="embr: the BVH follows the original's joint frames; rest: its rest pose matches --reference.",
)
@click.option(
    "--reference",
    metavar="POSE",
    help="With --frames rest: the character's pose matching the BVH's rest pose: a stored pose (tpose) or bind.",
)
@click.option("--up", type=click.Choice(["Z", "Y"]), default="Z", show_default=True, help="The BVH's up axis.")
@click.option("--scale", type=Checked(Number(1e-6, 1e6)), default=1.0, show_default=True, help="BVH units → metres.")
@click.option("--map", "maps", multiple=True, metavar="BVH=EMBR", help="Map a BVH joint onto an EMBR name.")
@click.option("--fps", type=FPS, help="Resample to this rate (default: the BVH's).")
def from_bvh(
    bvh: Path,
    output: Path,
    character: str | None,
    frames: str,
    reference: str | None,
    up: str,
    scale: float,
    maps: tuple[str, ...],
    fps: float | None,
) -> None:
    """A pose track of a BVH clip retargeted onto a character."""
    files.check_output(output)
    mapping = dict(item.split("=", 1) for item in maps if "=" in item)
    if len(mapping) != len(maps):
        raise ConfigError("--map expects BVH=EMBR")
    track, joints = track_from_bvh(current_kernel(), bvh, character, frames, reference, up, scale, mapping, fps)
    track.save(output)
    click.echo(f"wrote {output}: {track.frames} frames, {track.duration:.2f} s, {joints} joints from {bvh.name}")


def track_from_bvh(
    kernel: Kernel,
    bvh: Path,
    character: str | None = None,
    frames: str = "embr",
    reference: str | None = None,
    up: str = "Z",
    scale: float = 1.0,
    mapping: Mapping[str, str] | None = None,
    fps: float | None = None,
) -> tuple[PoseTrack, int]:
    """The track of ``bvh`` retargeted onto ``character`` (``frames``: ``embr`` or ``rest``, as
    ``--frames``), and how many of the character's joints it drives."""
    from embr_kernel.assets.bvh import read_bvh
    from embr_kernel.assets.retarget import clip_from_bvh

    loaded = kernel.character(character)
    base = loaded.reference_rotation(reference) if reference else None
    read = read_bvh(bvh, scale)
    clip = clip_from_bvh(read, loaded, bvh.stem, dict(mapping or {}), frames, up, reference=base)
    track = PoseTrack.from_clip(loaded, clip, fps or 1.0 / read.frame_time, character or kernel.config["character"])
    return track, len(clip.joint_names)


@track_group.command("from-pose")
@click.argument("poses", nargs=-1)
@click.option("-o", "--output", type=OutputPath(), required=True)
@click.option("--character", metavar="NAME")
@click.option(
    "--seconds", type=Checked(Number(0.0, 3600.0, unit=" s")), default=1.0, show_default=True, help="Seconds per pose."
)
@click.option("--fps", type=FPS, default=30.0, show_default=True)
def from_pose(poses: tuple[str, ...], output: Path, character: str | None, seconds: float, fps: float) -> None:
    """A track that moves through stored poses (each blended in over SECONDS) from the rest pose."""
    files.check_output(output)
    track = track_from_poses(current_kernel(), poses, character, seconds, fps)
    track.save(output)
    click.echo(f"wrote {output}: {track.frames} frames, {track.duration:.2f} s")


def track_from_poses(
    kernel: Kernel, poses: Sequence[str], character: str | None = None, seconds: float = 1.0, fps: float = 30.0
) -> PoseTrack:
    """A track from the rest pose through the stored ``poses``, each eased in over ``seconds``."""
    import numpy as np

    from embr_kernel.core import quaternion

    loaded = kernel.character(character)
    keys = [loaded.rest_pose().rotation]
    for name in poses:
        rotation = keys[-1].copy()
        loaded.apply_to(rotation, loaded.pose(name))
        keys.append(rotation)
    frames = []
    steps = max(1, int(round(seconds * fps)))
    for a, b in zip(keys, keys[1:] or keys, strict=False):  # one pair (rest, rest) without poses
        for i in range(steps):
            pose = loaded.rest_pose()
            pose.rotation = quaternion.slerp(a, b, 0.5 - 0.5 * np.cos(np.pi * i / steps))
            frames.append(pose)
    final = loaded.rest_pose()
    final.rotation = keys[-1]
    frames.append(final)
    return PoseTrack.from_poses(loaded, np.arange(len(frames)) / fps, frames, character or kernel.config["character"])


@track_group.command("info")
@click.argument("track", type=click.Path(exists=True, path_type=Path))
@click.option("--json", "as_json", is_flag=True)
def info(track: Path, as_json: bool) -> None:
    """Describe a track or scene: characters, frames, duration, and whether it matches its character."""
    rows = describe_tracks(current_kernel(), Scene.load(track))
    if as_json:
        click.echo(json.dumps(rows, indent=2))
        return
    for row in rows:
        click.echo(
            f"{row['character']} ({row['type']}): {row['frames']} frames, {row['seconds']} s at "
            f"{row['fps']} fps, {row['joints']} joints, {row['morphs']} morphs"
            + "".join(f"\n  problem: {p}" for p in row["problems"])
        )


def describe_tracks(kernel: Kernel, scene: Scene) -> list[dict[str, Any]]:
    """Per track of ``scene``: its instance and character, size, and what does not match that character."""
    rows = []
    for t in scene.tracks:
        try:
            problems = t.check(kernel.character(t.character_type))
        except EmbrError as error:
            problems = [str(error)]
        rows.append(
            {
                "character": t.character,
                "type": t.character_type,
                "frames": t.frames,
                "seconds": round(t.duration, 3),
                "fps": round(t.fps, 3),
                "joints": len(t.joint_names),
                "morphs": len(t.morph_names),
                "problems": problems,
            }
        )
    return rows


@hookimpl
def register_commands(cli: click.Group) -> None:
    cli.add_command(track_group)
