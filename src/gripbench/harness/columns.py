"""The schema of a sweep's result rows, importable without any solver package.

The renderer (:mod:`gripbench.report`) and the metrics read stored tables through these
names only, so that a report renders from stored results on a machine where no solver can
be imported.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["COLUMNS", "exact_methods", "exact_rows"]

COLUMNS: dict[str, str] = {
    "task_key": "str",
    "task_rows": "int",
    "task_run": "str",
    "scenario": "str",
    "case": "str",
    "model": "str",
    "m": "int",
    "wrench": "int",
    "J": "int",
    "K": "int",
    "n_primitives": "int",
    "method": "str",
    "formulation": "str",
    "backend": "str",
    "solver": "str",
    "mode": "str",
    "found": "bool",
    "status": "str",
    "optimum": "float",
    "residual": "float",
    "cone_violation": "float",
    "build_time": "float",
    "solve_time": "float",
    "iterations": "float",
    "exact_optimum": "float",
    "rel_error": "float",
    "force_diff": "float",
    "fc_linearized": "float",
    "fc_exact": "float",
    "timing": "bool",
    "message": "str",
}
"""Columns of a result row and their types (``int``, ``float``, ``bool``, ``str``).

``optimum`` is the total normal force of the solution; ``rel_error`` is
``(optimum - exact_optimum) / exact_optimum``; ``force_diff`` is the largest contact-force
difference to the exact solution over the contacts, relative to ``exact_optimum``;
``fc_linearized`` / ``fc_exact`` are the force-closure verdicts (1, 0, or NaN when
unknown) of the linearized test at the row's ``(J, K)`` and of the exact test. Times are
seconds (:mod:`.timing`); ``solve_time`` includes gripbench's verification
of the forces; ``mode`` is ``single`` (one ``solve`` call per wrench, timed alone) or
``batch`` (``solve_many`` over the task's wrenches, its wall time over ``n``).
"""


def exact_methods(rows: pd.DataFrame) -> set[str]:
    """Return the methods of stored rows that ran on the exact cones, read from the rows alone.

    The sweep writes an exact method's rows with ``J = K = 0`` (it asks the backend class:
    :attr:`gripbench.programs.CompiledProblem.exact`, through :attr:`.tasks.Method.exact`),
    a linearized method's with its ``J >= 1``; a failed task's rows (``wrench = -1``)
    carry ``J = 0`` whatever the method, so only solved rows count. No formulation name is
    read and no backend imported: a table renders where no solver can be imported.
    """
    solved = (rows["wrench"] >= 0) & (rows["J"] == 0)
    return set(rows.loc[solved, "method"].unique())


def exact_rows(rows: pd.DataFrame) -> pd.Series:
    """Return the mask of the stored rows whose method ran on the exact cones.

    See :func:`exact_methods`.
    """
    return rows["method"].isin(exact_methods(rows))
