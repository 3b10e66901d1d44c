"""Speech from the command line: ``embr voices`` (the installed planners' voices, by language),
``embr say`` (text said by the character into a video, or a WAV), ``embr speech`` (a speech's
sound, phonemes and mouth as files) and ``embr lipsync`` (a recording said by the character)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from embr_kernel.assets import files
from embr_kernel.cli.main import Checked, OutputPath, current_kernel
from embr_kernel.cli.performing import start_engine
from embr_kernel.cli.render_commands import render_options, render_scene
from embr_kernel.contracts.speech import RATE_RANGE, SpeechPlan, SpeechRequest, Voice
from embr_kernel.core.errors import EmbrError, UsageError
from embr_kernel.output.track import Scene
from embr_kernel.plugin_system.config_keys import Number
from embr_kernel.plugin_system.hookspecs import hookimpl

if TYPE_CHECKING:
    from embr_kernel.plugin_system.kernel import Kernel

NO_VOICE = (
    "no voice is installed: speech is timed by the text estimate and silent "
    "(pip install embr-speech-espeak gives espeak-ng's voices)"
)


def installed_voices(kernel: Kernel, language: str | None = None) -> list[tuple[str, Voice]]:
    """(planner, voice) for every voice of every installed planner, those speaking ``language``
    (a tag or its prefix: ``en`` takes ``en-us``) only where one is given."""
    tag = language.lower() if language else None
    found = []
    for name, planner in kernel.speech_planners.implementations().items():
        for voice in planner.voices():
            if tag is None or any(t.lower() == tag or t.lower().startswith(tag + "-") for t in voice.languages):
                found.append((name, voice))
    return found


def voice_lines(kernel: Kernel, language: str | None = None) -> list[str]:
    voices = installed_voices(kernel, language)
    if not kernel.speech_planners.names():
        return [NO_VOICE]
    if not voices:
        return [f"no installed voice speaks '{language}' (embr voices lists them all)"]
    width = max(len(v.id) for _, v in voices)
    lines = [f"{v.id:<{width}}  {', '.join(v.languages):<24}  {v.gender or '-':<6}  {v.name}  [{p}]" for p, v in voices]
    variants = sorted({x for _, v in voices for x in v.variants})
    if variants:
        lines.append(f"\nvariants (VOICE+VARIANT, e.g. {voices[0][1].id}+{variants[0]}): {' '.join(variants)}")
    return lines


#: Seconds of stillness before the character starts speaking in ``embr say``'s video.
LEAD_IN = 0.3
#: Words a minute ``--rate`` takes.
RATE = Number(*RATE_RANGE, unit=" words a minute")


def plan_text(
    kernel: Kernel,
    text: str,
    voice: str | None = None,
    language: str | None = None,
    rate: float | None = None,
    character: str | None = None,
) -> SpeechPlan:
    """What the installed voice (else the text estimate) makes of ``text``, with its viseme curves."""
    if not text.strip():
        raise UsageError("the text to say is empty")
    try:
        request = SpeechRequest(text, voice=voice, language=language or "en", rate=rate, character=character)
    except ValueError as error:
        raise UsageError(str(error)) from None
    return kernel.speech_planner()(request)


def plan_json(plan: SpeechPlan, text: str) -> str:
    """A plan as the project's phoneme JSON (what ``PHONEMES:`` will read): words, phonemes, marks."""
    data = {
        "format": "embr-phonemes",
        "version": 1,
        "text": text,
        "planner": plan.planner,
        "phone_set": plan.phone_set,
        "duration": round(plan.duration, 6),
        "words": [
            {
                "text": text[w.span[0] : w.span[1]],
                "span": list(w.span),
                "start": round(w.start, 6),
                "end": round(w.end, 6),
            }
            for w in plan.words
        ],
        "phonemes": [
            {"symbol": p.symbol, "start": round(p.start, 6), "end": round(p.end, 6), "word": p.word}
            for p in plan.phonemes
        ],
        "marks": [{"name": name, "time": round(t, 6)} for name, t in plan.marks],
    }
    return json.dumps(data, indent=1, ensure_ascii=False) + "\n"


def mouth_script(
    kernel: Kernel, plan: SpeechPlan, text: str, character: str, audio: str | None, made_by: str = "embr speech"
) -> str:
    """The plan's mouth as original-dialect EMBRScript (a K_POSE_SEQUENCE of MORPH_TARGET keys on
    the Phon* visemes where the curves bend), its header saying what it says and with what sound."""
    from embr_kernel.core import description as d
    from embr_kernel.core.mouth import TOLERANCE, mouth_sequence

    frontend = kernel.frontends.get("embrscript") if "embrscript" in kernel.frontends else None
    if frontend is None or not hasattr(frontend, "format"):
        raise UsageError("writing EMBRScript needs the EMBRScript front-end (pip install embr-frontend-embrscript)")
    body = frontend.format(d.Script((mouth_sequence(plan, character),)))
    said = " ".join(text.split())
    header = [
        f"# says: {said[:200]}{' …' if len(said) > 200 else ''}",
        f"# voice: {plan.planner}, {plan.duration:.3f} s" + (f"; its sound: {audio}, from START" if audio else ""),
        f"# made by {made_by}: MORPH_TARGET keys where the lip-sync curves bend (ramps within {TOLERANCE})",
    ]
    return "\n".join(header) + "\n" + body


def speech_files(kernel: Kernel, text: str, stem: Path, character: str = "Amber", **voice: Any) -> list[Path]:
    """``STEM.wav`` (the voice; none from the text estimate), ``STEM.phonemes.json`` and
    ``STEM.embr`` (the mouth) for ``text``; the paths written."""
    plan = plan_text(kernel, text, character=character, **voice)
    wav = plan.wav() if plan.audio is not None else None
    outputs: list[tuple[Path, bytes]] = []
    if wav is not None:
        outputs.append((stem.with_name(stem.name + ".wav"), wav))
    outputs.append((stem.with_name(stem.name + ".phonemes.json"), plan_json(plan, text).encode("utf-8")))
    audio = outputs[0][0].name if wav is not None else None
    outputs.append((stem.with_name(stem.name + ".embr"), mouth_script(kernel, plan, text, character, audio).encode()))
    for path, _ in outputs:
        files.check_output(path)
    for path, content in outputs:
        files.write_bytes(path, content)
    return [path for path, _ in outputs]


def say_to_file(
    text: str,
    output: Path,
    character: str | None = None,
    renderer: str | None = None,
    size: str | None = None,
    camera: str | None = None,
    **voice: Any,
) -> None:
    """``text`` said by the voice into ``output``: a WAV (the voice alone), or a video, GIF or
    PNGs of the character saying it (a video with the sound); says what it wrote."""
    from embr_kernel.output.video import kind_of

    kernel = current_kernel()
    if output.suffix.lower() == ".wav":
        plan = plan_text(kernel, text, **voice)
        if plan.audio is None:
            raise EmbrError(NO_VOICE)
        files.write_bytes(output, plan.wav())
        click.echo(f"wrote {output}: {plan.duration:.2f} s of {plan.planner}'s voice")
        return
    files.check_output(output, folder=kind_of(output) == "frames")
    engine = start_engine(character)
    instance = next(iter(engine.instances))
    plan = plan_text(kernel, text, character=instance, **voice)
    if plan.audio is None:
        click.echo(f"embr: warning: {NO_VOICE}", err=True)
    perform_plan(engine, instance, plan, output, renderer, size, camera)


def perform_plan(engine, instance: str, plan: SpeechPlan, output: Path, renderer=None, size=None, camera=None) -> None:
    """``instance`` of ``engine`` saying ``plan`` (its sound, its mouth: the viseme curves sampled
    every frame) after :data:`LEAD_IN`, rendered into ``output``."""
    from embr_kernel.core import description as d
    from embr_kernel.core.audio import Sound
    from embr_kernel.core.mouth import lipsync_sequence, mouth_sequence

    if plan.audio is not None:
        engine.play(Sound(plan.audio, plan.sample_rate, LEAD_IN, instance, "say"))
    at = d.Start("absolute", LEAD_IN * 1000)
    curves = plan.curves
    mouth = lipsync_sequence(curves, instance, at) if curves and len(curves.times) > 1 else None
    engine.submit_description(d.Script((mouth or mouth_sequence(plan, instance, at),)))
    tracks = engine.bake()
    scene = Scene(tuple(tracks.values()), {n: i.spec.placement for n, i in engine.instances.items()})
    render_scene(scene, output, None, renderer, size, camera)


def lipsync_to_file(
    audio: Path,
    output: Path,
    phonemes: Path | None = None,
    phone_set: str | None = None,
    character: str | None = None,
    renderer: str | None = None,
    size: str | None = None,
    camera: str | None = None,
) -> None:
    """A recording (a WAV, its phoneme timings where given) lip-synced: the character saying it
    into a video with its sound, or its mouth as original-dialect EMBRScript (``.embr``)."""
    from embr_kernel.assets.recorded_speech import read_timings, recorded_plan
    from embr_kernel.core.speech import Recording
    from embr_kernel.output.video import kind_of

    kernel = current_kernel()
    as_script = output.suffix.lower() == ".embr"
    files.check_output(output, folder=not as_script and kind_of(output) == "frames")
    timings = read_timings(phonemes, phone_set) if phonemes is not None else None
    read = recorded_plan(audio, timings, phone_set)
    named = str(phonemes) if phonemes is not None else None
    plan, warnings = kernel.recorded(Recording(str(audio), named, phone_set, read))
    for warning in warnings:
        click.echo(f"embr: warning: {warning}", err=True)
    if as_script:
        said = timings.text if timings is not None else ""
        text = said or f"(the recording {audio.name})"
        files.write_text(output, mouth_script(kernel, plan, text, "Amber", audio.name, "embr lipsync"))
        click.echo(f"wrote {output}: the mouth of {plan.duration:.2f} s of {audio.name}")
        return
    engine = start_engine(character)
    perform_plan(engine, next(iter(engine.instances)), plan, output, renderer, size, camera)


@click.command("voices")
@click.option("--language", metavar="TAG", help="Only voices speaking this language (e.g. en, de, fr-be).")
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
def voices(language: str | None, as_json: bool) -> None:
    """List the voices speech can be given (SPEECH's VOICE, the [speech] voice setting)."""
    kernel = current_kernel()
    if as_json:
        listing = [
            {"planner": p, "id": v.id, "name": v.name, "languages": list(v.languages), "gender": v.gender}
            | {"variants": list(v.variants)}
            for p, v in installed_voices(kernel, language)
        ]
        click.echo(json.dumps(listing, indent=1, ensure_ascii=False))
        return
    for line in voice_lines(kernel, language):
        click.echo(line)


def voice_options(function):
    """--voice, --language and --rate: what says it."""
    for option in reversed(
        [
            click.option(
                "--voice", metavar="ID[+VARIANT]", help="A voice (embr voices lists them; default: the language's)."
            ),
            click.option("--language", metavar="TAG", help="A language tag (default: en)."),
            click.option("--rate", type=Checked(RATE), help="Words a minute (default: the voice's)."),
        ]
    ):
        function = option(function)
    return function


@click.command("say")
@click.argument("text")
@click.option(
    "-o", "--output", type=OutputPath(), required=True, help="out.mp4 (with sound), .gif, .png, a folder/ or out.wav."
)
@click.option("--character", metavar="NAME|FILE.xml", help="Who says it (default: the configured scene's).")
@voice_options
@render_options
def say(text, output, character, voice, language, rate, renderer, size, camera):
    """Have the character say TEXT, into a video with its sound (or a WAV of the voice alone)."""
    say_to_file(text, output, character, renderer, size, camera, voice=voice, language=language, rate=rate)


@click.command("speech")
@click.argument("text")
@click.option(
    "-o", "--output", "stem", type=OutputPath(), required=True, help="STEM: STEM.wav, STEM.phonemes.json, STEM.embr."
)
@click.option("--character", default="Amber", show_default=True, help="The CHARACTER the .embr's sequence names.")
@voice_options
def speech(text, stem, character, voice, language, rate):
    """Write what the voice makes of TEXT: its sound (STEM.wav), its words and phonemes with their
    times (STEM.phonemes.json) and its mouth as original-dialect EMBRScript (STEM.embr: MORPH_TARGET
    keys on the Phon* visemes, playable on any EMBR)."""
    written = speech_files(current_kernel(), text, stem, character, voice=voice, language=language, rate=rate)
    click.echo("wrote " + ", ".join(str(p) for p in written))


@click.command("lipsync")
@click.argument("audio", type=click.Path(path_type=Path))
@click.option(
    "-o", "--output", type=OutputPath(), required=True, help="out.mp4 (with sound), .gif, .png, a folder/ or out.embr."
)
@click.option(
    "--phonemes", type=click.Path(path_type=Path), help="Its phoneme timings: phoneme JSON, MARY labels or a TextGrid."
)
@click.option("--phone-set", metavar="SET", help="The timings' phone set (ipa, x-sampa, arpabet; default: the file's).")
@click.option("--character", metavar="NAME|FILE.xml", help="Who says it (default: the configured scene's).")
@render_options
def lipsync(audio, output, phonemes, phone_set, character, renderer, size, camera):
    """Lip-sync a recording (AUDIO, a PCM WAV): the character saying it into a video with its sound,
    or its mouth as original-dialect EMBRScript (out.embr). With --phonemes (from another TTS or an
    aligner) the mouth takes each phoneme's shape; without, the jaw follows the loudness."""
    lipsync_to_file(audio, output, phonemes, phone_set, character, renderer, size, camera)


@hookimpl
def register_commands(cli: click.Group) -> None:
    for command in (voices, say, speech, lipsync):
        cli.add_command(command)
