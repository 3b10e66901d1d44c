"""SPEECH items, planned when their script is: each becomes its mouth — a sequence whose one key
pose samples the viseme curves every frame (``LIPSYNC``; a plan with viseme peaks only: keys,
:mod:`embr_kernel.core.mouth`) — its feedback marks (start, marks, end) and its sound; a time
given as a speech's mark (``START:greet:wave-300``) becomes the time that mark has. Two speeches
of one instance may not overlap unless the later interrupts."""

from __future__ import annotations

import difflib
from collections.abc import Callable, Mapping

import attrs

from embr_kernel.core import description as d
from embr_kernel.core.audio import Sound
from embr_kernel.core.character import Character
from embr_kernel.core.errors import EmbrError
from embr_kernel.core.mouth import speech_mouth
from embr_kernel.core.speech import SpeechPlan, SpeechRequest
from embr_kernel.core.speech_estimate import estimate

#: The Start of a speech-relative time: ``START:ID:MARK±N``.
MARK = "mark"
CUT_MOUTH = 0.1  # seconds an interrupted speech's mouth takes back to where it was
MAX_KEPT = 1000  # speeches an engine remembers (for their marks and overlaps)
NO_VOICE = "pip install embr-speech-espeak (espeak-ng's voices)"


@attrs.frozen
class Spoken:
    """A speech as scheduled: on whom, when (engine seconds), its marks' times, its mouth's location."""

    id: str
    instance: str
    start: float
    end: float
    marks: Mapping[str, float]
    location: str
    interrupt: bool = False
    feedback: tuple[tuple[float, str], ...] = ()  # (engine time, feedback id): its start, marks and end
    sequence: int | None = None  # its mouth, once scheduled
    handles: tuple[int, ...] = ()  # its feedback marks, once set


def mark_names(text: str, marks, words: int) -> list[str]:
    """What ``ID:MARK`` may name of a speech: ``start``, ``end``, its marks, ``word1`` … ``wordN``."""
    return ["start", "end", *(m for m, _ in marks), *(f"word{n}" for n in range(1, words + 1))]


def expand(
    engine, script: d.Script, character_for: Callable[[str], tuple[str, Character]]
) -> tuple[d.Script, list[tuple[Spoken, Sound | None]], list[d.Diagnostic]]:
    """``script`` arriving on ``engine`` now, with each SPEECH replaced by its mouth and each
    speech-relative time resolved; the speeches (with their sounds) in order; the errors and warnings.
    ``character_for(name)``: the instance a CHARACTER names and its character."""
    now, offset = engine.time, engine.offset
    if not any(isinstance(i, d.Speech) for i in script.items) and not _refers(script):
        return script, [], []
    planner = engine.kernel.speech_planner()
    known: dict[str, Spoken] = dict(engine._speeches)
    spoken: list[tuple[Spoken, Sound | None]] = []
    errors: list[d.Diagnostic] = []
    items: list[d.Item] = []
    failed: set[str] = set()  # speeches with errors: what waits on them is left out, unreported
    for item in script.items:
        if isinstance(item, d.TimeReset):
            offset = now
        where = getattr(item, "location", None) or d.Location(script.source, 0)
        try:
            if isinstance(item, d.Sequence):
                item = _resolved(item, known, offset, failed)
            elif isinstance(item, d.Speech):
                start = _when(item.start, known, now, offset, failed)
                instance, character = character_for(item.character)
                warned: list[str] = []
                if item.recording is not None:
                    plan, warned = engine.kernel.recorded(item.recording, item.language)
                elif getattr(planner, "planner", planner) is estimate:
                    raise EmbrError(f"SPEECH '{item.id}' needs a voice and none is installed: {NO_VOICE}")
                else:
                    plan = (engine.kernel.speech_planner(item.planner) if item.planner else planner)(_request(item))
                said = _spoken(item, plan, instance, start, where)
                _check_overlap(said, known.values(), where)
                known[item.id] = said
                at = d.Start("absolute", round((start - offset) * 1000.0, 3))
                mouth, more = speech_mouth(item, plan, at, character)
                errors += [d.Diagnostic("warning", where, w) for w in [*warned, *more]]
                sound = None if plan.audio is None else Sound(plan.audio, plan.sample_rate, start, instance, item.id)
                spoken.append((said, sound))
                if mouth is None:
                    continue  # said without lip-sync
                item = mouth
        except _Failed:
            continue  # it waits on a speech with an error of its own
        except (EmbrError, LookupError) as error:
            errors.append(d.Diagnostic("error", where, str(error).strip("'\"")))
            if isinstance(item, d.Speech):
                failed.add(item.id)
            continue
        items.append(item)
    return attrs.evolve(script, items=tuple(items)), spoken, errors


def joined(planned, problems: list[d.Diagnostic], speeches):
    """The engine's plan (``engine.factory.Plan``) with :func:`expand`'s ``problems`` (errors and
    warnings, found before it) and its ``speeches``."""
    errors = tuple(p for p in problems if p.severity == "error") + planned.errors
    warned = tuple(p for p in problems if p.severity != "error") + planned.warnings
    return attrs.evolve(planned, errors=errors, warnings=warned, speeches=tuple(speeches))


def _refers(script: d.Script) -> bool:
    return any(
        i.start.kind == MARK or any(getattr(k, "time_point", None) and k.time_point.mark for k in i.elements)
        for i in script.sequences
    )


def _request(speech: d.Speech) -> SpeechRequest:
    return SpeechRequest(
        speech.text,
        speech.marks,
        voice=speech.voice,
        language=speech.language or "en",
        character=speech.character,
        rate=speech.rate,
        pitch=speech.pitch,
        volume=speech.volume,
        breaks=speech.breaks,
    )


def _spoken(speech: d.Speech, plan: SpeechPlan, instance: str, start: float, where: d.Location) -> Spoken:
    marks = {"start": start, "end": start + plan.duration}
    marks |= {m: start + t for m, t in plan.marks}
    words = {f"word{n}": start + w.start for n, w in enumerate(plan.words, 1)}
    told = ("start", *(m for m, _ in plan.marks), "end")
    feedback = tuple((marks[m], f"{speech.feedback_id}:{m}") for m in told) if speech.feedback_id else ()
    return Spoken(
        speech.id, instance, start, start + plan.duration, marks | words, str(where), speech.interrupt, feedback
    )


def _check_overlap(said: Spoken, others, where: d.Location) -> None:
    for other in others:
        if (
            other.instance == said.instance
            and other.id != said.id
            and not said.interrupt
            and said.start < other.end - 1e-6
            and other.start < said.end - 1e-6
        ):
            raise EmbrError(
                f"SPEECH '{said.id}' ({said.start:.3f}–{said.end:.3f} s) overlaps SPEECH '{other.id}' of "
                f"{said.instance} ({other.start:.3f}–{other.end:.3f} s, {other.location}): start it after "
                f"{other.id}:end, or give it INTERRUPT:true"
            )


class _Failed(Exception):
    """A time given by a speech that has errors (reported already)."""


def _when(start: d.Start, known: Mapping[str, Spoken], now: float, offset: float, failed: set) -> float:
    if start.kind == MARK:
        return _mark_time(start.mark, known, failed) + start.value / 1000.0
    return {"asap": now, "relative": now + start.value / 1000.0}.get(start.kind, offset + start.value / 1000.0)


def _mark_time(ref: tuple[str, str] | None, known: Mapping[str, Spoken], failed: set) -> float:
    speech, mark = ref or ("", "")
    if speech in failed:
        raise _Failed
    if speech not in known:
        close = difflib.get_close_matches(speech, list(known), 3, 0.5)
        hint = f" (closest: {', '.join(close)})" if close else " (no SPEECH before it names one)"
        raise EmbrError(f"no SPEECH '{speech}' before this{hint}")
    marks = known[speech].marks
    if mark not in marks:
        close = difflib.get_close_matches(mark, list(marks), 3, 0.4)
        raise EmbrError(f"SPEECH '{speech}' has no mark '{mark}' (closest: {', '.join(close) or 'start, end'})")
    return marks[mark]


def _resolved(sequence: d.Sequence, known: Mapping[str, Spoken], offset: float, failed: set) -> d.Sequence:
    """``sequence`` with its speech-relative start and time points as times after the last TIME_RESET."""
    start = sequence.start
    if start.kind == MARK:
        at = _mark_time(start.mark, known, failed) + start.value / 1000.0
        start = d.Start("absolute", round((at - offset) * 1000.0, 3))
    elements = []
    for element in sequence.elements:
        point = getattr(element, "time_point", None)
        if point is not None and point.mark:
            at = _mark_time(point.mark, known, failed) + point.value / 1000.0
            element = attrs.evolve(element, time_point=d.TimePoint(round((at - offset) * 1000.0, 3), False))
        elements.append(element)
    return attrs.evolve(sequence, start=start, elements=tuple(elements))


def begin_all(engine, speeches, operations, first: int) -> None:
    """Begin the ``speeches`` of a plan whose ``operations`` the engine applied, numbering
    sequences from ``first``: each mouth is the sequence planned at its speech's location."""
    numbers = [op[1].location for op in operations if op[0] == "sequence"]
    for spoken, sound in speeches:
        at = numbers.index(spoken.location) if spoken.location in numbers else None
        begin(engine, spoken, sound, None if at is None else first + at)


def begin(engine, spoken: Spoken, sound: Sound | None, sequence: int | None) -> None:
    """A planned speech on ``engine``: earlier ones of its instance it interrupts stop at its start
    (their sound fades over 30 ms, their mouth over :data:`CUT_MOUTH`), its feedback marks are set
    and its sound plays. ``sequence``: the engine's number of its mouth."""
    if spoken.interrupt:
        for other in list(engine._speeches.values()):
            if other.instance == spoken.instance and other.id != spoken.id and other.end > spoken.start:
                _cut(engine, other, spoken.start)
    handles = tuple(engine.mark(t, [fid], spoken.instance, spoken.location) for t, fid in spoken.feedback)
    engine._speeches[spoken.id] = attrs.evolve(spoken, sequence=sequence, handles=handles)
    while len(engine._speeches) > MAX_KEPT:  # the oldest are forgotten (their marks no longer named)
        del engine._speeches[next(iter(engine._speeches))]
    if sound is not None:
        engine.play(sound)


def _cut(engine, other: Spoken, at: float) -> None:
    """Stop speech ``other`` at engine time ``at``: its sound there, its mouth and marks then."""
    for sound in engine.sounds():
        if sound.name == other.id:
            engine.play(attrs.evolve(sound, cut=at))
    engine.unmark([h for h, (t, _) in zip(other.handles, other.feedback, strict=True) if t > at])
    if other.sequence is not None:
        if at <= engine.time + 1e-9:
            engine.stop([other.sequence], CUT_MOUTH)
        else:  # at its time: a marker whose event stops it
            engine.mark(at, [f"~cut:{other.id}"], other.instance)
            _stop_at_mark(engine, f"~cut:{other.id}", other.sequence)
    engine._speeches[other.id] = attrs.evolve(other, end=min(other.end, at))


def _stop_at_mark(engine, fid: str, sequence: int) -> None:
    """Stop ``sequence`` when the marker ``fid`` is reached (then stop listening)."""
    listening: list = []

    def hear(event) -> None:
        if event.kind == "mark" and fid in event.feedback_ids:
            engine.stop([sequence], CUT_MOUTH)
            listening[0]()

    listening.append(engine.subscribe(hear))
