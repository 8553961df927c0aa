"""Split a path's per-wrench wall time into the solver's own time and the layer around it.

The studies time each path with :mod:`.timing` (the wall time of a
``solve`` call, or of a ``solve_many`` call over ``n``); each
:class:`~gripbench.programs.solution.Solution` says how much of it its numerical solver took
(:attr:`~gripbench.programs.solution.Solution.solver_time`, ``docs/solver_time.md``). The
**overhead** is the rest: the modelling layer (cvxpy's canonicalization, qpsolvers'
conversion and solver set-up, gripbench's own model updates) plus gripbench's validation,
verification and Solution. Means, not medians, so that ``solver + overhead = wall`` holds
for every row of a table.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["SPLIT_COLUMNS", "solver_seconds", "split_means", "verification_seconds"]

SPLIT_COLUMNS = ("wall_us", "solver_us", "overhead_us", "verification_us")
"""The columns of :func:`split_means`, microseconds per wrench."""


def solver_seconds(solutions: Sequence[Any]) -> np.ndarray:
    """Each solution's ``solver_time`` in seconds, NaN where it has none."""
    return np.array([np.nan if getattr(s, "solver_time", None) is None
                     else float(s.solver_time) for s in solutions], dtype=float)


def verification_seconds(solutions: Sequence[Any]) -> np.ndarray:
    """Each solution's ``verification_time`` in seconds (gripbench's own check)."""
    return np.array([float(getattr(s, "verification_time", np.nan)) for s in solutions],
                    dtype=float)


def split_means(wall_s: Sequence[float] | np.ndarray, solver_s: Sequence[float] | np.ndarray,
                verification_s: Sequence[float] | np.ndarray | None = None
                ) -> dict[str, float]:
    """Mean per-wrench wall, solver and overhead time (us), and gripbench's verification.

    Parameters
    ----------
    wall_s : array of float
        Per-wrench wall seconds (one ``solve`` each, or a ``solve_many`` over ``n``).
    solver_s : array of float
        The same wrenches' solver seconds (:func:`solver_seconds`); a NaN anywhere makes
        ``solver_us`` and ``overhead_us`` NaN (not measured), never a mean of the rest.
    verification_s : array of float, optional
        The same wrenches' verification seconds; NaN when not given.

    Returns
    -------
    dict
        :data:`SPLIT_COLUMNS`: ``wall_us``, ``solver_us``, ``overhead_us = wall_us -
        solver_us``, ``verification_us``.
    """
    wall = np.asarray(wall_s, dtype=float)
    solver = np.asarray(solver_s, dtype=float)
    wall_us = float(np.mean(wall)) * 1e6 if wall.size else float("nan")
    measured = solver.size == wall.size and solver.size > 0 and bool(np.isfinite(solver).all())
    solver_us = float(np.mean(solver)) * 1e6 if measured else float("nan")
    check = np.asarray([] if verification_s is None else verification_s, dtype=float)
    return {"wall_us": wall_us, "solver_us": solver_us, "overhead_us": wall_us - solver_us,
            "verification_us": float(np.mean(check)) * 1e6 if check.size else float("nan")}
