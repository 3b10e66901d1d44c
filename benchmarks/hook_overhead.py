"""What the plugin seams cost, against a frame's budget.

The kernel calls hooks only when it starts (registration); per frame the
engine calls registered objects directly. This prints, in microseconds:

- a pluggy hook call through the kernel's own hook specs, with 1, 5 and 20
  implementations (what a per-frame hook would cost, if there were one);
- a direct call of a registered behaviour's ``update`` (what the engine does);
- a registry lookup by name;
- building a whole ``Kernel`` (loading every installed plugin),

with the ratio of each to a 60 Hz frame (16,667 µs) and to one character-frame
of three.js's AnimationMixer on 163 joints, 2 layers (45.9 µs, from
``../shared/reference/perf-anchors.md``).

Run: ``python benchmarks/hook_overhead.py``
"""

from __future__ import annotations

import itertools
import statistics
import time
import timeit

import numpy as np
import pluggy

from embr_kernel import Config, Kernel, Pose, PoseLayout
from embr_kernel.contracts.behaviour import BehaviourFrame
from embr_kernel.plugin_system import hookspecs
from embr_kernel.plugin_system.hookspecs import hookimpl

FRAME_US = 1e6 / 60
THREEJS_CHARACTER_FRAME_US = 45.9


def per_call_us(function, number: int, repeats: int = 7) -> float:
    return statistics.median(timeit.repeat(function, number=number, repeat=repeats)) / number * 1e6


def hook_call_us(implementations: int) -> float:
    manager = pluggy.PluginManager("embr")
    manager.add_hookspecs(hookspecs)
    for i in range(implementations):
        plugin = type(f"Plugin{i}", (), {"register_behaviours": staticmethod(hookimpl(lambda register: None))})
        manager.register(plugin(), name=f"plugin-{i}")
    hook = manager.hook.register_behaviours

    def noop(value):
        return None

    return per_call_us(lambda: hook(register=noop), 20_000)


class LayoutOnly:
    """A stand-in character: blinking needs only the pose layout."""

    def __init__(self, layout: PoseLayout):
        self.layout = layout


def main() -> None:
    rows = [(f"pluggy hook call, {n} implementation{'s' if n > 1 else ''}", hook_call_us(n)) for n in (1, 5, 20)]
    kernel = Kernel(Config.load(use_working_directory=False))
    if "blinking" in kernel.behaviours:
        blinking = kernel.behaviours.get("blinking")
        character = LayoutOnly(PoseLayout(["root"], morph_names=["ModBlinkLeft", "ModBlinkRight"]))
        running = blinking.create(character, np.random.default_rng(0), {})
        params = {p.name: p.default for p in blinking.parameters}
        pose = Pose.rest(character.layout)
        clock = itertools.count(0.0, 1 / 60)
        rows.append(
            (
                "direct call: blinking.update (per frame)",
                per_call_us(
                    lambda: running.update(BehaviourFrame(next(clock), 1 / 60, params, pose, pose, character)), 20_000
                ),
            )
        )
    rows.append(("registry lookup by name", per_call_us(lambda: kernel.blend_policies.get("priority"), 100_000)))
    starts = []
    for _ in range(5):
        begin = time.perf_counter()
        Kernel(Config.load(use_working_directory=False))
        starts.append((time.perf_counter() - begin) * 1e6)
    rows.append((f"Kernel start-up ({len(kernel.plugins.loaded)} plugins)", statistics.median(starts)))

    print(f"{'measurement':<48} {'µs':>10} {'/ 60 Hz frame':>14} {'/ three.js char-frame':>22}")
    for label, us in rows:
        print(f"{label:<48} {us:>10.2f} {us / FRAME_US:>13.4%} {us / THREEJS_CHARACTER_FRAME_US:>21.2f}×")
    print("hook calls per frame in the engine: 0 (hooks register once; frames call objects directly)")


if __name__ == "__main__":
    main()
