"""``embr character list | info | check``: the characters plugins provide."""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Any

import click

from embr_kernel.assets.embr_names import missing_names
from embr_kernel.cli.main import current_kernel
from embr_kernel.plugin_system.hookspecs import hookimpl

if TYPE_CHECKING:
    from embr_kernel.core.character import Character
    from embr_kernel.plugin_system.kernel import Kernel


def _load(name: str, skeleton: str | None = None) -> Character:
    """A registered character by name or alias, or a configuration file's first character
    (on the skeleton of a BVH frame when the configuration names none)."""
    from embr_kernel.assets.loader import is_configuration

    if is_configuration(name):
        from embr_kernel.assets.bvh import read_skeleton
        from embr_kernel.assets.loader import load_character

        return load_character(
            name, skeleton=read_skeleton(skeleton) if skeleton else None, skeleton_source=f"the skeleton of {skeleton}"
        )
    return current_kernel().character(name)


_SKELETON = click.option(
    "--skeleton",
    metavar="FILE.bvh[:FRAME]",
    help="For a configuration without <embr:avatar> or <embr:skeleton>: the BVH frame "
    "(default 0) whose pose is the rest pose.",
)


@click.group("character")
def character():
    """Characters: list them, describe one, check it against the original scripts' names."""


@character.command("list")
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
def list_command(as_json: bool) -> None:
    """List the installed characters and the names they answer to."""
    rows = installed_characters(current_kernel())
    if as_json:
        click.echo(json.dumps(rows, indent=2))
        return
    if not rows:
        click.echo("no character is installed (pip install -e characters/default)")
    for name, row in rows.items():
        aliases = f" (also {', '.join(row['aliases'])})" if row["aliases"] else ""
        click.echo(f"{name}{aliases}  [{row['distribution']}]")


def installed_characters(kernel: Kernel) -> dict[str, dict[str, Any]]:
    """Each installed character package by name: its distribution and the aliases it answers to
    (one another character took is marked so)."""
    registry = kernel.characters
    rows: dict[str, dict[str, Any]] = {}
    for entry in registry.entries():
        row = rows.setdefault(entry.value.name, {"aliases": [], "distribution": entry.distribution})
        if entry.alias:
            wins = registry.resolve(entry.name) is entry
            row["aliases"].append(entry.name if wins else f"{entry.name} (taken by another character)")
    return rows


@character.command("info")
@click.argument("name")
@_SKELETON
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
def info_command(name: str, skeleton: str | None, as_json: bool) -> None:
    """Describe a character (NAME, or a configuration FILE.xml): joints, groups, morphs, poses, clips,
    parameters, aliases."""
    described = _load(name, skeleton).describe()
    if as_json:
        click.echo(json.dumps(described, indent=2))
        return
    click.echo(f"{described['name']}  ({described['source']})")
    for key in (
        "joints",
        "groups",
        "chains",
        "morphs",
        "shaders",
        "autonomous_parameters",
        "poses",
        "clips",
        "joint_aliases",
    ):
        values = described[key]
        listed = ", ".join(values) if not isinstance(values, dict) else ", ".join(values)
        click.echo(f"  {key.replace('_', ' ')} ({len(values)}): {listed}")
    if described["mesh"]:
        mesh = described["mesh"]
        click.echo(
            f"  mesh: {mesh['vertices']} vertices, {mesh['triangles']} triangles, materials "
            f"{', '.join(mesh['materials'])}, masks {', '.join(mesh['masks'])}"
        )
    click.echo(f"  rest pose: {described['rest_pose'] or 'the bind pose'}")


@character.command("check")
@click.argument("name")
@_SKELETON
@click.option("--strict", is_flag=True, help="Also fail on names the scripts use that it lacks.")
def check_command(name: str, skeleton: str | None, strict: bool) -> None:
    """Which EMBR names of the original scripts the character (NAME, or FILE.xml) lacks; exit 1 if a
    required one is missing."""
    loaded = _load(name, skeleton)
    missing = missing_names(loaded)
    for warning in loaded.warnings:
        click.echo(warning)
    failed = False
    for level, label in (("required", "required"), ("used", "used by original scripts")):
        for kind, names in missing[level].items():
            if names:
                click.echo(f"missing {kind}s ({label}): {', '.join(names)}")
                failed |= level == "required" or strict
    if failed:
        raise SystemExit(1)
    click.echo(f"{loaded.name}: every EMBR name the original scripts need resolves")


@hookimpl
def register_commands(cli: click.Group) -> None:
    for command in (character,):
        cli.add_command(command)
