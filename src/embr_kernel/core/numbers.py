"""The one grammar of numbers every reader takes — EMBRScript, BML, the configuration and the
command line: ASCII digits, an optional sign, point and exponent. Not Python's ``float`` grammar:
no ``nan``, ``inf``, ``1_0``, ``0x10`` or other scripts' digits, which a user never means."""

from __future__ import annotations

import math
import re

NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
INTEGER = re.compile(r"[+-]?[0-9]+")
#: An integer in the configuration or on the command line has at most this many digits.
MAX_INTEGER_DIGITS = 18
#: The longest number a reader looks at, in characters, where it sets no shorter limit.
MAX_CHARS = 64


def plain_number(text: str, max_chars: int = MAX_CHARS, exponent: bool = True) -> float | None:
    """The finite number ``text`` writes (at most ``max_chars`` characters; an ``e`` exponent only
    if ``exponent``), else None."""
    if not isinstance(text, str) or len(text) > max_chars or not NUMBER.fullmatch(text):
        return None
    if not exponent and ("e" in text or "E" in text):
        return None
    value = float(text)
    return value if math.isfinite(value) else None
