"""Where the body stands: BML's ``<posture>``, ``<postureShift>`` and ``<locomotion>`` as
``ROOT_CONSTRAINT`` key poses (and pose parts' constraints).

The locomotion subset: a straight-line walk on a flat floor to a scene target or an ``"x y"`` point
(agent space, metres), turning toward it in place first; ``manner`` WALK or RUN (others are walked,
with a warning); procedural steps with planted feet (the root actuator's). No path planning,
obstacles or stairs. A stance (STANDING, SITTING, CROUCHING) lowers, shifts and leans the pelvis
over planted feet; LYING is not realized. Both start from where the character stands when the
block is compiled (:class:`Ground`), and a ``<posture>`` returns to standing there at its end.
"""

from __future__ import annotations

import math

import attrs

from embr_kernel import description as d

SPEED = {"WALK": 1.2, "RUN": 2.6}  # metres per second, nominal
TURN_SPEED = math.radians(150.0)  # radians per second when turning in place
SETTLE = 0.3  # seconds from arriving (relax) to standing still (end)
LEG = 0.802  # the default character's leg (hip, knee, ankle), metres: what the stances are written for


PIVOT = (0.0, 0.128, 0.051)  # the default character's root at rest (agent space): what leans turn about


@attrs.frozen
class Ground:
    """Where and how the character stands, as ROOT_CONSTRAINT states it: the root displaced by
    (x, y, z) from its rest place ``pivot``, turned by ``heading`` (degrees, positive to the left)
    and leant forward by ``lean`` (degrees)."""

    x: float = 0.0
    y: float = 0.0
    heading: float = 0.0
    z: float = 0.0
    lean: float = 0.0
    pivot: tuple[float, float, float] = PIVOT

    @classmethod
    def of(cls, character, pose) -> Ground:
        """Read off ``pose`` (the root's translation and rotation against the rest pose)."""
        import numpy as np

        from embr_kernel import quaternion
        from embr_kernel.conventions import FORWARD
        rest = character.rest_pose()
        root = int(np.flatnonzero(character.skeleton.parents < 0)[0])
        x, y, z = (float(v) for v in pose.translation[root] - rest.translation[root])
        f = quaternion.rotate(quaternion.multiply(pose.rotation[root], quaternion.conjugate(rest.rotation[root])),
                              FORWARD)
        heading = math.degrees(math.atan2(float(f[0]), float(-f[1])))
        lean = math.degrees(math.atan2(float(-f[2]), math.hypot(float(f[0]), float(f[1]))))
        return cls(x, y, heading, z, lean, tuple(float(v) for v in rest.translation[root]))

    @property
    def home(self) -> bool:
        return (self.x, self.y, self.z, self.heading, self.lean) == (0.0, 0.0, 0.0, 0.0, 0.0)

    @property
    def standing(self) -> Ground:
        """Upright at the same spot, facing the same way."""
        return attrs.evolve(self, z=0.0, lean=0.0)

    def root(self, gait: str | None = None) -> d.RootConstraint:
        return d.RootConstraint((round(self.x, 4), round(self.y, 4), round(self.z, 4)), round(self.heading, 4),
                                round(self.lean, 4), gait)

    def direction(self, v) -> tuple[float, float, float]:
        """A direction given for the body at home, turned and leant as it now stands."""
        x, y, z = v
        lean, turn = math.radians(self.lean), math.radians(self.heading)
        y, z = y * math.cos(lean) - z * math.sin(lean), y * math.sin(lean) + z * math.cos(lean)
        x, y = x * math.cos(turn) - y * math.sin(turn), x * math.sin(turn) + y * math.cos(turn)
        return (round(x, 6), round(y, 6), round(z, 6))

    def point(self, p) -> tuple[float, float, float]:
        """A point given relative to the body at home (as lexicon targets are) where it now stands."""
        if self.home:
            return tuple(p)
        moved = self.direction(tuple(a - b for a, b in zip(p, self.pivot)))
        return tuple(round(c + m + o, 6) for c, m, o in zip(self.pivot, moved, (self.x, self.y, self.z)))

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


def grounds(schedule, targets, lexicon, start: Ground, leg: float) -> tuple[dict[str, Ground], Ground]:
    """Where and how the body stands as each behaviour of a solved block starts — as at ``start``,
    or as the last locomotion (arrived: relax) or postureShift (end) before it left it — and
    after the block."""
    changes = []  # (when, behaviour, ground before, ground after), in time order
    ground = start
    for b in sorted((b for b in schedule.realized if b.kind in ("locomotion", "postureShift")),
                    key=lambda b: schedule.time(b.id, "start")):
        try:
            if b.kind == "locomotion":
                _, _, heading, (x, y) = route(b, targets, ground)
                after, when = attrs.evolve(ground, x=x, y=y, heading=heading, z=0.0, lean=0.0), "relax"
            else:
                stance = next((a.get("type") for tag, a in b.children if tag == "stance"), None)
                if not stance or stance.upper() == "LYING":
                    continue
                after, when = stance_of(stance, lexicon, ground, leg), "end"
        except LookupError:
            continue
        changes.append((schedule.time(b.id, when), b.id, ground, after))
        ground = after
    found = {}
    for b in schedule.realized:
        at = schedule.time(b.id, "start") if (b.id, "start") in schedule.times else 0.0
        found[b.id] = start
        for when, changer, before, after in changes:
            if changer == b.id:
                found[b.id] = before
                break
            if when <= at + 1e-6:
                found[b.id] = after
    return found, ground


def destination(b, targets) -> tuple[float, float]:
    """The floor point a locomotion goes to: ``"x y"`` metres, or a scene target's spot."""
    text = (b.attributes.get("target") or "").strip()
    parts = text.replace(",", " ").split()
    if len(parts) in (2, 3):
        try:
            x, y = float(parts[0]), float(parts[1])
            if math.isfinite(x) and math.isfinite(y):
                return x, y
        except ValueError:
            pass
    if text in targets:
        x, y, _ = targets[text]
        return float(x), float(y)
    raise LookupError(f"[NO_SUCH_TARGET] locomotion '{b.id}': no target '{text}' (an \"x y\" point in metres, "
                      f"or one of: {', '.join(sorted(targets))})")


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
    """Nominal syncs: the turn (start → ready), the walk (→ relax), standing still (→ end)."""
    try:
        turn, distance, _, _ = route(b, targets, ground)
    except LookupError:
        turn, distance = 0.0, 2.0  # reported when compiled
    ready = turn / TURN_SPEED
    relax = ready + max(distance / SPEED[gait(b)], 0.3)
    return {"ready": ready, "relax": relax, "end": relax + SETTLE}


def locomotion_keys(b, times, targets, ground: Ground):
    """Turn toward the target in place (ready, standing up first if need be), walk there (relax),
    stand still (end)."""
    _, _, heading, (x, y) = route(b, targets, ground)
    walking = gait(b)
    turned = attrs.evolve(ground.standing, heading=heading)
    there = attrs.evolve(turned, x=x, y=y)
    return [(times["ready"], "ready", (turned.root(walking),)), (times["relax"], "relax", (there.root(walking),)),
            (times["end"], "end", (there.root(),))]


def stance_of(name: str, lexicon, ground: Ground, leg: float) -> Ground:
    """How the body stands in stance ``name`` at the spot and heading of ``ground``."""
    entry = lexicon.find("stance", name)
    scale = leg / LEG
    sx, sy, sz = (v * scale for v in entry.target)
    turn = math.radians(ground.heading)  # the stance's offset is in the character's own frame
    x = ground.x + sx * math.cos(turn) - sy * math.sin(turn)
    y = ground.y + sx * math.sin(turn) + sy * math.cos(turn)
    return attrs.evolve(ground, x=x, y=y, z=sz, lean=entry.lean)


def posture_keys(b, times, lexicon, ground: Ground, leg: float, rest_pose: str):
    """The stance's root key and the pose parts' constraints (moved with the stance): reached at
    ready and held to relax, then standing with arms and head at rest by end (``postureShift``:
    reached at end and kept)."""
    held, rest = [], []
    stance = next((a.get("type") for tag, a in b.children if tag == "stance"), None)
    posed = ground
    if stance:
        if stance.upper() == "LYING":
            raise LookupError(f"[BEHAVIOR_TYPE_NOT_SUPPORTED] {b.kind} '{b.id}': the LYING stance is not realized "
                              "(no lying-down motion): the character keeps its stance")
        posed = stance_of(stance, lexicon, ground.standing, leg)
        held.append(posed.root())
        rest.append(ground.root())
    for tag, a in b.children:
        if tag != "pose":
            continue
        entry = lexicon.find("pose", a.get("lexeme", ""))
        constraints = posed.apply(entry.for_part(a.get("part")))
        held += constraints
        for group in sorted({c.body_group for c in constraints}):
            if group.startswith("head"):
                rest.append(d.LookAtConstraint(group, ground.point((0.0, -2.0, 0.73))))
            else:
                rest.append(d.PoseTarget(group, rest_pose))
    if not held:
        return []
    if b.kind == "postureShift":
        return [(times["end"], "end", tuple(held))]
    return [(times["ready"], "ready", tuple(held)), (times["relax"], "relax", tuple(held)),
            (times["end"], "end", tuple(rest))]
