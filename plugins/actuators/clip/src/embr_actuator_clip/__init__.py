"""The clip actuator: ``ANIMATION`` plays a stored, BVH or compound clip on a body group,
time-scaled so that it ends at its ``TIME_POINT`` (as the original), and holds its last frame.

A clip may move joints (local rotations, and root translations when it has them) and morph
weights (the paper's breathing is a morph clip); one actuator is made per channel it drives, only
for the group's joints the clip has.
"""

from __future__ import annotations

import numpy as np

import embr_kernel as embr
from embr_kernel import Channel, Pose
from embr_kernel.contracts.actuator import ActuatorRequest
from embr_kernel.core.errors import EmbrError


class ClipChannel:
    """One channel of a clip, sampled at u × its duration."""

    kinematic = False
    depth = 0

    def __init__(self, clip, channel: Channel, indices: np.ndarray, columns: np.ndarray, warp=None):
        self.clip, self.channel, self.indices, self.columns, self.warp = clip, channel, indices, columns, warp

    def begin(self, pose: Pose) -> None:
        pass  # a clip's values are its own, not relative to the pose it starts from

    def sample(self, u: float, pose: Pose) -> np.ndarray:
        if self.warp is not None:
            u = float(self.warp(u))
        rotation, translation, morph = self.clip.sample(u * self.clip.duration)
        if self.channel is Channel.ROTATION:
            return rotation[self.columns]
        if self.channel is Channel.TRANSLATION:
            return translation[self.columns]
        return morph[self.columns]


def create(request: ActuatorRequest) -> list[ClipChannel]:
    character = request.character
    clip = character.clip(request.details["clip"])
    group = set(character.group(request.body_group).joints) if request.body_group else None
    names = character.skeleton.joint_names
    warp = request.keys[-1].warp
    pairs = [
        (names.index(n), i)
        for i, n in enumerate(clip.joint_names)
        if n in names and (group is None or names.index(n) in group)
    ]
    made = []
    if pairs:
        joints, columns = (np.array(v) for v in zip(*pairs, strict=True))
        made.append(ClipChannel(clip, Channel.ROTATION, joints, columns, warp))
        if clip.translation is not None:
            made.append(ClipChannel(clip, Channel.TRANSLATION, joints, columns, warp))
    morphs = [
        (character.layout.morph_names.index(n), i)
        for i, n in enumerate(clip.morph_names)
        if n in character.layout.morph_names
    ]
    if morphs:
        indices, columns = (np.array(v) for v in zip(*morphs, strict=True))
        made.append(ClipChannel(clip, Channel.MORPH, indices, columns, warp))
    if not made:
        raise EmbrError(
            f"clip '{clip.name}' moves nothing of body group '{request.body_group}' "
            f"(its joints: {', '.join(clip.joint_names[:6]) or 'none'}…)"
        )
    return made


CLIP = embr.ActuatorType(
    name="clip",
    channel=Channel.ROTATION,
    constraint_kinds=("ANIMATION",),
    create=create,
    description="plays a clip on a body group, time-scaled to its TIME_POINT",
)


@embr.hookimpl
def register_actuators(register):
    register(CLIP)
