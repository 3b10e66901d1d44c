"""The plugin system: hook specifications, registries and their kinds, entry-point loading, the
configuration (embr.toml, environment, command line) and the ``Kernel`` that holds them; the
built-in blend policies registered through the same hooks.

Layer 5 of 7: imports the layers below it."""
