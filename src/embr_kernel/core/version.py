"""The kernel's version (read by the packaging tool from this file)."""

__version__ = "0.1.0"
