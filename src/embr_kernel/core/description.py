"""The motion description: what front-ends produce and the motion factory consumes.

Language-neutral and immutable. Times stay in the script's milliseconds and
angles in its degrees (the factory converts them); positions and directions
are in agent space, metres. Every node keeps where it came from
(:class:`Location`), which equality ignores, so a description parsed from
text compares equal to the same description built in code or re-parsed from
the formatter's output.
"""

from __future__ import annotations

import attrs

from embr_kernel.core.speech import Recording, VisemeCurves

Vector = tuple[float, float, float]

#: The default local axis of an orientation constraint (the original's −Z).
DEFAULT_NORMAL: Vector = (0.0, 0.0, -1.0)
AXES: dict[str, Vector] = {"Xaxis": (1.0, 0.0, 0.0), "Yaxis": (0.0, 1.0, 0.0), "Zaxis": (0.0, 0.0, 1.0)}


@attrs.frozen
class Location:
    source: str
    line: int
    column: int = 1

    def __str__(self) -> str:
        return f"{self.source}:{self.line}:{self.column}"


def _located():
    return attrs.field(default=None, eq=False, repr=False, kw_only=True)


def _warp():
    """A constraint's own TIME_WARP: the warp of the motion into its key pose."""
    return attrs.field(default=None, kw_only=True)


#: The most diagnostics a front-end reports per file (``embr check --max-errors``; one line counts the rest).
MAX_ERRORS = 100
#: The most characters of its source line a diagnostic shows, around its column (a 1 MB line
#: with thousands of errors must not print the line once per error).
EXCERPT_CHARS = 200


@attrs.frozen
class Diagnostic:
    """An error or warning about a script, with its location and the line it is on."""

    severity: str  # "error" or "warning"
    location: Location
    message: str
    text: str = ""  # the source line
    #: what it is about, as the front-end names it (BML: ``block:behaviour``, or the block's id)
    subject: str = attrs.field(default="", kw_only=True)
    #: where the caret goes in ``text`` once a long line is cut to its excerpt (None: at the column)
    caret: int | None = attrs.field(default=None, kw_only=True, repr=False)

    def __attrs_post_init__(self) -> None:
        # a long line is kept only as its excerpt: 10,000 diagnostics on a 1 MB line cost 10,000 excerpts
        if len(self.text) > 2 * EXCERPT_CHARS and self.caret is None:
            excerpt, caret = _excerpt(self.text.rstrip("\r\n"), self.location.column - 1)
            object.__setattr__(self, "text", excerpt)
            object.__setattr__(self, "caret", caret)

    def __str__(self) -> str:
        head = f"{self.location}: {self.severity}: {self.message}"
        if not self.text:
            return head
        if self.caret is not None:
            excerpt, caret = self.text, self.caret
        else:
            excerpt, caret = _excerpt(self.text.rstrip("\r\n"), self.location.column - 1)
        return f"{head}\n    {excerpt}\n    {' ' * caret}^"


def _excerpt(line: str, column: int) -> tuple[str, int]:
    """At most :data:`EXCERPT_CHARS` of ``line`` around ``column`` (0-based), with ``…`` where it
    is cut, and where the caret goes in it."""
    start = max(0, min(column - EXCERPT_CHARS // 2, len(line) - EXCERPT_CHARS))
    end = start + EXCERPT_CHARS
    excerpt = ("…" if start else "") + line[start:end].replace("\t", " ") + ("…" if end < len(line) else "")
    return excerpt, column - start + (1 if start else 0)


def capped(diagnostics: list[Diagnostic], max_errors: int = MAX_ERRORS, severity: str = "warning") -> list[Diagnostic]:
    """The first ``max_errors`` of ``diagnostics`` (in file order), then one line saying how many
    more there were (``severity``: that of the whole, "error" where the file is refused)."""
    if max_errors < 1:
        raise ValueError(f"max_errors must be at least 1, got {max_errors}")
    if len(diagnostics) <= max_errors:
        return list(diagnostics)
    ordered = sorted(diagnostics, key=lambda x: (x.location.source, x.location.line, x.location.column))
    rest = ordered[max_errors:]
    return ordered[:max_errors] + [omitted(len(rest), max_errors, rest[0].location, severity)]


def omitted(count: int, limit: int, location: Location, severity: str) -> Diagnostic:
    """The one line that stands for the ``count`` diagnostics a front-end left out over its cap of
    ``limit``, at the first of them."""
    return Diagnostic(
        severity,
        location,
        f"{count:,} more errors and warnings, the first of them here, are not "
        f"shown (at most {limit:,} per file; embr check --max-errors N shows more)",
    )


# -- times ------------------------------------------------------------------------------------


@attrs.frozen
class Start:
    """When a sequence starts: ``asap`` (now), ``+N`` ms from now, ``N`` ms after the last
    TIME_RESET, or ``N`` ms (±) from a speech's mark (``mark``: speech id, mark name)."""

    kind: str  # "asap", "relative", "absolute", "mark"
    value: float = 0.0
    mark: tuple[str, str] | None = None


@attrs.frozen
class TimePoint:
    """When a key pose is reached: ``+N`` ms after its sequence's START, ``N`` ms after TIME_RESET,
    or ``N`` ms (±) from a speech's mark (``mark``: speech id, mark name)."""

    value: float
    relative: bool = False
    mark: tuple[str, str] | None = None


@attrs.frozen
class TimeWarp:
    """A time-warp profile applied to normalised time: ``EXP;σ`` or ``TAN;σ``."""

    profile: str
    value: float = 1.0


# -- constraints ------------------------------------------------------------------------------


@attrs.frozen
class PositionConstraint:
    body_group: str
    joint: str
    target: Vector
    offset: Vector = (0.0, 0.0, 0.0)  # in the joint's local frame
    feedback_id: str | None = None
    time_warp: TimeWarp | None = _warp()
    location: Location | None = _located()


@attrs.frozen
class OrientationConstraint:
    """Make the joint's local axis ``normal`` point along ``direction`` (agent space)."""

    body_group: str
    joint: str
    direction: Vector
    normal: Vector = DEFAULT_NORMAL
    feedback_id: str | None = None
    time_warp: TimeWarp | None = _warp()
    location: Location | None = _located()


@attrs.frozen
class SwivelConstraint:
    body_group: str
    angle: float  # degrees; 0: the elbow hangs down
    feedback_id: str | None = None
    time_warp: TimeWarp | None = _warp()
    location: Location | None = _located()


@attrs.frozen
class LookAtConstraint:
    body_group: str
    target: Vector
    feedback_id: str | None = None
    time_warp: TimeWarp | None = _warp()
    location: Location | None = _located()


@attrs.frozen
class PoseTarget:
    body_group: str
    pose: str
    influence: float = 1.0
    feedback_id: str | None = None
    time_warp: TimeWarp | None = _warp()
    location: Location | None = _located()


@attrs.frozen
class MorphTarget:
    morph: str
    value: float
    feedback_id: str | None = None
    time_warp: TimeWarp | None = _warp()
    location: Location | None = _located()


@attrs.frozen
class ShaderTarget:
    parameter: str
    value: float
    feedback_id: str | None = None
    time_warp: TimeWarp | None = _warp()
    location: Location | None = _located()


@attrs.frozen
class AutonomousTarget:
    """Ramp an autonomous-behaviour parameter (``AUTONOMOUS_BEHAVIOR``)."""

    parameter: str
    value: float
    feedback_id: str | None = None
    time_warp: TimeWarp | None = _warp()
    location: Location | None = _located()


@attrs.frozen
class RootConstraint:
    """Where the whole body stands (``ROOT_CONSTRAINT``): the root (pelvis) displaced by ``target``
    from its rest place (agent space, metres: a negative z lowers it), turned by ``heading`` about
    the vertical (degrees, positive to the left) and tilted forward by ``lean`` (degrees). ``gait``
    None keeps the feet where they are (a stance change: the legs bend); ``WALK`` or ``RUN`` steps
    there with planted feet."""

    target: Vector
    heading: float = 0.0
    lean: float = 0.0
    gait: str | None = None
    feedback_id: str | None = None
    time_warp: TimeWarp | None = _warp()
    location: Location | None = _located()

    body_group = "root"  # one track per character: the root and the legs under it


GAITS = ("WALK", "RUN")


@attrs.frozen
class Lipsync:
    """A speech's mouth (``SPEECH`` plans it; no keyword): viseme curves sampled every frame over
    the key pose's span, on those of their morphs the character has."""

    curves: VisemeCurves = attrs.field(eq=False)
    feedback_id: str | None = None
    time_warp: TimeWarp | None = None
    location: Location | None = _located()


Constraint = (
    PositionConstraint
    | OrientationConstraint
    | SwivelConstraint
    | LookAtConstraint
    | PoseTarget
    | MorphTarget
    | ShaderTarget
    | AutonomousTarget
    | RootConstraint
    | Lipsync
)


# -- structure ----------------------------------------------------------------------------------


@attrs.frozen
class KeyPose:
    time_point: TimePoint
    constraints: tuple[Constraint, ...] = ()
    hold: float = 0.0
    nucleus: int | None = None
    location: Location | None = _located()


@attrs.frozen
class Animation:
    """Play a stored clip on a body group, time-scaled to end at ``time_point``."""

    time_point: TimePoint
    clip: str
    body_group: str
    hold: float = 0.0
    location: Location | None = _located()


@attrs.frozen
class Sequence:
    character: str
    start: Start = Start("absolute", 0.0)
    elements: tuple[KeyPose | Animation, ...] = ()
    fade_in: float = 0.0
    fade_out: float = 0.0
    time_warp: TimeWarp | None = None
    interpolation: str | None = None  # "linear", "slerp", "squad"; None: the original's choice
    location: Location | None = _located()


@attrs.frozen
class Nucleus:
    """Motion-quality parameters bound to key poses with ``NUCLEUS:id`` (nominally −1..1)."""

    id: int
    spatial: float = 0.0
    temporal: float = 0.0
    power: float = 0.0
    fluidity: float = 0.0
    location: Location | None = _located()


@attrs.frozen
class TimeReset:
    location: Location | None = _located()


@attrs.frozen
class FeedbackMessage:
    text: str
    location: Location | None = _located()


@attrs.frozen
class Speech:
    """A ``SPEECH``, planned when scheduled; plain ``text``, ``marks`` (name, offset), ``breaks`` (offset, s)."""

    id: str
    character: str
    text: str
    start: Start = Start("asap")
    marks: tuple[tuple[str, int], ...] = ()
    breaks: tuple[tuple[int, float], ...] = ()
    voice: str | None = None
    language: str | None = None
    planner: str | None = None  # a speech planner's name (None: the first installed)
    rate: float | None = None  # words a minute; None: the voice's
    pitch: float = 1.0
    volume: float = 1.0
    lipsync: str = "visemes"  # "jaw": how far the visemes open it only; "off"
    articulation: float = 1.0
    interrupt: bool = False  # may cut an earlier speech of its character short
    feedback_id: str | None = None
    recording: Recording | None = None  # AUDIO, PHONEMES: said by files, not a voice
    location: Location | None = _located()


Item = TimeReset | Nucleus | Sequence | FeedbackMessage | Speech


@attrs.frozen
class Script:
    items: tuple[Item, ...] = ()
    source: str = attrs.field(default="<script>", eq=False)
    #: Warnings found while reading it (a script with errors yields no Script at all).
    warnings: tuple[Diagnostic, ...] = attrs.field(default=(), eq=False, repr=False)
    #: What the source held by the front-end's own types (BML: blocks, behaviours), for ``embr check``.
    counts: tuple[tuple[str, int], ...] = attrs.field(default=(), eq=False, repr=False)

    @property
    def sequences(self) -> list[Sequence]:
        return [i for i in self.items if isinstance(i, Sequence)]

    def constraints(self):
        """Every constraint, with its sequence and key pose."""
        for sequence in self.sequences:
            for element in sequence.elements:
                if isinstance(element, KeyPose):
                    for constraint in element.constraints:
                        yield sequence, element, constraint


#: The EMBRScript keyword of each constraint kind (what actuator types declare they realise).
KINDS: dict[type, str] = {
    PositionConstraint: "POSITION_CONSTRAINT",
    OrientationConstraint: "ORIENTATION_CONSTRAINT",
    SwivelConstraint: "SWIVEL_CONSTRAINT",
    LookAtConstraint: "LOOK_AT_CONSTRAINT",
    PoseTarget: "POSE_TARGET",
    MorphTarget: "MORPH_TARGET",
    ShaderTarget: "SHADER",
    AutonomousTarget: "AUTONOMOUS_BEHAVIOR",
    RootConstraint: "ROOT_CONSTRAINT",
    Lipsync: "LIPSYNC",
    Animation: "ANIMATION",
}


def kind_of(element) -> str:
    """The constraint kind of a constraint (or ``ANIMATION`` for an animation element)."""
    return KINDS[type(element)]
