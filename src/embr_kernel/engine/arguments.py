"""The checks every public method of the engine makes of its arguments first: a wrong type or
range is a :class:`~embr_kernel.core.errors.UsageError` naming the argument, before anything changes."""

from __future__ import annotations

import math
import numbers
import re
from collections.abc import Iterable, Mapping

import numpy as np

from embr_kernel.core import description as d
from embr_kernel.core.audio import Sound
from embr_kernel.core.character import Character
from embr_kernel.core.errors import UsageError, shown
from embr_kernel.engine.scene import InstanceSpec
from embr_kernel.plugin_system.kernel import Kernel


def number(value, what: str, low: float | None = None, high: float | None = None) -> float:
    """``value`` as a finite float within ``low``..``high``; a UsageError naming ``what`` otherwise."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise UsageError(f"{what} must be a number, got {shown(value)}")
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if not math.isfinite(number):
        raise UsageError(f"{what} must be a finite number, got {shown(value)}")
    if (low is not None and number < low) or (high is not None and number > high):
        bounds = (
            f"from {low:g} to {high:g}"
            if low is not None and high is not None
            else f"at least {low:g}"
            if low is not None
            else f"at most {high:g}"
        )
        raise UsageError(f"{what} must be {bounds}, got {number:g}")
    return number


def integers(values, what: str) -> list[int]:
    """``values`` (an iterable of integers) as a list; a UsageError naming ``what`` otherwise."""
    if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
        raise UsageError(f"{what} must be a sequence of integers, e.g. [3], got {shown(values)}")
    values = list(values)
    wrong = [v for v in values if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Integral)]
    if wrong:
        raise UsageError(f"{what} must hold integers, got {shown(wrong[0])}")
    return [int(v) for v in values]


def numbered(values, what: str, low: int, high: int, unknown: str) -> list[int]:
    """``values``, integers in ``low``..``high``; else a UsageError: ``unknown`` with the first in its ``{}``."""
    given = integers(values, what)
    wrong = [n for n in given if not low <= n <= high]
    if wrong:
        raise UsageError(unknown.format(wrong[0]))
    return given


def texts(values, what: str) -> tuple[str, ...]:
    """``values`` (an iterable of strings) as a tuple; a UsageError naming ``what`` otherwise."""
    if isinstance(values, str) or not isinstance(values, Iterable):
        raise UsageError(f"{what} must be a sequence of strings, e.g. ('id',), got {shown(values)}")
    values = tuple(values)
    for value in values:
        text(value, f"each of {what}")
    return values


def flag(value, what: str) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise UsageError(f"{what} must be True or False, got {shown(value)}")
    return bool(value)


def sound(value) -> Sound:
    if not isinstance(value, Sound):
        raise UsageError(f"play takes a Sound (embr_kernel.core.audio), got {shown(value)}")
    return value


def text(value, what: str, hint: str = "") -> str:
    if not isinstance(value, str):
        raise UsageError(f"{what} must be a string, got {shown(value)}{hint}")
    return value


def script(script) -> None:
    if not isinstance(script, d.Script):
        raise UsageError(f"expected a motion description (embr_kernel.core.description.Script), got {shown(script)}")


def location(text: str) -> d.Location:
    """An event's ``file:line:col`` (or ``file``) back as a Location."""
    match = re.fullmatch(r"(.*):(\d+):(\d+)", text)
    return d.Location(match[1], int(match[2]), int(match[3])) if match else d.Location(text or "<script>", 0)


def engine(kernel, scene, seed, characters):
    """The :class:`~embr_kernel.engine.Engine`'s own arguments checked; ``scene`` as a list (or None)."""
    if kernel is not None and not isinstance(kernel, Kernel):
        raise UsageError(f"kernel must be an embr_kernel.Kernel (or None), got {shown(kernel)}")
    if scene is not None and (isinstance(scene, (str, bytes)) or not isinstance(scene, Iterable)):
        raise UsageError(f"scene must be a sequence of InstanceSpec (or None), got {shown(scene)}")
    scene = list(scene) if scene is not None else None
    if scene is not None and not all(isinstance(spec, InstanceSpec) for spec in scene):
        raise UsageError(f"scene must hold InstanceSpec objects, got {shown(scene)}")
    if characters is not None and not (
        isinstance(characters, Mapping) and all(isinstance(c, Character) for c in characters.values())
    ):
        raise UsageError(f"characters must map names to Character objects, got {shown(characters)}")
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
        raise UsageError(f"seed must be an integer ≥ 0, got {shown(seed)}")
    return scene
