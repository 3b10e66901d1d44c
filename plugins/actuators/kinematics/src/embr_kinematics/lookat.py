"""Look-at: aim the head (through the neck, thorax or abdomen joints its group lists) and the eyes.

Head groups: the lever is the group's last joint (``headEnd``), whose EMBR +Y looks forward. The
turn toward the target is shared out over the group's free joints, top to bottom, each taking the
fraction its gain has of the gains still to come (the head, with the largest gain, does most), and
clamped to its limits; the last one takes what is left, so a target behind the character turns it
as far as the limits allow. Eye groups: each eye joint aims its own +Y at the target, within the
eye's limits. Where the limits cut that short (a joint clamped while another still had room), the
limited iterative solve of the chain refines it from there, so the gaze ends as close to the target
as the limits allow.
"""

from __future__ import annotations

import attrs
import numpy as np

from embr_kernel.core import quaternion
from embr_kernel.core.character import Character

from .arm import ALIGNED, between
from .iterative import AxisTask, ChainSolver
from .model import ALL, ChainModel, normalised

Y_AXIS = np.array([0.0, 1.0, 0.0])


def fraction_of(rotation: np.ndarray, fraction: np.ndarray) -> np.ndarray:
    """The rotations (B, 3, 3) scaled to ``fraction`` of their angle, about the same axes."""
    q = quaternion.from_matrix(rotation)
    return quaternion.to_matrix(quaternion.slerp(np.tile([0.0, 0.0, 0.0, 1.0], (len(q), 1)), q, fraction))


@attrs.frozen(eq=False)
class LookAtSolution:
    rotation: np.ndarray  # (B, J, 4)
    error: np.ndarray  # (B,) radians between the lever's gaze and the target, the worst eye or head


class LookAtSolver:
    def __init__(self, character: Character, group: str, passes: int = 2):
        self.character = character
        chain = character.chains.get(group)
        self.passes = passes
        self._refiners: dict[str, ChainSolver] = {}
        self.eye_models = []
        if chain is None or chain.solver == "look-at":
            names = [g for g in ("leye", "reye") if g in character.chains] if chain is None else [group]
            self.eye_models = [ChainModel(character, character.chains[g]) for g in names]
            self.model = None
            self.driven = np.concatenate([m.path[m.offset :] for m in self.eye_models]) if names else np.zeros(0, int)
        else:
            self.model = ChainModel(character, chain)
            m = self.model
            self.movers = [k for k in range(len(m.joints)) if m.free[k].any()]
            gains = np.array([m.gain[k][m.free[k]].mean() for k in self.movers])
            remaining = np.cumsum(gains[::-1])[::-1]
            self.fractions = gains / remaining  # the last is 1: it takes what is left
            self.driven = m.path[m.offset :]

    def solve(self, rotation: np.ndarray, target: np.ndarray, translation: np.ndarray | None = None) -> LookAtSolution:
        rotation = np.array(rotation, dtype=float)
        batch = len(rotation)
        target = np.broadcast_to(np.asarray(target, dtype=float), (batch, 3))
        if self.model is None:
            errors = []
            for m in self.eye_models:
                rotation, error = self._aim(m, rotation, target, [0], np.array([1.0]), translation)
                errors.append(error)
            return LookAtSolution(rotation, np.max(errors, axis=0))
        rotation, error = self._aim(self.model, rotation, target, self.movers, self.fractions, translation)
        return LookAtSolution(rotation, error)

    def _aim(self, m: ChainModel, rotation, target, movers, fractions, translation):
        locals_ = m.path_locals(rotation)
        path_translation = None if translation is None else np.asarray(translation, float)[:, m.path]
        lever = len(m.path) - 1
        for _ in range(self.passes):
            for k, fraction in zip(movers, fractions, strict=True):
                p = m.offset + k
                world, position = m.world(locals_, path_translation)
                gaze = m.embr_world(world, lever)[:, :, 1]
                wanted = normalised(target - position[:, lever], gaze)
                turn = fraction_of(between(gaze, wanted), np.full(len(gaze), fraction))
                parent = world[:, p - 1] if p > 0 else np.eye(3)
                local = np.swapaxes(parent, -1, -2) @ turn @ world[:, p]
                locals_[:, p] = m.local_from_angles(k, m.clamp(k, m.angles_from_local(k, local)))
        error = self._error(m, locals_, target, path_translation)
        out = rotation.copy()
        out[:, m.path[m.offset :]] = quaternion.from_matrix(locals_[:, m.offset :])
        missed = np.flatnonzero(error > ALIGNED)
        if len(missed):
            out[missed], error[missed] = self._refine(
                m,
                out[missed],
                locals_[missed],
                target[missed],
                error[missed],
                None if translation is None else np.asarray(translation)[missed],
            )
        return out, error

    def _error(self, m: ChainModel, locals_, target, path_translation) -> np.ndarray:
        """(B,) radians between the lever's +Y and the direction to the target."""
        world, position = m.world(locals_, path_translation)
        lever = len(m.path) - 1
        gaze = m.embr_world(world, lever)[:, :, 1]
        wanted = normalised(target - position[:, lever], gaze)
        return np.arccos(np.clip(np.sum(gaze * wanted, axis=-1), -1, 1))

    def _refine(self, m: ChainModel, rotation, locals_, target, error, translation):
        """The limited iterative solve of the chain, aiming the lever's +Y along the direction to the
        target (twice: the lever moves a little as the chain turns); the better of it and the given."""
        group = m.chain.group
        if group not in self._refiners:
            self._refiners[group] = ChainSolver(self.character, group, iterations=32, tolerance=1e-4)
        solver = self._refiners[group]
        lever = int(m.path[-1])
        angles = m.angles_from_local(ALL, locals_[:, m.offset :])
        solved, now = rotation, locals_
        path_translation = None if translation is None else translation[:, m.path]
        for _ in range(2):
            position = m.world(now, path_translation)[1][:, -1]
            direction = normalised(target - position)
            result = solver.solve(solved, [AxisTask(lever, Y_AXIS, direction)], warm=angles, translation=translation)
            solved, angles = result.rotation, result.angles
            now = m.path_locals(solved)
        refined = self._error(m, now, target, path_translation)
        better = refined < error
        return np.where(better[:, None, None], solved, rotation), np.where(better, refined, error)
