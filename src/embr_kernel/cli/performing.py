"""A script performed from the command line: baked on an engine (later scripts joining at their
times), its feedback written beside the output, and played live in a window or into a file. The
commands of :mod:`.engine_commands` and plugins' commands (``embr demo``) share these."""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

import click

from embr_kernel.assets import files
from embr_kernel.cli.main import current_kernel
from embr_kernel.core.errors import ConfigError, FileError
from embr_kernel.plugin_system.config_keys import MAX_SECONDS, Number

if TYPE_CHECKING:
    from embr_kernel.contracts.frontend import Frontend
    from embr_kernel.core.pose import Pose
    from embr_kernel.engine import Engine, EventLog
    from embr_kernel.output.track import Scene

#: A front-end's own files of a run: ``(suffix, text or bytes)``.
Extra = list[tuple[str, str | bytes]]

#: Seconds on the command line: ``--duration``, ``--seconds``, ``FILE@SECONDS``.
SECONDS = Number(0.0, MAX_SECONDS, unit=" s")


def start_engine(
    character: str | None = None, seed: int = 0, skeleton: str | None = None, poses: Iterable[str | Path] = ()
) -> Engine:
    """An engine on the configured scene; ``character`` (an installed name or a configuration
    file) replaces the character type of its (single) default instance, so that scripts for Amber
    drive it; ``skeleton`` and ``poses`` as the global options (:func:`scene_from_config`)."""
    from embr_kernel.engine import Engine
    from embr_kernel.engine.scene import scene_from_config

    kernel = current_kernel()
    return Engine(kernel, scene_from_config(kernel, character, skeleton, poses), seed)


def bake_file(
    path: Path,
    fps: float | None = None,
    duration: float | None = None,
    character: str | None = None,
    seed: int = 0,
    later: Iterable[tuple[str | Path, float]] = (),
    skeleton: str | None = None,
    poses: Iterable[str | Path] = (),
) -> tuple[Engine, Scene, EventLog, Extra]:
    """(engine, Scene, EventLog, extra) of a script baked from time 0 — and of the ``later``
    scripts, ``(path, seconds)``, each submitted when the clock reaches its time. A front-end that
    offers ``session(engine)`` (BML: composition among blocks) gets the scripts through it.
    ``extra`` is the front-end's own files of the run, ``[(suffix, text or bytes), …]``: its
    feedback (``(suffix, text)``) and its session's ``outputs()``."""
    from embr_kernel.engine import EventLog
    from embr_kernel.engine.baking import SETTLE
    from embr_kernel.engine.feedback import Event
    from embr_kernel.output.soundtrack import with_soundtrack
    from embr_kernel.output.track import PoseTrack, Scene

    engine = start_engine(character, seed, skeleton, poses)
    log = EventLog()
    engine.subscribe(log)
    rate = float(engine.kernel.config["fps"] if fps is None else fps)  # both checked: FPS_RANGE
    queue = sorted([(0.0, Path(path)), *((float(t), Path(p)) for p, t in later)], key=lambda item: item[0])
    sessions: dict[str, Any] = {}  # a front-end's session (its own type), or None: by front-end name
    first: tuple[Frontend, Any, Any] | None = None  # the first script's front-end, session and what it returned

    def submit(source: Path) -> None:
        nonlocal first
        from embr_kernel.cli.script_commands import read_text

        text, _ = read_text(source)
        language = engine._frontend(text, str(source), None)
        if language.name not in sessions:
            sessions[language.name] = language.session(engine) if hasattr(language, "session") else None
        session = sessions[language.name]
        script: Any
        if session:  # what the session reports of an accepted script (BML: a behaviour dropped) the bake warns of
            script = session.submit(text, str(source))
            for x in script or ():
                log(Event("warning", engine.time, engine.time, message=x.message, location=str(x.location)))
        else:
            script = engine.submit(text, str(source), language.name)
        if first is None:
            first = (language, session, script)

    frames: dict[str, list[Pose]] = {name: [] for name in engine.instances}
    times: list[float] = []
    frame, end = 0, duration
    while True:
        t = frame / rate
        if queue and queue[0][0] <= t + 1e-9 and t > 0:
            engine.advance(t)  # the clock at the script's time: it starts from this frame
        while queue and queue[0][0] <= t + 1e-9:
            submit(queue.pop(0)[1])
            if not queue and duration is None:  # the last script is in: run until it is done
                engine.check_bake(since=0.0)  # ... if that is within [engine] max_bake_seconds
                end = engine.busy_until() + SETTLE
        if end is not None and t >= end + 0.5 / rate - 1e-9 and not queue:
            break  # the last frame is the one nearest the end, as Engine.bake's
        for name, pose in engine.advance(t).items():
            frames[name].append(pose)
        times.append(t)
        frame += 1
        if duration is None and not queue:  # what a session started meanwhile (an appended block) runs too
            busy = engine.busy_until()
            assert end is not None  # set when the last script went in
            if busy > t + 1e-9 and busy + SETTLE > end:  # checked only when it grows
                engine.check_bake(since=0.0)
                end = busy + SETTLE
    sounds = [e.sound for e in log.events if e.sound is not None]
    tracks = [
        with_soundtrack(PoseTrack.from_poses(engine.instances[n].character, times, poses, n), sounds, rate)
        for n, poses in frames.items()
    ]
    scene = Scene(tuple(tracks), {n: i.spec.placement for n, i in engine.instances.items()})
    assert first is not None  # the first script was submitted at time 0
    language, session, script = first
    if session is not None and hasattr(session, "feedback"):
        extra: list[tuple[str, str | bytes] | None] = [
            session.feedback(),
            *(session.outputs() if hasattr(session, "outputs") else ()),
        ]
    else:
        extra = [language.feedback(script, log.events)] if hasattr(language, "feedback") else []
    return engine, scene, log, [e for e in extra if e is not None]


def parse_later(values: Iterable[str]) -> list[tuple[Path, float]]:
    """``FILE@seconds`` (or ``FILE``: when the previous one was submitted) → (path, seconds)."""
    result: list[tuple[Path, float]] = []
    last = 0.0
    for value in values:
        name, at, when = str(value).rpartition("@") if "@" in str(value) else (str(value), "", "")
        last = SECONDS(when, f"{name}@SECONDS") if at else last
        path = Path(name)
        files.check_input(path)  # before any work: a FIFO or a device is never read
        result.append((path, last))
    return result


def write_feedback(log: EventLog, extra: Iterable[tuple[str, str | bytes]], output: Path) -> str:
    """The feedback files beside ``output``, each written whole or not at all: the events as JSON
    lines, and the front-end's own (text or bytes, each named by its suffix)."""
    with files.replacing(feedback_path(output)) as temporary:
        log.write(temporary)
    written = [str(feedback_path(output))]
    for suffix, content in extra:
        path = output / f"feedback{suffix}" if output.suffix == "" else output.with_suffix(suffix)
        files.write_bytes(path, content if isinstance(content, bytes) else content.encode("utf-8"))
        written.append(str(path))
    return ", ".join(written[:-1]) + " and " + written[-1] if len(written) > 1 else written[0]


def feedback_path(output: Path) -> Path:
    return output / "feedback.jsonl" if output.suffix == "" else output.with_suffix(".feedback.jsonl")


def check_outputs(output: Path, folder: bool) -> None:
    """Before any work: ``output`` (a file, or with ``folder`` a folder) and the feedback beside it
    can be written."""
    files.check_output(output, folder=folder)
    if output.suffix:  # beside it (else inside the folder, made with it)
        files.check_output(feedback_path(output))


def summary(log: EventLog) -> str:
    """What a bake did, in a line; its warnings (each distinct one once, located where the
    front-end said where) go to standard error first."""
    keys = [e for e in log.events if e.kind == "key"]
    late = max((e.actual - e.scheduled for e in keys), default=0.0)
    warnings = list(
        dict.fromkeys(
            f"{e.location}: warning: {e.message}" if e.location else e.message
            for e in log.events
            if e.kind == "warning"
        )
    )
    for message in warnings:
        click.echo(message, err=True)
    told = f"; {len(warnings)} warning{'s' * (len(warnings) != 1)}" if warnings else ""
    return f"{len(keys)} key poses reached, at most {late * 1000:.1f} ms after their time{told}"


def feedback_writer(target: str | None) -> Callable[[str], None] | None:
    """``--feedback``: a function writing one message (a line, flushed) to stdout (``-``) or a
    file; None without the option."""
    if target is None:
        return None
    if target != "-":  # a live log, read as it grows: checked first, then written in place
        files.check_output(target)
    try:  # sys.stdout: click 8.5 deprecates get_text_stream (a DeprecationWarning, untyped)
        stream: TextIO = sys.stdout if target == "-" else open(target, "w", encoding="utf-8")
    except OSError as error:
        raise FileError(f"{target}: cannot write: {error.strerror or error}") from None

    def write(text: str) -> None:
        stream.write(text.rstrip("\n") + "\n")
        stream.flush()

    return write


def perform_live(
    path: Path,
    character: str | None = None,
    seed: int = 0,
    seconds: float | None = None,
    renderer: str | None = None,
    size: str | None = None,
    camera: str | None = None,
    feedback: Callable[[str], None] | None = None,
    skeleton: str | None = None,
    poses: Iterable[str | Path] = (),
    also: Iterable[Path] = (),
) -> None:
    """Perform a script (and the scripts ``also``, right after it) in a window, in real time, with
    its sound where an output device is (else one line says why not), until it closes;
    ``feedback``: a writer that gets each feedback message as it happens (the front-end's own,
    such as BML's XML, else the engine's events as JSON lines)."""
    from embr_kernel.cli.render_commands import show_live
    from embr_kernel.cli.script_commands import read_text
    from embr_kernel.output.renderer import SceneCharacter
    from embr_kernel.output.speaker import open_speaker

    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise ConfigError(
            "no display to open a window on: give -o out.mp4 to render a video "
            "(or run under a virtual display such as Xvfb)"
        )
    engine = start_engine(character, seed, skeleton, poses)
    text = read_text(path)[0]
    language = engine._frontend(text, str(path), None)
    session = language.session(engine) if hasattr(language, "session") else None
    if feedback is not None:
        if session is not None and hasattr(session, "on_feedback"):
            session.on_feedback(feedback)
        else:
            engine.subscribe(lambda event: feedback(event.to_json()))
    if session is not None:
        session.submit(text, str(path))
    else:
        engine.submit(text, str(path), language.name)
    for more in also:
        engine.submit(read_text(more)[0], str(more))
    characters = [SceneCharacter(n, i.character, i.spec.placement) for n, i in engine.instances.items()]
    speaker = open_speaker(engine, notice=lambda line: click.echo(line, err=True))
    try:
        show_live(
            characters,
            lambda t: list(engine.advance(max(t, engine.time)).values()),
            engine.busy_until() + 0.5,
            loop=False,
            seconds=seconds,
            renderer=renderer,
            size=size,
            camera=camera,
            clock=speaker.clock if speaker is not None else None,  # frames keep to what is heard
        )
    finally:
        if speaker is not None:
            speaker.close()


def perform_to_file(
    path: Path,
    output: Path,
    fps: float | None = None,
    duration: float | None = None,
    character: str | None = None,
    seed: int = 0,
    renderer: str | None = None,
    size: str | None = None,
    camera: str | None = None,
    feedback: Callable[[str], None] | None = None,
    skeleton: str | None = None,
    poses: Iterable[str | Path] = (),
    also: Iterable[Path] = (),
) -> None:
    """Bake a script (and the scripts ``also``, right after it) and render it to ``output`` (with
    a progress bar, and its sound), its feedback log beside it; ``feedback``: a writer that also
    gets every feedback message (as :func:`perform_live`)."""
    from embr_kernel.cli.render_commands import render_scene
    from embr_kernel.output.renderer import SceneCharacter
    from embr_kernel.output.video import kind_of

    check_outputs(output, kind_of(output) == "frames")
    later = [(more, 0.0) for more in also]
    engine, scene, log, extra = bake_file(path, fps, duration, character, seed, later, skeleton, poses)
    characters = [SceneCharacter(n, i.character, i.spec.placement) for n, i in engine.instances.items()]
    render_scene(scene, output, None, renderer, size, camera, characters)
    if feedback is not None:
        bml_feedback = next(
            (text for suffix, text in extra if suffix == ".bmlfeedback.xml" and isinstance(text, str)), None
        )
        if bml_feedback is not None:
            from lxml import etree

            for message in etree.fromstring(bml_feedback.encode("utf-8")):
                feedback(etree.tostring(message, encoding="unicode").strip())
        else:
            for event in log.events:
                feedback(event.to_json())
    click.echo(f"{summary(log)}; feedback in {write_feedback(log, extra, output)}", err=feedback is not None)
