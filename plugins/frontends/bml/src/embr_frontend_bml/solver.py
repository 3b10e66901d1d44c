"""The timing solver: one variable per sync point, all constraints differences x_j − x_i ≤ c.

Pure: it knows nothing of BML beyond the :class:`Difference` and :class:`Phase` objects it is given.

* **Feasibility** by Bellman–Ford on the constraint graph (an edge i → j of weight c for each
  x_j − x_i ≤ c): an infeasible system has a negative cycle, and :class:`Infeasible` names each
  constraint on it, with where it was written.
* **Optimum** by linear programming (``scipy.optimize.linprog``, HiGHS): minimise the weighted
  deviation of every phase from its nominal duration (stroke stiff, preparation and retraction soft,
  holds cheap) plus a small cost on every behaviour's start, so what nothing constrains starts at 0.

Deterministic: the same system gives the same times.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import attrs
import numpy as np

ORIGIN = "@block"  # the block's start: time 0
START_COST = 1e-3  # per second of a behaviour's start: unconstrained behaviours start at once


@attrs.frozen
class Difference:
    """x[later] − x[earlier] ≤ bound (seconds)."""

    earlier: str
    later: str
    bound: float
    why: str  # e.g. 'h1:start = h2:start-2'
    location: str = ""  # file:line:col of what made it
    owner: str | None = None  # the behaviour whose reference made it (None: structural)
    required: bool = False


def equal(a: str, b: str, offset: float, **info) -> list[Difference]:
    """x[b] = x[a] + offset."""
    return [Difference(a, b, offset, **info), Difference(b, a, -offset, **info)]


@attrs.frozen
class Phase:
    """From sync ``begin`` to sync ``end``: a nominal duration and how much a deviation costs."""

    begin: str
    end: str
    nominal: float
    weight: float


@attrs.frozen
class Infeasible(Exception):
    cycle: tuple[Difference, ...]

    def __str__(self) -> str:
        return "; ".join(f"{c.location}: {c.why}" if c.location else c.why for c in self.cycle)


def negative_cycle(variables: Sequence[str], differences: Iterable[Difference]) -> list[Difference] | None:
    """The constraints on a negative cycle of the system, or None if it is feasible (Bellman–Ford,
    every edge relaxed at once per round)."""
    index = {v: i for i, v in enumerate(variables)}
    constraints = list(differences)
    n = len(variables)
    if not constraints:
        return None
    source = np.array([index[c.earlier] for c in constraints])
    target = np.array([index[c.later] for c in constraints])
    weight = np.array([c.bound for c in constraints], dtype=float)
    distance = np.zeros(n)  # a virtual source joined to every variable by 0
    parent = np.full(n, -1)
    for _ in range(n + 1):
        candidate = distance[source] + weight
        better = np.flatnonzero(candidate < distance[target] - 1e-9)
        if not len(better):
            return None
        order = better[np.argsort(-candidate[better], kind="stable")]  # the best one written last
        parent[target[order]] = order
        np.minimum.at(distance, target[better], candidate[better])
    node = int(target[better[0]])
    for _ in range(n):  # step back onto the cycle itself
        node = int(source[parent[node]])
    cycle, seen = [], set()
    while node not in seen:
        seen.add(node)
        edge = int(parent[node])
        cycle.append(constraints[edge])
        node = int(source[edge])
    return list(reversed(cycle))


def solve(
    variables: Sequence[str], differences: Sequence[Difference], phases: Sequence[Phase], starts: Iterable[str] = ()
) -> dict[str, float]:
    """The optimal times of ``variables`` (which include :data:`ORIGIN`); raises :class:`Infeasible`."""
    from scipy.optimize import linprog
    from scipy.sparse import coo_matrix

    cycle = negative_cycle(variables, differences)
    if cycle:
        raise Infeasible(tuple(cycle))
    index = {v: i for i, v in enumerate(variables)}
    n, p = len(variables), len(phases)
    rows, cols, vals = [], [], []
    for r, c in enumerate(differences):
        rows += [r, r]
        cols += [index[c.later], index[c.earlier]]
        vals += [1.0, -1.0]
    a_ub = coo_matrix((vals, (rows, cols)), shape=(len(differences), n + 2 * p))
    b_ub = np.array([c.bound for c in differences])
    rows, cols, vals = [], [], []
    for r, phase in enumerate(phases):  # x_end − x_begin − over + under = nominal
        rows += [r, r, r, r]
        cols += [index[phase.end], index[phase.begin], n + 2 * r, n + 2 * r + 1]
        vals += [1.0, -1.0, -1.0, 1.0]
    a_eq = coo_matrix((vals, (rows, cols)), shape=(p, n + 2 * p)) if p else None
    b_eq = np.array([phase.nominal for phase in phases]) if p else None
    cost = np.zeros(n + 2 * p)
    for phase_index, phase in enumerate(phases):
        cost[n + 2 * phase_index] = cost[n + 2 * phase_index + 1] = phase.weight
    for start in starts:
        cost[index[start]] += START_COST
    bounds = [(0.0, 0.0) if v == ORIGIN else (0.0, None) for v in variables] + [(0.0, None)] * (2 * p)
    result = linprog(
        cost,
        A_ub=a_ub if len(differences) else None,
        b_ub=b_ub if len(differences) else None,
        A_eq=a_eq,
        b_eq=b_eq,
        bounds=bounds,
        method="highs",
    )
    if result.status != 0:  # feasible by Bellman–Ford, so only x ≥ 0 can make it so
        raise Infeasible(
            tuple(c for c in differences if c.earlier == ORIGIN or c.later == ORIGIN) or tuple(differences[:1])
        )
    times = {v: float(result.x[index[v]]) for v in variables}
    return {v: round(t, 9) for v, t in times.items()}


def binding(differences: Sequence[Difference], times: Mapping[str, float], tolerance: float = 1e-6) -> list[Difference]:
    """The constraints that hold with equality at ``times`` (the ones that shaped the schedule)."""
    return [c for c in differences if abs(times[c.later] - times[c.earlier] - c.bound) <= tolerance]
