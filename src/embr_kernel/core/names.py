"""What a name may be where it becomes part of a path: a scene instance's name names its track
file, so it is an identifier, never a path."""

from __future__ import annotations

import re
from collections.abc import Iterable
from typing import Any

from embr_kernel.core.errors import ConfigError, shown

#: The longest instance name.
MAX_NAME_LENGTH = 64
#: What an instance name is: an identifier (it names files, so never a path).
INSTANCE_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def name_tuple(values: Iterable[str]) -> tuple[str, ...]:
    """Names as a tuple: the attrs converter of name fields (mypy cannot type ``converter=tuple``)."""
    return tuple(values)


def check_instance_name(name: Any, where: str) -> str:
    """``name`` if it is an instance name (an identifier of at most MAX_NAME_LENGTH characters:
    it names the instance's track file); a ConfigError naming ``where`` otherwise."""
    if not isinstance(name, str) or len(name) > MAX_NAME_LENGTH or not INSTANCE_NAME.fullmatch(name):
        raise ConfigError(
            f"{where}: the scene instance name {shown(name)} is not an identifier (letters, digits "
            f"and _, not starting with a digit, at most {MAX_NAME_LENGTH} characters)"
        )
    return name
