"""The BML block as read: frozen attrs objects, every one located in its file.

A :class:`Block` holds :class:`Behaviour` objects (core ones by their BML 1.0 name, others by
``{namespace}name``), :class:`Constraint` objects (``<constraint>``: synchronize, before, after)
and the ids inside ``<required>``. Sync references stay as written (:class:`Ref`, parsed by
:mod:`.refs`); timing is the solver's business.
"""

from __future__ import annotations

from collections.abc import Mapping

import attrs

from embr_kernel.core import description as d

BML = "http://www.bml-initiative.org/bml/bml-1.0"
CORE_EXTENSIONS = "http://www.bml-initiative.org/bml/coreextensions-1.0"
BMLA = "http://www.asap-project.org/bmla"
BMLT = "http://hmi.ewi.utwente.nl/bmlt"
PROJECT = "urn:embr-python:bml:1"
KNOWN_NAMESPACES = (BML, CORE_EXTENSIONS, BMLA, BMLT, PROJECT)

#: Largest BML document read (any encoding, an older one's too), in bytes.
MAX_BYTES = 8 * 1024 * 1024
#: Deepest element nesting in a BML document (BML needs a handful of levels).
MAX_DEPTH = 32

#: The standard's sync points of each core behaviour, in their required order.
GESTURE_SYNCS = ("start", "ready", "strokeStart", "stroke", "strokeEnd", "relax", "end")
READY_SYNCS = ("start", "ready", "relax", "end")
FACE_SYNCS = ("start", "attackPeak", "relax", "end")
SPAN_SYNCS = ("start", "end")
SYNCS = {
    "gesture": GESTURE_SYNCS,
    "pointing": GESTURE_SYNCS,
    "head": GESTURE_SYNCS,
    "headDirectionShift": GESTURE_SYNCS,
    "gaze": READY_SYNCS,
    "gazeShift": SPAN_SYNCS,
    "faceLexeme": FACE_SYNCS,
    "faceFacs": FACE_SYNCS,
    "faceShift": SPAN_SYNCS,
    "posture": READY_SYNCS,
    "postureShift": SPAN_SYNCS,
    "locomotion": READY_SYNCS,
    "speech": SPAN_SYNCS,
    "wait": SPAN_SYNCS,
}


@attrs.frozen
class Ref:
    """A sync reference as written: a time in seconds from the block's start, or
    ``[block:]behaviour:sync[:n]`` plus an offset in seconds."""

    behaviour: str | None  # None: an absolute time
    sync: str | None
    offset: float = 0.0
    block: str | None = None
    occurrence: int = 1  # stroke:2 is the second stroke
    text: str = ""
    location: d.Location | None = attrs.field(default=None, eq=False)

    @property
    def absolute(self) -> bool:
        return self.behaviour is None

    def __str__(self) -> str:
        return self.text


@attrs.frozen
class SpeechSync:
    """A ``<sync id>`` inside a speech's text, at character ``offset`` of the plain text."""

    id: str
    offset: int
    location: d.Location | None = attrs.field(default=None, eq=False)


@attrs.frozen
class Behaviour:
    kind: str  # "gesture", "head", …, or "{namespace}name" for a behaviour of another namespace
    id: str
    attributes: Mapping[str, str] = attrs.field(factory=dict)  # the element's own, not sync refs
    refs: Mapping[str, Ref] = attrs.field(factory=dict)  # sync → its reference, from attributes
    text: str = ""  # speech: the plain text
    speech_syncs: tuple[SpeechSync, ...] = ()
    #: (tag, attributes) of child elements (posture parts, stance, description)
    children: tuple[tuple[str, Mapping[str, str]], ...] = ()
    required: bool = False
    location: d.Location | None = attrs.field(default=None, eq=False)
    own_syncs: tuple[str, ...] = ()  # an extension element's, as its handler declares them

    @property
    def syncs(self) -> tuple[str, ...]:
        """The behaviour's sync points in order (a speech's own sync ids between start and end)."""
        base = self.own_syncs or SYNCS.get(self.kind, SPAN_SYNCS)
        if self.kind == "speech":
            return ("start", *(s.id for s in self.speech_syncs), "end")
        return base


@attrs.frozen
class Constraint:
    kind: str  # "synchronize", "before", "after"
    ref: Ref | None  # before/after: the reference; synchronize: an optional one
    syncs: tuple[Ref, ...]
    required: bool = False
    id: str | None = None
    location: d.Location | None = attrs.field(default=None, eq=False)


@attrs.frozen
class Block:
    id: str
    character: str | None = None
    composition: str = "MERGE"
    behaviours: tuple[Behaviour, ...] = ()
    constraints: tuple[Constraint, ...] = ()
    source: str = attrs.field(default="<bml>", eq=False)
    location: d.Location | None = attrs.field(default=None, eq=False)
    extensions: Mapping[str, str] = attrs.field(factory=dict)  # bmla:/custom attributes of <bml>

    def behaviour(self, id_: str) -> Behaviour | None:
        return next((b for b in self.behaviours if b.id == id_), None)
