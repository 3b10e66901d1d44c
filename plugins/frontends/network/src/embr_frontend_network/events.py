"""The engine's feedback events as the network sends them: JSON objects for WebSocket clients
(and TCP clients with ``--tcp-replies``), and the original's UDP datagram for key poses.

A key pose's datagram is the original EMBR's payload — ``"\\n\\n" + FEEDBACK_ID + "\\ntime: " +
ms + "\\nerror value: " + residual`` — with the key's scheduled time (its TIME_POINT plus its HOLD,
in milliseconds since the last TIME_RESET) and its IK residual (0 without IK); unlike the
original's, it is sent for every constraint kind, once, when the key is actually reached.
"""

from __future__ import annotations

from typing import Any

from embr_kernel.engine.feedback import Event

#: Engine event kind → the protocol's event type.
TYPES = {
    "sequence-start": "sequence_start",
    "sequence-end": "sequence_end",
    "key": "keypose_reached",
    "mark": "mark",
    "message": "message",
    "cancelled": "sequence_end",
    "interrupted": "sequence_end",
    "rejected": "rejected",
    "warning": "warning",
    "sound": "sound",
}
REASONS = {"cancelled": "time_reset", "interrupted": "cancelled"}


def as_json(event: Event) -> dict[str, Any]:
    """``event`` as a protocol event (without its per-connection ``seq``)."""
    data: dict[str, Any] = {
        "type": TYPES.get(event.kind, event.kind),
        "ref": event.sequence,
        "character": event.character,
        "scheduled_ms": round(event.scheduled * 1000, 3),
        "actual_ms": round(event.actual * 1000, 3),
    }
    if event.kind in REASONS:
        data["reason"] = REASONS[event.kind]
    elif event.kind == "sequence-end":
        data["reason"] = "ended"
    if event.feedback_ids:
        data["feedback_id"] = event.feedback_ids[0]
        data["feedback_ids"] = list(event.feedback_ids)
    if event.kind == "key":
        data["key"] = event.key
        data["error"] = round(event.error, 6) if event.error is not None else 0.0
    if event.message:
        data["message"] = event.message
    if event.location:
        data["location"] = event.location
    return data


def datagrams(event: Event, offset: float) -> list[bytes]:
    """The original's UDP payload for each ``FEEDBACK_ID`` of a reached key pose (``offset``: the
    engine time of the last TIME_RESET); nothing for other events."""
    if event.kind != "key":
        return []
    at = round((event.scheduled + event.hold - offset) * 1000.0)
    residual = event.error if event.error is not None else 0.0
    return [f"\n\n{fid}\ntime: {at}\nerror value: {residual:g}".encode() for fid in event.feedback_ids]
