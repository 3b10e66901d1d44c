"""Fuzzing every reader of the project: ``python -m fuzz`` (see :mod:`fuzz.harness`)."""
