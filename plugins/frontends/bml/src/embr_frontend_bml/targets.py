"""The scene's gaze and pointing targets, by name, in the looking character's agent space.

Names, later ones winning: the built-ins (``camera`` straight ahead at eye height, ``user``,
``ahead``); each instance's name (its head, where it is now); ``[frontends.bml] targets`` in
embr.toml (``lamp = [0.5, -1.0, 1.2]``: world metres); :meth:`SceneTargets.set` (the API's
``set_target``). ``instance:joint`` names any joint of any instance (``Alfonse:rhand``), where it
is when the block is compiled. A target is a point: a block's look-at and pointing keys are
fixed when it is compiled, except a ``bmlt:dynamic`` gaze's: a BMLRealizer follows its target.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from embr_kernel.core.placement import Placement

from .points import Point, point

#: Built-in targets (agent space, metres): ``camera`` is straight ahead at eye height.
BUILT_IN = {"camera": (0.0, -2.5, 0.7), "user": (0.0, -1.5, 0.7), "ahead": (0.0, -2.0, 0.73)}


class SceneTargets:
    def __init__(self, engine, extra=None):
        self.engine = engine
        configured = {}
        try:
            configured = engine.kernel.options("frontend", "bml").get("targets", {}) or {}
        except LookupError:
            pass
        self.world = {name: _point(name, value) for name, value in {**configured, **(extra or {})}.items()}

    def set(self, name: str, position) -> None:
        """A named target at ``position`` (world metres)."""
        self.world[str(name)] = _point(name, position)

    def table(self, looker: str) -> Mapping[str, Point]:
        """Every target by name, in the agent space of instance ``looker``; ``instance:joint``
        (a joint's EMBR name or the rig's) is looked up when asked for."""
        engine = self.engine
        to_agent = np.linalg.inv(_placement(engine, looker).matrix())
        named: dict[str, Point | str] = dict(BUILT_IN)  # a point, or the "instance:joint" it is at
        for name in engine.instances:
            if name != looker:
                named[name] = f"{name}:head"
        for name, world in self.world.items():
            named[name] = point(float(x) for x in (to_agent @ np.append(world, 1.0))[:3])
        return _Table(engine, to_agent, named)


class _Table(Mapping[str, Point]):
    """Named targets, and ``instance:joint`` where that joint is now (agent space of the looker)."""

    def __init__(self, engine, to_agent: np.ndarray, named: Mapping[str, Point | str]):
        self.engine, self.to_agent, self.named = engine, to_agent, named

    def __getitem__(self, name: str) -> Point:
        value = self.named.get(name, name)
        if not isinstance(value, str):
            return value
        instance_name, _, joint = value.partition(":")
        instance = self.engine.instances.get(instance_name)
        if instance is None or not joint:
            raise KeyError(name)
        try:
            index = instance.character.joint(joint)
        except LookupError:
            raise KeyError(name) from None
        pose = instance.pose
        world = instance.character.skeleton.world(pose.rotation, pose.translation)[0][index]
        there = self.to_agent @ _placement(self.engine, instance_name).matrix() @ np.append(world, 1.0)
        return point(float(x) for x in there[:3])

    def __contains__(self, name) -> bool:
        try:
            self[name]
        except KeyError:
            return False
        return True

    def __iter__(self):
        return iter(list(self.named) + [f"{name}:<joint>" for name in self.engine.instances])

    def __len__(self) -> int:
        return len(self.named) + len(self.engine.instances)


def _placement(engine, name: str) -> Placement:
    return engine.instances[name].spec.placement or Placement()


def _point(name, value) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        array = np.zeros(0)
    if array.shape != (3,) or not np.isfinite(array).all():
        from embr_kernel.core.errors import ConfigError

        raise ConfigError(f"target '{name}': expected [x, y, z] in metres, got {value!r}")
    return array
