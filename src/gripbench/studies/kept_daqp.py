"""The hot-started QP: ``qp/daqp`` (one kept DAQP model) beside qpsolvers' DAQP, side by side.

The flask (elliptical, ``J = 16``, ``K = 4``) along its trajectory, solved by ``qp/daqp``
(one ``daqp.Model`` per grasp: the equality's bounds updated per wrench, the working set
and its factorization carried over) and by ``qp/qpsolvers`` with ``solver="daqp"`` (DAQP
set up afresh on every call), single (``solve`` per wrench) and batch (``solve_many`` over
the trajectory), timed with gripbench's one timing method
(:func:`gripbench.harness.timing.measure`: warm-up, the paths taking turns in a rotating
order, every path compiled afresh each round so the hot start begins anew, the collector
paused). The solver matrix study stores it as ``kept_daqp``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pandas as pd

from gripbench.harness.timing import MODES, TimedPath, iter_path_blocks, measure
from gripbench.programs import compile as compile_problem
from gripbench.scenarios.flask import whirling_flask

__all__ = ["PATHS", "TIGHT_CLARABEL", "kept_daqp_comparison"]

PATHS: dict[str, tuple[str, dict]] = {
    "qp/daqp": ("daqp", {}),
    "qp/qpsolvers daqp": ("qpsolvers", {"solver": "daqp"}),
}
"""The two paths: label -> (backend of ``qp``, compile options)."""

TIGHT_CLARABEL = {"solver": "clarabel", "solver_options": {
    "tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12, "tol_feas": 1e-11}}
"""The reference optima: Clarabel through qpsolvers at tight tolerances."""


def _rel_diff(solutions: list, reference: np.ndarray) -> float:
    """Largest ``|objective - reference| / |reference|`` (inf if any wrench was not found)."""
    if not all(s.found for s in solutions):
        return float("inf")
    got = np.array([s.objective for s in solutions])
    return float(np.max(np.abs(got - reference) / np.abs(reference)))


def kept_daqp_comparison(n_points: int = 300, J: int = 16, K: int = 4, rounds: int = 5,
                         warmup: int = 20) -> pd.DataFrame:
    """Time ``qp/daqp`` and ``qp/qpsolvers`` with DAQP side by side on the flask trajectory.

    Parameters
    ----------
    n_points : int
        Wrenches along one period of the elliptical flask's trajectory.
    J, K : int
        Linearization of the QP's cones.
    rounds : int
        Timed rounds (each compiles both paths afresh).
    warmup : int
        Wrenches of the untimed warm-up pass (at most ``n_points``).

    Returns
    -------
    pandas.DataFrame
        One row per mode (``single``, ``batch``): ``n_points``, ``J``, ``K``, ``rounds``,
        ``qpsolvers_daqp_us`` and ``daqp_us`` (the mean per-wrench wall time of a round,
        the median over rounds), ``ratio`` (qpsolvers' over the kept model's),
        ``qpsolvers_daqp_solver_us`` and ``daqp_solver_us`` (DAQP's own mean time per
        wrench, ``Solution.solver_time``, first round), ``rel_diff_daqp`` and
        ``rel_diff_qpsolvers_daqp`` (largest relative difference of the optima from
        Clarabel's at tight tolerance), ``daqp_first_iterations`` (the first wrench, cold),
        ``daqp_mean_iterations`` (the mean over the other wrenches),
        ``daqp_cold_mean_iterations`` (the same with ``warm_start=False``: every wrench
        from the empty working set, untimed) and ``found``.
    """
    flask = whirling_flask("elliptical")
    grasp, wrenches = flask.grasp, flask.trajectory(n_points)[1]
    reference = np.array([s.objective for s in compile_problem(
        grasp, "qp", "qpsolvers", J=J, K=K, **TIGHT_CLARABEL).solve_many(wrenches)])
    def maker(backend: str, options: dict) -> Callable[[], Any]:
        return lambda: compile_problem(grasp, "qp", backend, J=J, K=K, **options)

    paths = [TimedPath(f"{label}/{mode}", mode, maker(backend, options))
             for mode in MODES for label, (backend, options) in PATHS.items()]
    cold = compile_problem(grasp, "qp", "daqp", J=J, K=K, warm_start=False).solve_many(wrenches)
    cold_iterations = float(np.mean([s.iterations for s in cold[1:]])) if n_points > 1 \
        else float("nan")
    blocks = measure(paths, wrenches, rounds=rounds, warmup=min(warmup, len(wrenches)),
                     fresh=True)
    rows = []
    for mode in MODES:
        per: dict[str, float] = {}
        first: dict[str, list] = {}
        for label in PATHS:
            mine = list(iter_path_blocks(blocks, f"{label}/{mode}"))
            means = [float(np.mean(np.concatenate([b.times for b in mine if b.round == r])))
                     for r in range(rounds)]
            per[label] = float(np.median(means))
            first[label] = [s for b in mine if b.round == 0 for s in b.solutions]
        kept, fresh = first["qp/daqp"], first["qp/qpsolvers daqp"]
        rows.append({
            "mode": mode, "n_points": n_points, "J": J, "K": K, "rounds": rounds,
            "qpsolvers_daqp_us": per["qp/qpsolvers daqp"] * 1e6,
            "daqp_us": per["qp/daqp"] * 1e6,
            "ratio": per["qp/qpsolvers daqp"] / per["qp/daqp"],
            "qpsolvers_daqp_solver_us": float(np.mean([s.solver_time for s in fresh])) * 1e6,
            "daqp_solver_us": float(np.mean([s.solver_time for s in kept])) * 1e6,
            "rel_diff_daqp": _rel_diff(kept, reference),
            "rel_diff_qpsolvers_daqp": _rel_diff(fresh, reference),
            "daqp_first_iterations": kept[0].iterations,
            "daqp_mean_iterations": float(np.mean([s.iterations for s in kept[1:]]))
            if len(kept) > 1 else float("nan"),
            "daqp_cold_mean_iterations": cold_iterations,
            "found": all(s.found for sols in first.values() for s in sols),
        })
    return pd.DataFrame(rows)
