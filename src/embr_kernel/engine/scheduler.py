"""The scheduler of one character instance: which segments run at a time, and the pose they make.

Each frame at time t:

1. segments whose start has come are begun on the pose shown last (so motion starts from
   wherever the body is); segments past their end leave their final values in the **held pose**
   (as the original's poses persisted) unless they faded out, which returns them to what is
   underneath;
2. the autonomous behaviours and the non-kinematic segments contribute; each channel's blend
   policy folds them onto the held pose;
3. kinematic segments (IK) are sampled on that pose, spine before arms (``depth``), each on the
   pose the previous ones made, so a hand target holds against what the rest of the body does;
4. everything is blended once more in priority order: kinematic segments over the others on
   their joints, ``asap`` sequences over both.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import attrs

from ..behaviour import Behaviour
from ..blending import BlendPolicy, Contribution, blend_pose
from ..pose import Channel, Pose
from ..segment import Segment


@attrs.define(eq=False)
class Running:
    segment: Segment
    sequence: int
    order: int
    begun: bool = False

    @property
    def kinematic(self) -> bool:
        return any(getattr(a, "kinematic", False) for a in self.segment.actuators)

    @property
    def depth(self) -> int:
        return min((getattr(a, "depth", 0) for a in self.segment.actuators), default=0)


class Scheduler:
    def __init__(self, rest: Pose, behaviours: Sequence[Behaviour], policies: Mapping[Channel, BlendPolicy]):
        self.held = rest.copy()  # the underlying pose: rest plus what ended segments left
        self.shown = rest.copy()  # the last frame's pose
        self.behaviours = list(behaviours)
        self.policies = policies
        self.segments: list[Running] = []

    def add(self, segment: Segment, sequence: int, order: int) -> None:
        self.segments.append(Running(segment, sequence, order))

    def busy_until(self) -> float:
        return max((r.segment.end for r in self.segments), default=0.0)

    def cancel(self, t: float) -> list[int]:
        """Remove every segment (a TIME_RESET), leaving the body where it is now; returns the
        sequences that had not ended."""
        self.held = self.shown.copy()
        cancelled = sorted({r.sequence for r in self.segments})
        self.segments.clear()
        return cancelled

    def frame(self, t: float) -> Pose:
        for running in self.segments:
            if not running.begun and running.segment.start <= t:
                running.segment.begin(self.shown)
                running.begun = True
        ended = [r for r in self.segments if r.begun and t > r.segment.end]
        if ended:
            self._settle(ended)
            self.segments = [r for r in self.segments if r not in ended]
        active = [r for r in self.segments if r.begun]
        contributions: list[Contribution] = []
        kinematic = []
        for running in active:
            if running.kinematic:
                kinematic.append(running)
            else:
                contributions += running.segment.contributions(t, self.shown, running.order)
        parameters = self._parameters([c for c in contributions if c.channel is Channel.AUTONOMOUS])
        for behaviour in self.behaviours:
            contributions += behaviour.update(t, parameters)
        pose = blend_pose(self.held, contributions, self.policies)
        if kinematic:
            solved: list[Contribution] = []
            for running in sorted(kinematic, key=lambda r: (r.depth, r.order)):
                made = running.segment.contributions(t, pose, running.order)
                solved += made
                pose = blend_pose(pose, made, self.policies)
            pose = blend_pose(self.held, contributions + solved, self.policies)
        self.shown = pose
        return pose

    def _parameters(self, ramps: list[Contribution]) -> dict[str, float]:
        """Autonomous parameter values this frame: the held ones under the running ramps."""
        values = self.held.autonomous
        if ramps:
            values = self.policies[Channel.AUTONOMOUS].blend(values, ramps, Channel.AUTONOMOUS)
        return dict(zip(self.held.layout.autonomous_names, values.tolist()))

    def _settle(self, ended: list[Running]) -> None:
        """What ended segments leave behind: their final values, unless they faded out."""
        final: list[Contribution] = []
        for running in sorted(ended, key=lambda r: (r.kinematic, r.depth, r.order)):
            segment = running.segment
            if segment.fade_out > 0.0:
                continue
            for c in segment.contributions(segment.end, self.shown, running.order):
                final.append(attrs.evolve(c, weight=1.0))
        if final:
            self.held = blend_pose(self.held, final, self.policies)
