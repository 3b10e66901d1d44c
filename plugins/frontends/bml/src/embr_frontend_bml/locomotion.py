"""Where the body stands: BML's ``<posture>``, ``<postureShift>`` and ``<locomotion>`` as
``ROOT_CONSTRAINT`` key poses (compiled by :mod:`.behaviours.posture`, with the pose parts).

The locomotion subset: a straight-line walk on a flat floor to a scene target or an ``"x y"`` point
(agent space, metres, at most :data:`FARTHEST` away), turning toward it in place first (standing up
first if it sits or crouches); ``manner`` WALK or RUN (others are walked, with a warning);
procedural steps with planted feet (the root actuator's). No path planning, obstacles or stairs. A
stance (STANDING, SITTING, CROUCHING) lowers, shifts and leans the pelvis over planted feet; LYING
is not realized. Where the body stands (:class:`Ground`) is read off the pose when a block is
compiled and carried through the block in time order: a locomotion moves it (from its relax), a
``<posture>``'s stance holds from its ready to its end (then the stance before it is back), a
``<postureShift>``'s from its end.
"""

from __future__ import annotations

import math

import attrs

from embr_kernel.core import description as d
from embr_kernel.core.numbers import plain_number

from .points import Point, point

SPEED = {"WALK": 1.2, "RUN": 2.6}  # metres per second, nominal
TURN_SPEED = math.radians(150.0)  # radians per second when turning in place
SETTLE = 0.3  # seconds from arriving (relax) to standing still (end)
RISE_SPEED = 0.5  # metres per second the pelvis rises when standing up before a walk
FARTHEST = 1000.0  # metres: the longest walk
LEG = 0.802  # the reference body's leg (hip, knee, ankle), metres: what the stances are written for


PIVOT = (0.0, 0.128, 0.051)  # the reference body's root at rest (agent space): what leans turn about


@attrs.frozen
class Ground:
    """Where and how the character stands: the spot its feet are on (the root's displacement on the
    floor when it stands upright, x and y), its ``heading`` (degrees, positive to the left) and its
    stance — the pelvis shifted by ``shift`` (x left, y back, in its own frame), lowered by ``z``
    (negative) and leant forward by ``lean`` (degrees) — about its rest place ``pivot``."""

    x: float = 0.0
    y: float = 0.0
    heading: float = 0.0
    z: float = 0.0
    lean: float = 0.0
    shift: tuple[float, float] = (0.0, 0.0)
    pivot: Point = PIVOT

    @classmethod
    def of(cls, character, pose) -> Ground:
        """Read off ``pose``: the root's translation and rotation against the rest pose; the spot
        from the feet (their midpoint against the rest pose's) where the character has them."""
        import numpy as np

        from embr_kernel.core import quaternion

        rest = character.rest_pose()
        root = int(np.flatnonzero(character.skeleton.parents < 0)[0])
        x, y, z = (float(v) for v in pose.translation[root] - rest.translation[root])
        heading, lean = (math.degrees(a) for a in quaternion.heading_and_lean(pose.rotation[root], rest.rotation[root]))
        ground = cls(x, y, heading, z, lean, pivot=point(float(v) for v in rest.translation[root]))
        try:
            feet = [character.joint(n) for n in ("foot.Left", "foot.Right")]
        except LookupError:
            return ground
        now = character.skeleton.world(pose.rotation, pose.translation)[0][feet].mean(0)
        home = character.skeleton.world(rest.rotation, rest.translation)[0][feet].mean(0) - rest.translation[root]
        sx, sy, _ = cls(heading=heading).direction(tuple(home))  # the feet's midpoint, turned as it is
        spot = (
            float(now[0]) - sx - float(rest.translation[root][0]),
            float(now[1]) - sy - float(rest.translation[root][1]),
        )
        if math.hypot(spot[0] - x, spot[1] - y) < 1e-4:
            return ground
        back = cls(heading=-heading).direction((x - spot[0], y - spot[1], 0.0))  # in its own frame
        return attrs.evolve(ground, x=spot[0], y=spot[1], shift=(back[0], back[1]))

    @property
    def home(self) -> bool:
        return (self.x, self.y, self.z, self.heading, self.lean, self.shift) == (0.0, 0.0, 0.0, 0.0, 0.0, (0.0, 0.0))

    @property
    def standing(self) -> Ground:
        """Upright on the same spot, facing the same way."""
        return attrs.evolve(self, z=0.0, lean=0.0, shift=(0.0, 0.0))

    @property
    def displacement(self) -> Point:
        """The root's displacement from its rest place (ROOT_CONSTRAINT's TARGET)."""
        sx, sy, _ = attrs.evolve(self, lean=0.0).direction((self.shift[0], self.shift[1], 0.0))
        return (self.x + sx, self.y + sy, self.z)

    def root(self, gait: str | None = None) -> d.RootConstraint:
        return d.RootConstraint(
            point(round(v, 4) for v in self.displacement), round(self.heading, 4), round(self.lean, 4), gait
        )

    def direction(self, v) -> Point:
        """A direction given for the body at home, turned and leant as it now stands."""
        x, y, z = v
        lean, turn = math.radians(self.lean), math.radians(self.heading)
        y, z = y * math.cos(lean) - z * math.sin(lean), y * math.sin(lean) + z * math.cos(lean)
        x, y = x * math.cos(turn) - y * math.sin(turn), x * math.sin(turn) + y * math.cos(turn)
        return (round(x, 6), round(y, 6), round(z, 6))

    def point(self, p: Point) -> Point:
        """A point given relative to the body at home (as lexicon targets are) where it now stands."""
        if self.home:
            return point(p)
        moved = self.direction(tuple(a - b for a, b in zip(p, self.pivot, strict=True)))
        return point(round(c + m + o, 6) for c, m, o in zip(self.pivot, moved, self.displacement, strict=True))

    def apply(self, constraints) -> tuple:
        """Body-relative constraints (hand targets, head look-ats) moved to where the body stands."""
        if self.home:
            return tuple(constraints)
        moved = []
        for c in constraints:
            if isinstance(c, (d.PositionConstraint, d.LookAtConstraint)):
                c = attrs.evolve(c, target=self.point(c.target))
            elif isinstance(c, d.OrientationConstraint):
                c = attrs.evolve(c, direction=self.direction(c.direction))
            moved.append(c)
        return tuple(moved)


class Timeline:
    """A state over a block (where the body stands, where it looks): ``(seconds, owner, value)``
    changes, each from then on; ``at(t, excluding)`` leaves out an owner's own changes."""

    def __init__(self, start):
        self.changes: list[tuple[float, str, object]] = [(-math.inf, "", start)]

    def at(self, t: float, excluding: str = ""):
        found = self.changes[0][2]
        for when, owner, value in self.changes:
            if when <= t + 1e-6 and owner != excluding:
                found = value
        return found

    def add(self, when: float, owner: str, value) -> None:
        self.changes.append((when, owner, value))
        self.changes.sort(key=lambda c: c[0])


MOVERS = ("locomotion", "posture", "postureShift")


def _moves(b, times, targets, lexicon, ground: Ground, leg: float) -> list[tuple[float, Ground]]:
    """The changes behaviour ``b`` makes to where the body stands: (seconds, ground)."""
    try:
        if b.kind == "locomotion":
            _, _, heading, (x, y) = route(b, targets, ground)
            return [(times["relax"], attrs.evolve(ground.standing, x=x, y=y, heading=heading))]
        stance = stance_type(b)
        if not stance or stance.upper() == "LYING":
            return []
        posed = stance_of(stance, lexicon, ground, leg)
        if b.kind == "postureShift":
            return [(times["end"], posed)]
        return [(times["ready"], posed), (times["end"], ground)]
    except (LookupError, KeyError):
        return []


def grounds(schedule, targets, lexicon, start: Ground, leg: float) -> tuple[dict[str, Ground], Ground]:
    """Where and how the body stands as each behaviour of a solved block starts, and after it."""
    timeline = Timeline(start)
    starts = {
        b.id: schedule.time(b.id, "start") if (b.id, "start") in schedule.times else 0.0 for b in schedule.realized
    }
    for b in sorted((b for b in schedule.realized if b.kind in MOVERS), key=lambda b: starts[b.id]):
        times = {s: schedule.time(b.id, s) for s in b.syncs if (b.id, s) in schedule.times}
        for when, ground in _moves(b, times, targets, lexicon, timeline.at(starts[b.id]), leg):
            timeline.add(when, b.id, ground)
    found = {b.id: timeline.at(starts[b.id], excluding=b.id) for b in schedule.realized}
    return found, timeline.at(math.inf)


def planned_grounds(behaviours, targets, lexicon, start: Ground, leg: float) -> dict[str, Ground]:
    """Before solving: where each locomotion starts from, taking them (and postureShifts) in the
    order written."""
    ground, found = start, {}
    for b in behaviours:
        if b.kind not in MOVERS:
            continue
        found[b.id] = ground
        if b.kind != "posture":
            moved = _moves(b, {"relax": 0.0, "end": 0.0, "ready": 0.0}, targets, lexicon, ground, leg)
            ground = moved[-1][1] if moved else ground
    return found


def destination(b, targets) -> tuple[float, float]:
    """The floor point a locomotion goes to: ``"x y"`` metres, or a scene target's spot."""
    text = (b.attributes.get("target") or "").strip()
    parts = text.replace(",", " ").split()
    if len(parts) in (2, 3):
        x, y = plain_number(parts[0]), plain_number(parts[1])
        if x is not None and y is not None and math.hypot(x, y) <= FARTHEST:
            return x, y
    if text in targets:
        x, y, _ = targets[text]
        return float(x), float(y)
    raise LookupError(
        f"[NO_SUCH_TARGET] locomotion '{b.id}': no target '{text}' (an \"x y\" point in metres, "
        f"at most {FARTHEST:g} m away, or one of: {', '.join(sorted(targets))})"
    )


def gait(b) -> str:
    manner = (b.attributes.get("manner") or "WALK").upper()
    return manner if manner in d.GAITS else "WALK"


def route(b, targets, ground: Ground) -> tuple[float, float, float, tuple[float, float]]:
    """(turn in radians, distance in metres, heading in degrees, destination) of a locomotion."""
    x, y = destination(b, targets)
    dx, dy = x - ground.x, y - ground.y
    distance = math.hypot(dx, dy)
    heading = math.degrees(math.atan2(dx, -dy)) if distance > 1e-3 else ground.heading
    turn = abs(math.remainder(math.radians(heading - ground.heading), math.tau))
    return turn, distance, heading, (x, y)


def nominal(b, targets, ground: Ground) -> dict[str, float]:
    """Nominal syncs: standing up and the turn (start → ready), the walk (→ relax), standing still
    (→ end)."""
    try:
        turn, distance, _, _ = route(b, targets, ground)
    except LookupError:
        turn, distance = 0.0, 2.0  # reported when compiled
    rise = abs(ground.z) / RISE_SPEED + (0.3 if ground.lean or any(ground.shift) else 0.0)
    ready = rise + turn / TURN_SPEED
    relax = ready + max(distance / SPEED[gait(b)], 0.3)
    return {"ready": ready, "relax": relax, "end": relax + SETTLE}


def locomotion_keys(b, times, targets, ground: Ground):
    """Turn toward the target in place (ready, standing up first if need be), walk there (relax),
    stand still (end)."""
    _, _, heading, (x, y) = route(b, targets, ground)
    walking = gait(b)
    turned = attrs.evolve(ground.standing, heading=heading)
    there = attrs.evolve(turned, x=x, y=y)
    return [
        (times["ready"], "ready", (turned.root(walking),)),
        (times["relax"], "relax", (there.root(walking),)),
        (times["end"], "end", (there.root(),)),
    ]


def stance_type(b) -> str | None:
    return next((a.get("type") for tag, a in b.children if tag == "stance"), None)


def stance_of(name: str, lexicon, ground: Ground, leg: float) -> Ground:
    """How the body stands in stance ``name`` on the spot and heading of ``ground``."""
    entry = lexicon.find("stance", name)
    sx, sy, sz = (v * leg / LEG for v in entry.target)
    return attrs.evolve(ground, z=sz, lean=entry.lean, shift=(sx, sy))


def posture_problems(b, lexicon) -> list[str]:
    """What of a posture cannot be realized (warnings; the rest of it is)."""
    problems, parts = [], 0
    stance = stance_type(b)
    if any(tag == "stance" for tag, _ in b.children) and not stance:
        problems.append(f"[BEHAVIOR_TYPE_NOT_SUPPORTED] {b.kind} '{b.id}': <stance> has no type: the stance stays")
    elif stance and stance.upper() == "LYING":
        problems.append(
            f"[BEHAVIOR_TYPE_NOT_SUPPORTED] {b.kind} '{b.id}': the LYING stance is not realized "
            "(no lying-down motion): the stance stays"
        )
    elif stance:
        try:
            lexicon.find("stance", stance)
        except LookupError as error:
            problems.append(f"[CANNOT_CREATE_BEHAVIOR] {b.kind} '{b.id}': {error}")
    for tag, a in b.children:
        if tag == "pose":
            try:
                lexicon.find("pose", a.get("lexeme", ""))
                parts += 1
            except LookupError as error:
                problems.append(f"[CANNOT_CREATE_BEHAVIOR] {b.kind} '{b.id}': {error}")
    if not parts and not (stance and stance.upper() in lexicon.stances):
        problems.append(f"[BEHAVIOR_TYPE_NOT_SUPPORTED] {b.kind} '{b.id}' has no stance or pose part to realize")
    return problems
