"""The feedback still to come: events due at engine times, delivered when a frame reaches them."""

from __future__ import annotations

import heapq
import itertools
from collections.abc import Iterable, Iterator

from embr_kernel.engine.feedback import Event

#: Marker handles count up from here: below every sequence number and the start-up warnings' -1.
MARK_HANDLES = -(1 << 40)


class PendingEvents:
    """A heap of (scheduled time, handle, arrival, event): in time order, then by handle (a sequence's
    number; markers and warnings below 0, so they come first at one time), then as they came."""

    def __init__(self) -> None:
        self._heap: list[tuple[float, int, int, Event]] = []
        self._arrival = itertools.count()

    def push(self, at: float, handle: int, event: Event) -> None:
        heapq.heappush(self._heap, (at, handle, next(self._arrival), event))

    def push_sequence(self, planned, number: int) -> None:
        """A planned sequence's start, key poses and end, under its number."""
        instance, start, end, where = planned.instance, planned.start, planned.end, planned.location
        self.push(start, number, Event("sequence-start", start, start, instance, number, location=where))
        for index, key in enumerate(planned.keys):
            self.push(
                key.time,
                number,
                Event(
                    "key",
                    key.time,
                    key.time,
                    instance,
                    number,
                    index,
                    key.feedback_ids,
                    location=key.location,
                    hold=key.hold,
                ),
            )
        self.push(end, number, Event("sequence-end", end, end, instance, number, location=where))

    def drop(self, handles: Iterable[int]) -> None:
        """Remove what these sequences or markers still had to come."""
        handles = set(handles)
        if handles:
            self._heap = [p for p in self._heap if p[1] not in handles]
            heapq.heapify(self._heap)

    def due(self, t: float) -> Iterator[Event]:
        """Take out, in order, every event due at or before ``t``."""
        while self._heap and self._heap[0][0] <= t + 1e-9:
            yield heapq.heappop(self._heap)[3]

    def of(self, handles: set[int]) -> list[tuple[int, Event]]:
        """(handle, event) of what these handles still have to come."""
        return [(h, e) for _, h, _, e in self._heap if h in handles]

    def events(self) -> list[Event]:
        """Everything to come, in delivery order."""
        return [entry[3] for entry in sorted(self._heap)]

    def __iter__(self) -> Iterator[Event]:
        """Everything to come, in no particular order."""
        return (entry[3] for entry in self._heap)

    def __len__(self) -> int:
        return len(self._heap)
