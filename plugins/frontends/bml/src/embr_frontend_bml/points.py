"""A point or direction in agent space (metres): three numbers, as the description's constraints
take them. :func:`point` makes one from a computed sequence, so the type checker knows it has three
(a generator's ``tuple(...)`` would have any number)."""

from __future__ import annotations

from collections.abc import Iterable

Point = tuple[float, float, float]


def point(values: Iterable[float]) -> Point:
    """The three numbers of ``values`` (a tuple, an array row, a generator) as a :data:`Point`,
    unconverted; anything but three of them is a ``ValueError``."""
    x, y, z = values
    return (x, y, z)
