"""The ``embr`` command: the group (:mod:`.main`) and the built-in commands, each a plugin module
registered through ``register_commands`` like any other. Layer 7 of 7.

For plugins' own commands, the public helpers are importable from here: ``current_kernel`` (the
running command's kernel, its configuration checked), ``read_text`` (a script file, decoded as
XML or text says), ``draw_still`` (one frame to a picture), ``perform_live`` / ``perform_to_file``
(a script shown in a window, or baked and rendered to a video), ``render_scene`` (tracks rendered
to a video, GIF or frames, with their sound)."""

from embr_kernel.cli.main import cli, current_kernel, main
from embr_kernel.cli.performing import perform_live, perform_to_file
from embr_kernel.cli.render_commands import draw_still, render_scene
from embr_kernel.cli.script_commands import read_text

__all__ = [
    "cli",
    "current_kernel",
    "draw_still",
    "main",
    "perform_live",
    "perform_to_file",
    "read_text",
    "render_scene",
]
