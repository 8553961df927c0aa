"""The flask-facts study: the whirling flask's primitive wrenches, closure and force range.

Tables ``flask_primitive_wrenches`` (the columns of ``W`` at the paper's ``J``, soft-linear
model) and ``flask_facts`` (one row: the count of primitive wrenches, the linearized and
exact force-closure verdicts, the L1 epsilon and its exact bracket, and the range of the
total normal force over one period, polar LP and exact SOCP). Section:
:mod:`gripbench.report.sections.flask_facts`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from gripbench.analysis.closure import force_closure
from gripbench.programs import compile as compile_problem
from gripbench.scenarios.flask import whirling_flask

__all__ = ["FLASK_TORQUE_SCALE_MM", "config", "run"]


def config(quick: bool) -> dict[str, Any]:
    """Return the study's settings (the paper's J = 10, K = 1; 300 points, 12 quick)."""
    return {"J": 10, "K": 1, "n_points": 12 if quick else 300,
            "epsilon_tol": 1e-2 if quick else 1e-3}


FLASK_TORQUE_SCALE_MM = 100.0
"""The torque scale ``L`` of the flask's epsilon fact (about the contacts' distance)."""


def _flask_epsilon(grasp: Any, J: int, K: int, tol: float) -> dict[str, float]:
    """Compute the flask's linearized L1 epsilon and the exact bracket (relative width ``tol``)."""
    from gripbench.analysis.quality import grasp_quality

    lin = grasp_quality(grasp, torque_scale=FLASK_TORQUE_SCALE_MM, J=J, K=K)
    exact = grasp_quality(grasp, torque_scale=FLASK_TORQUE_SCALE_MM, exact=True, tol=tol,
                          time_limit=None)  # a stored table: no wall-time bound
    return {"torque_scale_mm": FLASK_TORQUE_SCALE_MM, "epsilon": lin.value,
            "epsilon_exact_lower": exact.lower, "epsilon_exact_upper": exact.upper}


def run(config: dict[str, Any], out: Path) -> dict[str, pd.DataFrame]:
    """Compute the flask's primitive wrenches, closure verdicts and total normal force range."""
    J, K, n_points = config["J"], config["K"], config["n_points"]
    flask = whirling_flask("linear")
    grasp = flask.grasp
    lin = grasp.linearize(J, K)
    _, wrenches = flask.trajectory(n_points)
    W = lin.W
    shown = np.where(np.abs(W) < 1e-12 * np.abs(W).max(), 0.0, W)  # round-off zeros
    wrench_table = pd.DataFrame(shown.T, columns=["f_x", "f_y", "f_z", "tau_x", "tau_y",
                                                  "tau_z"])
    wrench_table.insert(0, "wrench", [f"w{i + 1}.{j + 1}" for i, j in
                                      zip(lin.contact_of_column, lin.edge_of_column)])
    facts = {"J": J, "K": K, "n_points": n_points, "n_primitives": W.shape[1],
             "m": grasp.m, **_flask_epsilon(grasp, J, K, config.get("epsilon_tol", 1e-3)),
             "force_closure": int(force_closure(grasp, J=J, K=K)),
             "exact_force_closure": int(force_closure(grasp, exact=True))}
    for name, formulation in (("lp", "polar_lp"), ("exact", "socp")):
        sols = compile_problem(grasp, formulation, J=J, K=K).solve_many(wrenches)
        totals = np.array([s.total_normal_force for s in sols if s.found])
        facts[f"{name}_found"] = len(totals)
        facts[f"{name}_min"] = float(totals.min()) if len(totals) else np.nan
        facts[f"{name}_max"] = float(totals.max()) if len(totals) else np.nan
    return {"flask_primitive_wrenches": wrench_table, "flask_facts": pd.DataFrame([facts])}
