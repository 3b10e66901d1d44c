"""The default character of EMBR for Python: a CC0 MakeHuman-based avatar that answers to the
original scripts' ``Amber`` and ``Alfonse``.

Its data (``data/default.glb``, ``data/character.xml``) is built by ``builder/build.py`` from the
CC0 assets of the ``anny`` wheel; the hand shapes, postures and idle clips are written here.
Options (``[characters.default]`` in embr.toml): ``poses`` and ``clips``, folders of BVH files in
the original joint-frame convention (the Amber/Alfonse/Max skeleton) to add as stored poses /
clips, each file under its name.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import click

import embr_kernel as embr
from embr_kernel.assets.loader import load_character
from embr_kernel.core.character import Character

from . import hands, idle, postures

DATA = Path(__file__).parent / "data"
CONFIGURATION = DATA / "character.xml"


def _poses():
    poses = {"neutral": postures.neutral, "tpose": postures.tpose}
    poses.update({name: (lambda c, n=name: hands.hand_shape(c, n)) for name in hands.SHAPES})
    poses.update({name: (lambda c, n=name: postures.posture(c, n)) for name in postures.POSTURES})
    return poses


def _clips():
    clips = {name: (lambda c, n=name: idle.idle_clip(c, n)) for name in idle.KEYS}
    clips["inspire"] = idle.inspire_clip
    return clips


@functools.lru_cache(maxsize=8)
def _load(poses: tuple[str, ...], clips: tuple[str, ...]) -> Character:
    libraries = [("poses", Path(p)) for p in poses] + [("clips", Path(p)) for p in clips]
    return load_character(CONFIGURATION, extra_poses=_poses(), extra_clips=_clips(), libraries=libraries)


class DefaultCharacter:
    name = "default"
    aliases = ("Amber", "Alfonse")
    options: Mapping[str, list[str]] = {"poses": [], "clips": []}

    def load(self, options: Mapping[str, Any] | None = None) -> Character:
        merged = {**self.options, **(options or {})}
        return _load(tuple(merged["poses"]), tuple(merged["clips"]))

    def builders(self):
        """The hand shapes, postures and idle clips written here, for any character with the
        original's joint names (the original macBuild Amber borrows those it lacks)."""
        return _poses(), _clips()


@embr.hookimpl
def register_characters(register):
    register(DefaultCharacter())


DEMO = Path(__file__).parent / "scripts" / "demo.embr"
GREETING = Path(__file__).parent / "scripts" / "greeting.embr"  # said where a voice is installed


def demo(output: Path = Path("demo.mp4"), live: bool = False) -> None:
    """The work of ``embr demo``: the demo script performed by the default character, rendered to
    ``output`` (with its feedback log beside it) or shown live in a window; where a voice is
    installed, Amber says her greeting as she waves."""
    from embr_kernel.cli import current_kernel, perform_live, perform_to_file

    also = [GREETING] if current_kernel().speech_planners.names() else []
    if live:
        perform_live(DEMO, character="default", also=also)
    else:
        perform_to_file(DEMO, output, character="default", also=also)


@click.command("demo")
@click.option(
    "-o",
    "--output",
    type=click.Path(path_type=Path),
    default=Path("demo.mp4"),
    show_default=True,
    help="The video to write (.mp4, .gif, or a folder of PNGs).",
)
@click.option("--live", is_flag=True, help="Show it in a window instead.")
@click.option("--script", is_flag=True, help="Print the demo script (EMBRScript) and stop.")
def demo_command(output: Path, live: bool, script: bool) -> None:
    """The default character waves (saying hello, where a voice is installed), points and looks,
    nods, smiles and blushes (about 10 s), rendered to demo.mp4 with its sound and its feedback log
    beside it."""
    if script:
        click.echo(DEMO.read_text(), nl=False)
    else:
        demo(output, live)


@embr.hookimpl
def register_commands(cli: click.Group) -> None:
    cli.add_command(demo_command)
