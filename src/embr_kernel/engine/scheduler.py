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
import numpy as np

from ..behaviour import Behaviour
from ..blending import BlendPolicy, Contribution, blend_pose, mix
from ..pose import Channel, Pose
from ..segment import Segment


@attrs.define(eq=False)
class Running:
    segment: Segment
    sequence: int
    order: int
    begun: bool = False
    superseded_at: float | None = None  # a later segment of its sequence covers it fully from then on
    kinematic: bool = attrs.field(init=False)
    depth: int = attrs.field(init=False)

    def __attrs_post_init__(self) -> None:
        actuators = self.segment.actuators
        self.kinematic = any(getattr(a, "kinematic", False) for a in actuators)
        self.depth = min((getattr(a, "depth", 0) for a in actuators), default=0)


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

    def cancel(self) -> list[int]:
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
                self._supersede(running)
        if any(r.superseded_at is not None and t >= r.superseded_at for r in self.segments):
            self.segments = [r for r in self.segments if r.superseded_at is None or t < r.superseded_at]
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
            working = pose.copy()  # what each solve sees: the body as the solves before it left it
            for running in sorted(kinematic, key=lambda r: (r.depth, r.order)):
                made = running.segment.contributions(t, working, running.order)
                solved += made
                for c in made:
                    working[c.channel][c.indices] = mix(working[c.channel][c.indices], c.values, c.weight,
                                                         c.channel)
            pose = blend_pose(self.held, contributions + solved, self.policies)
        self.shown = pose
        return pose

    def _supersede(self, new: Running) -> None:
        """Earlier segments of the same sequence whose every entry ``new`` drives (a later key
        pose's ramp of the same morphs) stop once ``new`` is fully in: they would only be hidden."""
        covered = {(a.channel, int(i)) for a in new.segment.actuators for i in np.asarray(a.indices)}
        for old in self.segments:
            if old is new or not old.begun or old.sequence != new.sequence or \
                    old.segment.priority != new.segment.priority or old.superseded_at is not None:
                continue
            if all((a.channel, int(i)) in covered for a in old.segment.actuators for i in np.asarray(a.indices)):
                old.superseded_at = new.segment.start + new.segment.fade_in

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
