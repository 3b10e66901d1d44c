"""Inverse kinematics for EMBR characters: the solvers the skeletal actuator, look-at, saccades,
idle motion and expressivity use. numpy only, batched over targets (no Python loop over frames).

- :class:`ArmSolver`: analytic two-bone arm IK with OFFSET, swivel angle and orientation
  constraints, joint limits, forearm twist where the wrist's limits need it;
- :class:`ChainSolver`: damped least squares for any limited chain (spine targets, …),
  warm-started, with an iteration budget and a tolerance;
- :class:`LookAtSolver`: head groups share the turn by gains; eyes aim each on its own;
- :class:`LegSolver`: two-bone legs with planted feet.

:func:`solver_for` picks the solver the character's configuration assigns to a chain.
"""

from __future__ import annotations

from collections.abc import Callable

from embr_kernel.core.character import Character

from .arm import ArmSolution, ArmSolver, LegSolver
from .iterative import LEVER, AxisTask, ChainSolution, ChainSolver, PositionTask
from .lookat import LookAtSolution, LookAtSolver
from .model import ChainModel

__all__ = [
    "LEVER",
    "ArmSolution",
    "ArmSolver",
    "AxisTask",
    "ChainModel",
    "ChainSolution",
    "ChainSolver",
    "LegSolver",
    "LookAtSolution",
    "LookAtSolver",
    "PositionTask",
    "Solver",
    "solver_for",
]

#: What a chain's solver is: the skeletal actuator tells them apart by type.
Solver = ArmSolver | ChainSolver | LookAtSolver

_SOLVERS: dict[str, Callable[[Character, str], Solver]] = {
    "analytic-arm": ArmSolver,
    "analytic-leg": LegSolver,
    "iterative": ChainSolver,
    "ccd": ChainSolver,
    "look-at": LookAtSolver,
}


def solver_for(character: Character, group: str) -> Solver:
    """The solver the configuration assigns to the chain of ``group`` (``ccd`` chains are solved by
    damped least squares, which honours limits and gains as CCD would)."""
    if group not in character.chains:
        if group == "eyes":
            return LookAtSolver(character, group)
        raise KeyError(f"body group '{group}' is not a kinematic chain of character '{character.name}'")
    return _SOLVERS[character.chains[group].solver](character, group)
