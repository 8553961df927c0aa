"""What can be solved with what on this machine: formulations, backends, objectives, solvers.

``gripbench solvers`` prints :func:`solver_table`. Backends that pick a solver by name
(``socp/cvxpy``: any cvxpy conic solver with second-order cones; ``qp/qpsolvers``: any of
``qpsolvers.available_solvers``) list what is installed; the others name their one solver.
The ``[solvers]`` extra of the package installs the open-source solvers worth comparing.
"""

from __future__ import annotations

import pandas as pd

from gripbench import programs

__all__ = ["backend_solvers", "format_solver_table", "solver_table"]


def backend_solvers(formulation: str, backend: str) -> tuple[list[str], str]:
    """Return the solvers ``formulation/backend`` can use here, and its default one.

    Both are the backend class's own word (:meth:`~.base.CompiledProblem.installed_solvers`,
    :attr:`~.base.CompiledProblem.default_solver`; its one solver when it names none).
    """
    cls = programs.backend_class(formulation, backend)
    names = list(cls.installed_solvers())
    return names, cls.default_solver or (names[0] if names else backend)


def solver_table() -> pd.DataFrame:
    """One row per formulation/backend: its objectives, installed solvers and default solver."""
    rows = []
    for form, backend, objectives in programs.objective_table():
        names, default = backend_solvers(form, backend)
        rows.append({
            "formulation": form,
            "backend": backend,
            "objectives": ", ".join(objectives),
            "solvers": ", ".join(names),
            "default": default,
        })
    return pd.DataFrame(rows)


def format_solver_table(table: pd.DataFrame | None = None) -> str:
    """:func:`solver_table` as aligned text."""
    table = solver_table() if table is None else table
    return table.to_string(index=False)
