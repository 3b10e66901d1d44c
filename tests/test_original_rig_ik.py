"""The original's users' scripts on the original's rig (the macBuild configuration on frame 0 of
poseNeutral.bvh, as the original ran them): every position key whose target the arm can reach
within its limits is met at its time point; the corpus keys the limit model was built for; the rest
keys. Reachability is computed here, independently of the engine's solver: a limited iterative solve
from several starts within the limits, on the pose the body has at the key's time."""

from __future__ import annotations

import numpy as np
import pytest

from embr_kernel import Kernel
from embr_kernel.core import description as d
from embr_kernel.core import quaternion

pytest.importorskip("embr_kinematics", reason="embr-kinematics is not installed")
pytest.importorskip("embr_actuator_skeletal", reason="embr-actuator-skeletal is not installed")
pytest.importorskip("embr_frontend_embrscript", reason="embr-frontend-embrscript is not installed")

from embr_kinematics import ChainSolver, PositionTask

STEP = 0.2  # seconds between frames, besides the key times themselves (sampled exactly)
STARTS = 6  # starts of the independent reachability solve


@pytest.fixture(scope="module")
def corpus(shared):
    return shared / "corpus/embr"


@pytest.fixture(scope="module")
def performed(corpus):
    return perform(corpus)


def perform(corpus) -> dict[str, list]:
    """Every corpus script performed on the original Amber: per script, each position key's
    (location, constraint, the hand's error at the key's time point, the least error a limited
    solve finds there)."""
    from embr_kernel.engine import Engine
    from embr_kernel.engine.feedback import EventLog
    from embr_kernel.engine.scene import scene_from_config

    kernel = Kernel()
    specs = scene_from_config(
        kernel,
        str(corpus / "config/macBuild-characterConfiguration.xml"),
        str(corpus / "bvh/poseNeutral.bvh"),
        [str(corpus / "bvh")],
    )
    amber = [s for s in specs if s.name == "Amber"]
    loaded = {"Amber": amber[0].load(kernel)}  # read once, performed anew for each script
    rng = np.random.default_rng(1)
    results = {}
    for path in sorted((corpus / "scripts").rglob("*.embr")):
        engine = Engine(kernel, scene=amber, seed=1, characters=loaded)
        log = EventLog()
        engine.subscribe(log)
        script = engine.submit(path.read_text(encoding="utf-8", errors="replace"), str(path))
        # a key at the same time as the one before it on its group is left out (with a warning)
        left_out = {e.location for e in log.events if e.kind == "warning" and "left out" in e.message}
        character = engine.instance("Amber").character
        when = {e.location: e.scheduled for e in engine.scheduled() if e.kind == "key"}
        end = engine.busy_until()
        times = np.union1d(np.arange(0.0, end + STEP, STEP), np.round(list(when.values()), 9))
        poses = {}
        for t in times:
            pose = engine.advance(float(t))["Amber"]
            poses[round(float(t), 9)] = (pose.rotation.copy(), pose.translation.copy())
        keys = []
        for sequence in script.sequences:
            for element in sequence.elements:
                at = when.get(str(element.location)) if isinstance(element, d.KeyPose) else None
                if at is None or str(element.location) in left_out:
                    continue
                for c in element.constraints:
                    if isinstance(c, d.PositionConstraint) and c.body_group in character.chains:
                        rotation, translation = poses[round(at, 9)]
                        keys.append((str(element.location), c, rotation, translation))
        reach = _reachable(character, keys, rng)
        results[path.relative_to(corpus / "scripts").as_posix()] = [
            (location, c, _miss(character, c, rotation, translation), distance)
            for (location, c, rotation, translation), distance in zip(keys, reach, strict=True)
        ]
    return results


def _miss(character, c, rotation, translation) -> float:
    position, world = character.skeleton.world(rotation, translation)
    joint = character.joint(c.joint)
    frame = quaternion.to_matrix(quaternion.multiply(world[joint], character.embr_frame(joint)))
    return float(np.linalg.norm(position[joint] + frame @ np.asarray(c.offset, float) - np.asarray(c.target, float)))


def _reachable(character, keys, rng) -> list[float]:
    """Per key, the least error a limited iterative solve from several starts within the limits
    finds (all keys of a body group in one batch)."""
    least = [np.inf] * len(keys)
    for group in {c.body_group for _, c, _, _ in keys}:
        rows = [k for k, (_, c, _, _) in enumerate(keys) if c.body_group == group]
        solver = ChainSolver(character, group, iterations=200, tolerance=1e-4)
        m = solver.model
        picked = [keys[k] for k in rows for _ in range(STARTS)]
        tasks = {}
        for joint in {c.joint for _, c, _, _ in picked}:
            chosen = [i for i, (_, c, _, _) in enumerate(picked) if c.joint == joint]
            tasks[joint] = chosen
        for joint, chosen in tasks.items():
            part = [picked[i] for i in chosen]
            starts = rng.uniform(m.low, m.high, size=(len(part), *m.low.shape))
            task = PositionTask(
                character.joint(joint),
                np.array([c.target for _, c, _, _ in part], float),
                np.array([c.offset for _, c, _, _ in part], float),
            )
            solved = solver.solve(
                np.array([r for _, _, r, _ in part]),
                [task],
                warm=starts,
                translation=np.array([t for _, _, _, t in part]),
            )
            for i, error in zip(chosen, solved.error, strict=True):
                k = rows[i // STARTS]
                least[k] = min(least[k], float(error))
    return least


def test_every_reachable_position_key_is_met_at_its_time_point(performed):
    checked, missed = 0, []
    for keys in performed.values():
        for location, c, miss, reach in keys:
            if reach < 2e-3:
                checked += 1
                if miss > 0.01:
                    missed.append(f"{location} {c.body_group} {c.target}: {miss * 100:.1f} cm")
    assert checked > 150
    assert not missed, "\n".join(missed)


@pytest.mark.parametrize(
    "script, target",
    [
        ("Amber/circle.embr", (-0.025, -0.3, 0.7)),
        ("Amber/calm.embr", (-0.2, -0.15, 0.2)),
        ("Amber/calm.embr", (0.2, -0.15, 0.2)),
    ],
)
def test_the_keys_that_clamped_limits_missed_are_met(performed, script, target):
    found = [(miss, reach) for _, c, miss, reach in performed[script] if np.allclose(c.target, target)]
    assert found and all(miss < 0.01 for miss, _ in found), found


@pytest.mark.parametrize("script", ["Amber/box.embr", "Amber/dontknow.embr", "Amber/tripleclap.embr"])
def test_rest_keys_bring_the_hands_back_down_to_their_targets(performed, script):
    """The rest keys (hands at the sides, 3–7 cm from the rig's own rest hands, a rest pose the
    humerus range leaves out) are met, as the original met them."""
    rest = [(miss, c) for _, c, miss, _ in performed[script] if c.target[2] < 0.05]
    assert len(rest) >= 4
    assert all(miss < 0.01 for miss, _ in rest), [(round(m * 100, 1), c.target) for m, c in rest]


def test_the_last_keys_of_fading_sequences_are_reached(performed):
    """circle, tree and testInverseKinematics end with FADE_OUT and a key at their last time point."""
    for script in ("Amber/circle.embr", "Amber/tree.embr", "Amber/testInverseKinematics.embr"):
        keys = performed[script]
        last = max(int(location.split(":")[-2]) for location, *_ in keys)
        final = [(miss, reach) for location, _, miss, reach in keys if int(location.split(":")[-2]) == last]
        assert all(miss < 0.01 for miss, reach in final if reach < 2e-3), (script, final)


def test_every_corpus_script_plays_on_the_original_rig(performed):
    """All 36 (24 Amber samples, 12 EMBOTS lexicon scripts), none refused: the postures and idle
    clips the original's data never had are borrowed from the default character."""
    assert len(performed) == 36
    assert {"Amber/init.embr", "Amber/postures.embr", "Amber/testAnim.embr"} <= set(performed)
