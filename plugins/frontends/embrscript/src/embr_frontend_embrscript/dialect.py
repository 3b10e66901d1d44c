"""``embr check --dialect original``: what of a script the original engine (the C++ EMBR) would not
read, or would read otherwise — this front-end's extensions, found on the parsed script.

Extensions: ``SPEECH``; times from a speech's marks (``START:greet:wave-300``); ``INTERPOLATION``;
``ROOT_CONSTRAINT``. Read otherwise: a ``TIME_WARP`` inside a constraint (the original logs an
error and ignores it: only a sequence's is read, and never applied); ``FEEDBACK_ID`` on a constraint
other than ``POSITION_CONSTRAINT`` (the original sends feedback for those only).
"""

from __future__ import annotations

from embr_kernel.core import description as d

DIALECTS = ("original",)


def original(script: d.Script) -> list[d.Diagnostic]:
    """A warning for each use of what the original engine lacks, at its place in the script."""
    found: list[d.Diagnostic] = []

    def note(location: d.Location | None, message: str) -> None:
        found.append(d.Diagnostic("warning", location or d.Location(script.source, 0), f"original dialect: {message}"))

    for item in script.items:
        if isinstance(item, d.Speech):
            note(item.location, "SPEECH is an extension (the original spoke through BML and MARY TTS only)")
        if not isinstance(item, d.Sequence):
            continue
        if item.start.kind == "mark":
            note(item.location, f"START:{':'.join(item.start.mark or ())}… (a speech's mark) is an extension")
        if item.interpolation is not None:
            note(item.location, f"INTERPOLATION:{item.interpolation} is an extension (the original chose by itself)")
        for element in item.elements:
            point = element.time_point
            if point.mark:
                note(element.location, f"TIME_POINT:{':'.join(point.mark)}… (a speech's mark) is an extension")
            for c in getattr(element, "constraints", ()):
                kind = d.kind_of(c)
                if isinstance(c, d.RootConstraint):
                    note(c.location, "ROOT_CONSTRAINT is an extension (the original's characters did not move)")
                if getattr(c, "time_warp", None) is not None:
                    note(c.location, f"TIME_WARP inside {kind} is ignored by the original (only a sequence's is read)")
                if getattr(c, "feedback_id", None) and not isinstance(c, d.PositionConstraint):
                    note(c.location, f"FEEDBACK_ID on {kind}: the original sends feedback for POSITION_CONSTRAINT only")
    return found
