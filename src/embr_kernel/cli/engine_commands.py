"""``embr bake`` and ``embr run``: a script in, the character performing it out (a pose track, a
video, or live in a window), with the feedback log beside it."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING

import click

from embr_kernel.assets import files
from embr_kernel.cli.main import Checked, F, OutputPath
from embr_kernel.cli.performing import (
    SECONDS,
    bake_file,
    check_outputs,
    feedback_writer,
    parse_later,
    perform_live,
    perform_to_file,
    start_engine,
    summary,
    write_feedback,
)
from embr_kernel.cli.render_commands import character_options, render_options
from embr_kernel.core.errors import ScriptError
from embr_kernel.core.numbers import MAX_INTEGER_DIGITS
from embr_kernel.plugin_system.config_keys import FPS_RANGE, Number
from embr_kernel.plugin_system.hookspecs import hookimpl

if TYPE_CHECKING:  # the engine is imported when a command starts one
    from embr_kernel.engine import Engine


def _bake_options(function: F) -> F:
    for option in reversed(
        [
            click.option(
                "--fps", type=Checked(Number(*FPS_RANGE)), help="Frames per second (default: embr.toml's fps)."
            ),
            click.option(
                "--duration",
                type=Checked(SECONDS),
                metavar="S",
                help="Seconds to bake (default: until every sequence ends, plus 0.5 s).",
            ),
            character_options(
                "The character that plays the scene's instance: an installed one, or a character "
                "configuration (one instance per character it defines)."
            ),
            click.option(
                "--seed",
                type=Checked(Number(0, 10**MAX_INTEGER_DIGITS - 1, integer=True), "integer"),
                default=0,
                show_default=True,
                help="Seed of the autonomous behaviours.",
            ),
        ]
    ):
        function = option(function)
    return function


@click.command("bake")
@click.argument("script", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.argument("later", nargs=-1, metavar="[MORE[@SECONDS]]...")
@click.option(
    "-o", "--output", type=OutputPath(), required=True, help="track.npz (a folder for a scene of several characters)."
)
@_bake_options
def bake(script, later, output, fps, duration, character, skeleton, poses, seed):
    """Perform a script offline into a pose track (with what it says as TRACK.wav beside it), with
    its feedback as JSON lines beside it;
    more scripts may follow, each submitted at its time (``b.xml@3``: at 3 s). A scene of
    several instances (a configuration of several characters) is a folder of tracks."""
    files.check_input(script)
    folder = not output.suffix or output.is_dir()  # a scene folder (also where several instances play)
    check_outputs(output, folder)
    _, scene, log, extra = bake_file(script, fps, duration, character, seed, parse_later(later), skeleton, poses)
    if len(scene.tracks) == 1 and not folder:
        scene.tracks[0].save(output)
        written = str(output)
    else:
        scene.save(output)
        written = f"{output}/ (a scene: {', '.join(f'{t.character}.npz' for t in scene.tracks)})"
    sounds = [
        (output.with_suffix(".wav") if not folder else output / f"{t.character}.wav", t.wav()) for t in scene.tracks
    ]
    for path, wav in sounds:  # what each instance said, beside its track
        if wav is not None:
            files.write_bytes(path, wav)
    said = [str(path) for path, wav in sounds if wav is not None]
    written += f" and its sound {', '.join(said)}" if said else ""
    track = scene.tracks[0]
    click.echo(
        f"wrote {written}: {track.frames} frames, {track.duration:.2f} s at {track.fps:g} fps; "
        f"{summary(log)}; feedback in {write_feedback(log, extra, output)}"
    )


@click.command("expressivity")
@click.argument("script", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@character_options("The character that plays the scene's instance (a name or FILE.xml).")
def expressivity(script: Path, character: str | None, skeleton: str | None, poses: tuple[str, ...]) -> None:
    """Show what each NUCLEUS does to the key poses bound to it: times, holds and hand targets
    before and after (keys the transformation adds are marked)."""
    for line in expressivity_lines(start_engine(character, skeleton=skeleton, poses=poses), script):
        click.echo(line)


def expressivity_lines(engine: Engine, script: Path) -> list[str]:
    """What each nucleus of ``script`` does to the key poses bound to it, planned on ``engine``
    (nothing scheduled); raises :class:`ScriptError` for a script with errors."""
    from embr_kernel.cli.script_commands import frontend_for, read_text

    text = read_text(script)[0]
    language = frontend_for(engine.kernel, script, text, None)
    planned = engine.plan(language.parse(text, str(script)))
    if planned.errors:
        raise ScriptError(list(planned.errors))
    lines = [] if planned.expressivity else ["no key pose is bound to a nucleus with non-zero values"]
    nuclei = {op[1].id: op[1] for op in planned.operations if op[0] == "nucleus"} | engine.nuclei
    for nucleus in sorted({c.nucleus for c in planned.expressivity}):
        n = nuclei[nucleus]
        lines.append(
            f"NUCLEUS {nucleus}: spatial {n.spatial:g}, temporal {n.temporal:g}, power {n.power:g}, "
            f"fluidity {n.fluidity:g}"
        )
        for change in (c for c in planned.expressivity if c.nucleus == nucleus):
            after = _describe(change.after)
            if change.before is None:
                lines.append(f"  {change.instance} key {change.index}: added ({change.added}) {after}")
            else:
                lines.append(f"  {change.instance} key {change.index}: {_describe(change.before)}  →  {after}")
    return lines


@click.command("behaviours")
@character_options("The character whose behaviours to list (a name or FILE.xml).")
def behaviours(character: str | None, skeleton: str | None, poses: tuple[str, ...]) -> None:
    """List the autonomous behaviours each instance runs, with the parameters scripts may ramp."""
    for line in behaviour_lines(start_engine(character, skeleton=skeleton, poses=poses)):
        click.echo(line)


def behaviour_lines(engine: Engine) -> list[str]:
    """Each instance of ``engine``'s scene with its behaviours, where each comes from, and the
    parameters (value, range, meaning) scripts may ramp."""
    types, lines = engine.kernel.behaviours, []
    for name, instance in engine.instances.items():
        values = dict(zip(instance.character.layout.autonomous_names, instance.scheduler.held.autonomous, strict=True))
        lines.append(f"{name} ({instance.spec.character}):")
        for behaviour, enabled in engine.behaviours(name).items():
            own = {b.name: b for b in instance.character.behaviours}.get(behaviour)
            if own is not None:
                weights = sorted({a.weight for a in own.morph_animations} | {a.weight for a in own.skeletal_animations})
                origin = f"the character's configuration, {own.trigger} ({own.frequency}); " + ", ".join(
                    f"{w} = {values[w]:g}" for w in weights if w in values
                )
            else:
                origin = f"plugin {types.resolve(behaviour).distribution}"
            lines.append(f"  {behaviour}{'' if enabled else ' (disabled)'}: {origin}")
            for p in types.get(behaviour).parameters if own is None else ():
                unit = f" {p.unit}" if p.unit else ""
                lines.append(
                    f"    {p.name} = {values[p.name]:g}{unit}  [{p.minimum:g}, {p.maximum:g}]"
                    f"{'  ' + p.description if p.description else ''}"
                )
        lines.append(f"  idleIntensity = {values['idleIntensity']:g}  [0, 1]  scales every behaviour")
    return lines


@click.command("run")
@click.argument("script", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option(
    "-o", "--output", type=OutputPath(), help="out.mp4, .gif, .png or a folder of PNGs; without it, live in a window."
)
@click.option("--seconds", type=Checked(SECONDS), help="Live: close the window after this long.")
@click.option(
    "--feedback",
    metavar="PATH|-",
    help="Also write every feedback message there ('-': standard "
    "output), as it happens when live: the front-end's own (BML's XML) or the events as JSON lines.",
)
@_bake_options
@render_options
def run(script, output, seconds, feedback, fps, duration, character, skeleton, poses, seed, renderer, size, camera):
    """Perform a script: render it to a video (with a progress bar), or show it live."""
    files.check_input(script)
    writer = feedback_writer(feedback)
    if output is None:
        perform_live(script, character, seed, seconds, renderer, size, camera, writer, skeleton, poses)
    else:
        perform_to_file(script, output, fps, duration, character, seed, renderer, size, camera, writer, skeleton, poses)


@hookimpl
def register_commands(cli: click.Group) -> None:
    for command in (bake, expressivity, behaviours, run):
        cli.add_command(command)


def _describe(state: tuple[float, float, Iterable[tuple[str, Iterable[float]]]]) -> str:
    """A key's (time point, hold, targets) for ``embr expressivity``: milliseconds and metres."""
    stop, hold, targets = state
    where = ", ".join(f"{group} ({'; '.join(f'{x:+.3f}' for x in point)})" for group, point in targets)
    return f"at {stop * 1000:.0f} ms, hold {hold * 1000:.0f} ms" + (f", {where}" if where else "")
