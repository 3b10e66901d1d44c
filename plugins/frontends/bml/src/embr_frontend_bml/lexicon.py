"""The lexicon: what a BML lexeme looks like on EMBR's key poses.

Data files (``lexicon/*.toml`` in this package; more from the ``[frontends.bml] lexicons`` option,
later files overriding earlier entries): gestures as key poses in EMBRScript constraint syntax tagged
with the sync they are reached at, with nominal sync times; head movements as look-at targets; face
lexemes, emotions and FACS action units as morph weights; stances as root displacements and pose
parts as key poses. Lookup is case-insensitive, by name or
alias; an unknown lexeme names the closest.
"""

from __future__ import annotations

import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Literal, overload

import attrs

from embr_kernel.core import description as d
from embr_kernel.core.errors import EmbrError, did_you_mean

from .points import Point

HERE = Path(__file__).parent / "lexicon"


@attrs.frozen
class GestureKey:
    sync: str
    constraints: tuple  # description constraints (right hand unless mirrored)


@attrs.frozen
class Gesture:
    name: str
    hands: str  # "RH", "LH" or "2H": what it is made for
    syncs: Mapping[str, float]  # nominal times from start
    keys: tuple[GestureKey, ...]
    description: str = ""
    expressivity: Mapping[str, float] = attrs.field(factory=dict)
    source: str = ""
    left: tuple[GestureKey, ...] = ()  # the left hand's own key poses (default: the right's, mirrored)
    shortest: Mapping[str, float] = attrs.field(factory=dict)  # sync → least seconds of the phase ending there
    longest: Mapping[str, float] = attrs.field(factory=dict)  # sync → most seconds of the phase ending there

    def for_hands(self, mode: str | None) -> tuple[GestureKey, ...]:
        """The key poses for ``mode`` (BML's LEFT_HAND, RIGHT_HAND, BOTH_HANDS; default: the entry's)."""
        mode = (mode or {"LH": "LEFT_HAND", "2H": "BOTH_HANDS"}.get(self.hands, "RIGHT_HAND")).upper()
        left = self.left or tuple(GestureKey(k.sync, tuple(mirror(c) for c in k.constraints)) for k in self.keys)
        if mode == "LEFT_HAND":
            return left
        if mode == "BOTH_HANDS":
            by_sync = {k.sync: k.constraints for k in left}
            return tuple(GestureKey(k.sync, k.constraints + by_sync.get(k.sync, ())) for k in self.keys) + tuple(
                k for k in left if k.sync not in {r.sync for r in self.keys}
            )
        return self.keys


@attrs.frozen
class HeadMovement:
    name: str
    syncs: Mapping[str, float]
    keys: tuple[tuple[str, Point], ...]  # (sync, look-at target)
    period: float
    description: str = ""
    shortest: Mapping[str, float] = attrs.field(factory=dict)
    longest: Mapping[str, float] = attrs.field(factory=dict)


@attrs.frozen
class Face:
    name: str
    morphs: Mapping[str, float]


@attrs.frozen
class Stance:
    """A ``<stance type>``: the root's displacement in the character's frame and a forward lean."""

    name: str
    target: Point
    lean: float = 0.0
    description: str = ""


@attrs.frozen
class PosePart:
    """A ``<pose lexeme>``: one key pose's constraints, written for ``part``."""

    name: str
    part: str  # RIGHT_ARM (mirrored for LEFT_ARM, doubled for ARMS), ARMS, HEAD, WHOLEBODY
    constraints: tuple
    description: str = ""

    def for_part(self, part: str | None) -> tuple:
        part = (part or self.part).upper()
        if self.part != "RIGHT_ARM":
            return self.constraints
        if part == "LEFT_ARM":
            return tuple(mirror(c) for c in self.constraints)
        if part in ("ARMS", "WHOLEBODY"):
            return self.constraints + tuple(mirror(c) for c in self.constraints)
        return self.constraints


#: Any entry of the lexicon (what :meth:`Lexicon.find` returns for a kind not known in advance).
Entry = Gesture | HeadMovement | Face | Stance | PosePart

_SIDES = {"rarm": "larm", "larm": "rarm", "rhand": "lhand", "lhand": "rhand"}


def mirror(c):
    """A constraint for the other side: x negated, right ↔ left groups and joints."""
    changes = {}
    if hasattr(c, "body_group"):
        changes["body_group"] = _SIDES.get(c.body_group, c.body_group)
    if hasattr(c, "joint") and c.joint is not None:
        changes["joint"] = _SIDES.get(c.joint, c.joint)
    for field in ("target", "direction"):
        if hasattr(c, field):
            x, y, z = getattr(c, field)
            changes[field] = (-x, y, z)
    if isinstance(c, d.OrientationConstraint):
        x, y, z = c.normal
        changes["normal"] = (-x, y, z)
    return attrs.evolve(c, **changes)  # a swivel angle stays: the arm solver mirrors it for the right arm


class Lexicon:
    def __init__(self, files: Iterable[Path] = ()):
        self.gestures: dict[str, Gesture] = {}
        self.heads: dict[str, HeadMovement] = {}
        self.faces: dict[str, Face] = {}
        self.units: dict[str, Face] = {}
        self.stances: dict[str, Stance] = {}
        self.poses: dict[str, PosePart] = {}
        self.names: dict[tuple[str, str], str] = {}  # (kind, lower-case name or alias) → name
        self.files = [*sorted(HERE.glob("*.toml")), *[Path(f) for f in files]]
        for path in self.files:
            self._load(path)

    def _load(self, path: Path) -> None:
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except (OSError, tomllib.TOMLDecodeError) as error:
            raise EmbrError(f"{path}: cannot read the lexicon: {error}") from None
        for name, entry in data.get("gesture", {}).items():
            keys, left = (
                tuple(
                    GestureKey(k["sync"], _constraints(k["embr"], f"{path}: gesture {name}"))
                    for k in entry.get(field, ())
                )
                for field in ("key", "left")
            )
            self._add(
                "gesture",
                name,
                entry.get("aliases", ()),
                Gesture(
                    name,
                    entry.get("hands", "RH"),
                    dict(entry["syncs"]),
                    keys,
                    entry.get("description", ""),
                    dict(entry.get("expressivity", {})),
                    str(path),
                    left,
                    *_limits(entry, f"{path}: gesture {name}"),
                ),
                self.gestures,
            )
        for name, entry in data.get("head", {}).items():
            self._add(
                "head",
                name,
                entry.get("aliases", ()),
                HeadMovement(
                    name,
                    dict(entry["syncs"]),
                    tuple((k["sync"], tuple(k["target"])) for k in entry["keys"]),
                    float(entry.get("period", 0.4)),
                    entry.get("description", ""),
                    *_limits(entry, f"{path}: head {name}"),
                ),
                self.heads,
            )
        for name, entry in data.get("face", {}).items():
            self._add("face", name, entry.get("aliases", ()), Face(name, dict(entry.get("morphs", {}))), self.faces)
        for name, entry in data.get("stance", {}).items():
            self._add(
                "stance",
                name,
                entry.get("aliases", ()),
                Stance(
                    name,
                    _target(entry["target"], f"{path}: stance {name}"),
                    float(entry.get("lean", 0.0)),
                    entry.get("description", ""),
                ),
                self.stances,
            )
        for name, entry in data.get("pose", {}).items():
            self._add(
                "pose",
                name,
                entry.get("aliases", ()),
                PosePart(
                    name,
                    entry.get("part", "ARMS").upper(),
                    _constraints(entry["embr"], f"{path}: pose {name}"),
                    entry.get("description", ""),
                ),
                self.poses,
            )
        for unit, morphs in data.get("au", {}).items():
            self.units[str(unit)] = Face(f"AU{unit}", dict(morphs))
        if "neutral" in data:
            self.neutral = tuple(data["neutral"])

    def _add(self, kind: str, name: str, aliases, entry, table: dict) -> None:
        table[name] = entry
        for key in (name, *aliases):
            self.names[(kind, key.lower())] = name

    @overload
    def find(self, kind: Literal["gesture"], name: str) -> Gesture: ...
    @overload
    def find(self, kind: Literal["head"], name: str) -> HeadMovement: ...
    @overload
    def find(self, kind: Literal["face"], name: str) -> Face: ...
    @overload
    def find(self, kind: Literal["stance"], name: str) -> Stance: ...
    @overload
    def find(self, kind: Literal["pose"], name: str) -> PosePart: ...
    @overload
    def find(self, kind: str, name: str) -> Entry: ...

    def find(self, kind: str, name: str) -> Entry:
        """The entry of ``kind`` ("gesture", "head", "face", "stance", "pose") named or aliased ``name``."""
        tables: dict[str, Mapping[str, Entry]] = {
            "gesture": self.gestures,
            "head": self.heads,
            "face": self.faces,
            "stance": self.stances,
            "pose": self.poses,
        }
        table = tables[kind]
        real = self.names.get((kind, name.lower()))
        if real is None:
            known = [n for k, n in self.names if k == kind]
            raise LookupError(f"unknown {kind} lexeme '{name}'{did_you_mean(name.lower(), known)}")
        return table[real]

    def movement(self, kind: str, name: str) -> Gesture | HeadMovement:
        """A gesture's (``kind`` "gesture") or else a head movement's entry: the two the lexicon times."""
        return self.find("gesture", name) if kind == "gesture" else self.find("head", name)


def _target(values, where: str) -> Point:
    """A stance's root displacement: three numbers (metres), else the lexicon author's error."""
    try:
        x, y, z = (float(v) for v in values)
    except (TypeError, ValueError):
        raise EmbrError(f"{where}: target must be [x, y, z] in metres, got {values!r}") from None
    return (x, y, z)


def _limits(entry, where: str) -> tuple[dict[str, float], dict[str, float]]:
    """An entry's ``min`` and ``max`` tables: seconds of the phase that ends at each sync named
    (known syncs, finite, not negative, each min at most its max)."""
    import math

    from .model import GESTURE_SYNCS

    found = []
    for field in ("min", "max"):
        table = entry.get(field, {})
        try:
            values = {str(s): float(v) for s, v in table.items()}
        except (AttributeError, TypeError, ValueError):
            raise EmbrError(f"{where}: {field} must map syncs to seconds, e.g. {{ stroke = 0.15 }}") from None
        for sync, value in values.items():
            if sync not in GESTURE_SYNCS[1:]:
                raise EmbrError(
                    f"{where}: {field} names '{sync}'{did_you_mean(sync, list(GESTURE_SYNCS[1:]))}; "
                    f"a phase is named by the sync it ends at ({', '.join(GESTURE_SYNCS[1:])})"
                )
            if not math.isfinite(value) or value < 0:
                raise EmbrError(f"{where}: {field} {sync} = {value:g}: expected seconds, 0 or more")
        found.append(values)
    for sync, least in found[0].items():
        if sync in found[1] and least > found[1][sync]:
            raise EmbrError(f"{where}: min {sync} = {least:g} is more than max {sync} = {found[1][sync]:g}")
    return found[0], found[1]


def _constraints(text: str, where: str) -> tuple:
    from embr_frontend_embrscript import parse

    wrapped = "BEGIN K_POSE_SEQUENCE\nCHARACTER:Amber\nSTART:0\nBEGIN K_POSE\nTIME_POINT:+100\n" + text + "END\nEND\n"
    try:
        script = parse(wrapped, where)
    except Exception as error:  # a broken data file is the lexicon author's error, with its place
        raise EmbrError(f"{where}: {error}") from None
    key = script.sequences[0].elements[0]
    assert isinstance(key, d.KeyPose)  # the wrapper above is one K_POSE
    return key.constraints


_DEFAULT: Lexicon | None = None


def default_lexicon() -> Lexicon:
    global _DEFAULT
    if _DEFAULT is None:
        _DEFAULT = Lexicon()
    return _DEFAULT
