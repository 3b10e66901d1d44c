"""Where a character instance stands in the world (its agent space placed in the scene)."""

from __future__ import annotations

import attrs
import numpy as np


@attrs.frozen
class Placement:
    """Where a character instance stands in the world: agent space turned by
    ``heading`` degrees about +Z (0: facing −Y), then moved to ``position``."""

    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    heading: float = 0.0

    def matrix(self) -> np.ndarray:
        """The 4×4 agent-space → world transform."""
        angle = np.radians(self.heading)
        c, s = np.cos(angle), np.sin(angle)
        m = np.eye(4)
        m[:2, :2] = [[c, -s], [s, c]]
        m[:3, 3] = self.position
        return m
