"""The ``embr`` command: the group (:mod:`.main`) and the built-in commands, each a plugin module
registered through ``register_commands`` like any other. Layer 7 of 7.

For plugins' own commands, the public helpers are importable from here."""

from embr_kernel.cli.main import cli, current_kernel, main

__all__ = ["cli", "current_kernel", "main"]
