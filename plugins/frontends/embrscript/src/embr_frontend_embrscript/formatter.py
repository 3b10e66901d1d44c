"""Motion description → canonical EMBRScript: ``parse(format(d)) == d``.

Canonical means: two spaces of indentation per level, parameters in a fixed order, defaults left
out (a zero OFFSET, HOLD or FADE, INFLUENCE 1, the default NORMAL), numbers in their shortest exact
form, one item per line.
"""

from __future__ import annotations

from embr_kernel.core import description as d

_AXIS_NAMES = {v: k for k, v in d.AXES.items()}


def number(value: float) -> str:
    if value == int(value) and abs(value) < 1e15:
        return str(int(value))
    text = repr(float(value))
    return text.replace("e-0", "e-").replace("e+0", "e+")


def vector(v) -> str:
    return ";".join(number(x) for x in v)


def _time(t: d.TimePoint) -> str:
    return _from_mark(t.mark, t.value) if t.mark else ("+" if t.relative else "") + number(t.value)


def _start(s: d.Start) -> str:
    if s.kind == "mark" and s.mark:
        return _from_mark(s.mark, s.value)
    return {"asap": "asap", "relative": "+" + number(s.value), "absolute": number(s.value)}[s.kind]


def _from_mark(mark: tuple[str, str], ms: float) -> str:
    """``ID:MARK``, ``ID:MARK+N`` or ``ID:MARK-N``: a time from a speech's mark."""
    return f"{mark[0]}:{mark[1]}" + ("" if not ms else ("+" if ms > 0 else "-") + number(abs(ms)))


def _speech(s: d.Speech, lines) -> None:
    lines += ["BEGIN SPEECH", f"  SPEECH_ID:{s.id}", f"  CHARACTER:{s.character}"]
    if s.start != d.Start("asap"):
        lines.append(f"  START:{_start(s.start)}")
    for key, value, default in (
        ("VOICE", s.voice, None),
        ("LANGUAGE", s.language, None),
        ("PLANNER", s.planner, None),
        ("RATE", s.rate, None),
        ("PITCH", s.pitch, 1.0),
        ("VOLUME", s.volume, 1.0),
        ("LIPSYNC", s.lipsync, "visemes"),
        ("ARTICULATION", s.articulation, 1.0),
        ("INTERRUPT", "true" if s.interrupt else None, None),
        ("FEEDBACK_ID", s.feedback_id, None),
        ("AUDIO", s.recording and s.recording.audio, None),
        ("PHONEMES", s.recording and s.recording.phonemes, None),
        ("PHONE_SET", s.recording and s.recording.phone_set, None),
    ):
        if value != default:
            lines.append(f"  {key}:{number(value) if isinstance(value, float) else value}")
    inserts = sorted(
        [(at, f'<mark name="{name}"/>') for name, at in s.marks]
        + [(at, f'<break time="{number(round(seconds * 1000, 6))}ms"/>') for at, seconds in s.breaks],
        key=lambda x: x[0],
    )
    text, last = [], 0
    for at, tag in inserts:
        text += [s.text[last:at], tag]
        last = at
    text.append(s.text[last:])
    said = "".join(text).replace("#", chr(92) + "#")
    lines += [f"  TEXT:{said}", "END"] if said else ["END"]


def _feedback(c, lines, pad):
    if c.time_warp is not None:
        lines.append(f"{pad}TIME_WARP:{c.time_warp.profile};{number(c.time_warp.value)}")
    if c.feedback_id is not None:
        lines.append(f"{pad}FEEDBACK_ID:{c.feedback_id}")


def _constraint(c, lines, pad):
    inner = pad + "  "
    if isinstance(c, d.PositionConstraint):
        lines += [
            f"{pad}BEGIN POSITION_CONSTRAINT",
            f"{inner}BODY_GROUP:{c.body_group}",
            f"{inner}JOINT:{c.joint}",
            f"{inner}TARGET:{vector(c.target)}",
        ]
        if any(c.offset):
            lines.append(f"{inner}OFFSET:{vector(c.offset)}")
    elif isinstance(c, d.OrientationConstraint):
        lines += [
            f"{pad}BEGIN ORIENTATION_CONSTRAINT",
            f"{inner}BODY_GROUP:{c.body_group}",
            f"{inner}JOINT:{c.joint}",
            f"{inner}DIRECTION:{vector(c.direction)}",
        ]
        if c.normal != d.DEFAULT_NORMAL:
            lines.append(f"{inner}NORMAL:{_AXIS_NAMES.get(c.normal, vector(c.normal))}")
    elif isinstance(c, d.SwivelConstraint):
        lines += [
            f"{pad}BEGIN SWIVEL_CONSTRAINT",
            f"{inner}BODY_GROUP:{c.body_group}",
            f"{inner}SWIVEL_ANGLE:{number(c.angle)}",
        ]
    elif isinstance(c, d.LookAtConstraint):
        lines += [
            f"{pad}BEGIN LOOK_AT_CONSTRAINT",
            f"{inner}BODY_GROUP:{c.body_group}",
            f"{inner}TARGET:{vector(c.target)}",
        ]
    elif isinstance(c, d.PoseTarget):
        lines += [f"{pad}BEGIN POSE_TARGET", f"{inner}BODY_GROUP:{c.body_group}", f"{inner}POSE_KEY:{c.pose}"]
        if c.influence != 1.0:
            lines.append(f"{inner}INFLUENCE:{number(c.influence)}")
    elif isinstance(c, d.RootConstraint):
        lines += [f"{pad}BEGIN ROOT_CONSTRAINT", f"{inner}TARGET:{vector(c.target)}"]
        lines += [f"{inner}{key}:{number(v)}" for key, v in (("HEADING", c.heading), ("LEAN", c.lean)) if v]
        if c.gait:
            lines.append(f"{inner}GAIT:{c.gait}")
    else:
        element, key, value_key, name = {
            d.MorphTarget: ("MORPH_TARGET", "MORPH_KEY", "MORPH_VALUE", "morph"),
            d.ShaderTarget: ("SHADER", "SHADER_KEY", "SHADER_VALUE", "parameter"),
            d.AutonomousTarget: ("AUTONOMOUS_BEHAVIOR", "BEHAVIOR_KEY", "BEHAVIOR_VALUE", "parameter"),
        }[type(c)]
        lines += [f"{pad}BEGIN {element}", f"{inner}{key}:{getattr(c, name)}", f"{inner}{value_key}:{number(c.value)}"]
    _feedback(c, lines, inner)
    lines.append(f"{pad}END")


def _sequence(s: d.Sequence, lines):
    lines += ["BEGIN K_POSE_SEQUENCE", f"  CHARACTER:{s.character}", f"  START:{_start(s.start)}"]
    if s.fade_in:
        lines.append(f"  FADE_IN:{number(s.fade_in)}")
    if s.fade_out:
        lines.append(f"  FADE_OUT:{number(s.fade_out)}")
    if s.time_warp is not None:
        lines.append(f"  TIME_WARP:{s.time_warp.profile};{number(s.time_warp.value)}")
    if s.interpolation is not None:
        lines.append(f"  INTERPOLATION:{s.interpolation}")
    for element in s.elements:
        if isinstance(element, d.KeyPose):
            lines += ["  BEGIN K_POSE", f"    TIME_POINT:{_time(element.time_point)}"]
            if element.hold:
                lines.append(f"    HOLD:{number(element.hold)}")
            if element.nucleus is not None:
                lines.append(f"    NUCLEUS:{element.nucleus}")
            for constraint in element.constraints:
                _constraint(constraint, lines, "    ")
        else:
            lines += ["  BEGIN ANIMATION", f"    TIME_POINT:{_time(element.time_point)}"]
            if element.hold:
                lines.append(f"    HOLD:{number(element.hold)}")
            lines += [f"    ANIMATION_CLIP:{element.clip}", f"    BODY_GROUP:{element.body_group}"]
        lines.append("  END")
    lines.append("END")


def format_script(script: d.Script) -> str:
    lines: list[str] = []
    for item in script.items:
        if isinstance(item, d.TimeReset):
            lines.append("TIME_RESET")
        elif isinstance(item, d.FeedbackMessage):
            lines.append(f"FEEDBACK_MESSAGE:{item.text}")
        elif isinstance(item, d.Nucleus):
            lines += ["BEGIN NUCLEUS", f"  NUCLEUS_ID:{item.id}"]
            for key, value in (
                ("SPATIAL_EXT", item.spatial),
                ("TEMPORAL_EXT", item.temporal),
                ("POWER", item.power),
                ("FLUIDITY", item.fluidity),
            ):
                if value:
                    lines.append(f"  {key}:{number(value)}")
            lines.append("END")
        elif isinstance(item, d.Speech):
            _speech(item, lines)
        else:
            _sequence(item, lines)
    return "\n".join(lines) + ("\n" if lines else "")
