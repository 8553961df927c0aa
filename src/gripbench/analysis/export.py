"""Answers as tables: :func:`solutions_frame` (``gb.solutions_frame``), one row per solution.

For saving or sharing what ``solve``/``solve_many`` returned (``frame.to_csv(...)``); a single
answer as plain Python values is :meth:`gripbench.Solution.to_dict`.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from gripbench.errors import InputError
from gripbench.programs.solution import Solution

__all__ = ["FORCE_PARTS", "SCALARS", "solutions_frame"]

SCALARS = ("formulation", "backend", "solver", "status", "found", "total_normal_force",
           "objective", "residual", "cone_violation", "build_time", "solve_time",
           "solver_time", "backend_time", "verification_time", "iterations", "backend_status",
           "message")
"""The columns every frame has, in order (before the force columns)."""

FORCE_PARTS = ("f_n", "f_o", "f_t", "f_s")
"""The four parts of a contact force, as in ``Solution.forces``."""


def solutions_frame(solutions: Iterable[Solution]) -> Any:
    """Return a :class:`pandas.DataFrame` with one row per solution, built in one go.

    Columns: :data:`SCALARS` (``status`` as its value), then ``f_n_1, f_o_1, f_t_1,
    f_s_1, f_n_2, ...``: the contact forces, contact by contact (NaN where a solution was
    not found). All solutions must be of grasps with the same number of contacts (one
    compiled problem's, typically).

    Raises
    ------
    InputError
        If an item is not a :class:`~gripbench.Solution`, or the found solutions' numbers
        of contacts differ.
    """
    import pandas as pd

    sols = list(solutions)
    bad = [type(s).__name__ for s in sols if not isinstance(s, Solution)]
    if bad:
        raise InputError(f"solutions_frame takes gripbench Solutions, got a {bad[0]}")
    sizes = {s.forces.shape[0] for s in sols if s.forces is not None}
    if len(sizes) > 1:
        raise InputError(f"the solutions are of grasps with {sorted(sizes)} contacts; give "
                         "solutions_frame the solutions of one grasp at a time")
    m = sizes.pop() if sizes else 0
    data: dict[str, Any] = {}
    for name in SCALARS:
        values = [getattr(s, name) for s in sols]
        if name == "status":
            values = [v.value for v in values]
        if name in ("iterations", "solver_time"):
            values = [np.nan if v is None else v for v in values]
        data[name] = values
    forces = np.full((len(sols), m, 4), np.nan)
    for k, sol in enumerate(sols):
        if sol.forces is not None:
            forces[k] = sol.forces
    for i in range(m):
        for j, part in enumerate(FORCE_PARTS):
            data[f"{part}_{i + 1}"] = forces[:, i, j]
    return pd.DataFrame(data)
