"""BML 1.0 as a front-end: a block's behaviours, solved in time and compiled to EMBRScript.

``parse(text, source)`` reads every ``<bml>`` block (:mod:`.parser`), solves its timing
(:mod:`.timing` on :mod:`.solver`), and compiles it (:mod:`.compile`) to the motion description the
engine's factory plans like any script; diagnostics are located (``file:line:col``). Commands:
``embr bml solve FILE`` (the times, and the constraints that shaped them), ``embr bml compile FILE``
(the canonical EMBRScript), ``embr bml lexicon list|show``.
"""

from __future__ import annotations

import embr_kernel as embr

from .commands import bml
from .compile import compile_block
from .extensions import BUILT_IN
from .frontend import DEFAULT_INSTANCE, Bml, configured_lexicon, parse, solve_text
from .lexicon import Lexicon, default_lexicon
from .model import Block
from .parser import read
from .realizer import BMLRealizer
from .timing import Schedule, schedule

__all__ = [
    "BMLRealizer",
    "Bml",
    "Block",
    "DEFAULT_INSTANCE",
    "Lexicon",
    "Schedule",
    "compile_block",
    "configured_lexicon",
    "default_lexicon",
    "parse",
    "read",
    "schedule",
    "solve_text",
]


@embr.hookimpl
def register_frontends(register):
    register(Bml())


@embr.hookimpl
def register_frontend_extensions(register):
    for extension in BUILT_IN:
        register(extension)


@embr.hookimpl
def register_commands(cli):
    cli.add_command(bml)
