"""``embr voices``: the installed speech planners' voices, by language."""

from __future__ import annotations

import json
from typing import TYPE_CHECKING

import click

from embr_kernel.cli.main import current_kernel
from embr_kernel.contracts.speech import Voice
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


@hookimpl
def register_commands(cli: click.Group) -> None:
    cli.add_command(voices)
