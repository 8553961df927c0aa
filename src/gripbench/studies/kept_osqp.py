"""The kept OSQP model beside qpsolvers' OSQP on the flask: part of the solver-matrix study.

:func:`kept_osqp_comparison` times ``qp/osqp`` (one OSQP model per grasp, warm started)
beside ``qp/qpsolvers`` with OSQP along the flask's trajectory, side by side in one run
(table ``kept_osqp`` of :mod:`gripbench.studies.solver_matrix`); :func:`trajectory_runs`
picks runs of consecutive wrenches spread over a trajectory.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from gripbench import programs
from gripbench.errors import InputError
from gripbench.harness.solver_split import solver_seconds
from gripbench.harness.timing import MODES, TimedPath, iter_path_blocks, measure
from gripbench.scenarios import whirling_flask

__all__ = ["KEPT_CHUNK", "kept_osqp_comparison", "trajectory_runs"]

KEPT_CHUNK = 10
"""Wrenches per timed block of :func:`kept_osqp_comparison` (the paths take turns)."""


def kept_osqp_comparison(
    n_points: int = 300, J: int = 16, K: int = 4, rounds: int = 2, eps: float = 1e-3,
    count: int | None = None, windows: int = 1,
) -> pd.DataFrame:
    """Time ``qp/osqp`` (kept, warm started) beside ``qp/qpsolvers`` with OSQP, in one run.

    Both at the same OSQP settings: ``eps_abs = eps_rel = eps`` (OSQP's own default 1e-3),
    polishing on; an answer of either that is not polished or fails gripbench's
    verification is solved exactly on OSQP's active-set guess
    (:class:`~gripbench.programs.qp.repair.ActiveSetRepair`) or, when that fails, solved
    again at tighter tolerances (:func:`~gripbench.programs.qp.model.eps_ladder`:
    qpsolvers sets OSQP up again for each rung, the kept model runs on from where it
    stopped), so every answer is verified and repairs and re-solves are part of the times.
    On the flask (elliptical) trajectory of ``n_points`` wrenches (``count`` of them when given: the
    trajectory cut into ``windows`` runs of consecutive wrenches, one time step apart,
    spread evenly over the period; between runs the kept model jumps as from any other
    wrench), with the protocol of
    :mod:`gripbench.harness.timing` (warm-up, rotating order, the collector paused; every
    path compiled afresh each round, so the kept model's warm start begins anew; the paths
    take turns every :data:`KEPT_CHUNK` wrenches, so that a shared machine's load falls on
    each alike), and the kept model twice more, to tell the shares of its parts: with
    OSQP's own warm start only (``osqp_previous``: from the last iterate, not extrapolated
    along the trajectory, see :func:`~gripbench.programs.qp.osqp_backend.extrapolated_start`) and
    with the warm start off (``osqp_cold``, the saved setup alone): the mean
    per-wrench time of each backend, single (``solve`` per wrench) and batch
    (``solve_many``), the best of ``rounds`` rounds, the largest relative difference of
    the optima and the largest relative error against the kept model at tight
    tolerances (1e-10).

    Returns
    -------
    pandas.DataFrame
        Columns ``mode, n_points, wrenches, runs, eps, qpsolvers_us, osqp_us, speedup,
        osqp_previous_us, speedup_previous, osqp_cold_us, speedup_cold, max_rel_diff,
        max_rel_error, found`` and, for ``qpsolvers, osqp, osqp_previous, osqp_cold``,
        ``<name>_solver_us`` (the same round's mean ``Solution.solver_time``),
        ``<name>_iterations`` (the mean per wrench, re-solves included),
        ``<name>_repaired`` (the share of wrenches repaired) and ``<name>_resolves`` (the
        share solved again).
    """
    from gripbench.programs.qp.osqp_backend import cold_settings, tight_settings  # imports OSQP

    for name, value in (("count", count), ("windows", windows)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, int)
                                  or value < 1):
            raise InputError(f"{name} must be a positive integer, got {value!r}")
    flask = whirling_flask("elliptical")
    _, wrenches = flask.trajectory(n_points)
    if count is not None and count < len(wrenches):
        wrenches = wrenches[trajectory_runs(len(wrenches), count, windows)]
    accuracy = {**tight_settings(), "eps_abs": eps, "eps_rel": eps}
    makers = {
        "qpsolvers": lambda: programs.compile(flask.grasp, "qp", "qpsolvers", J=J, K=K,
                                              solver="osqp", solver_options=accuracy),
        "osqp": lambda: programs.compile(flask.grasp, "qp", "osqp", J=J, K=K,
                                         settings=accuracy),
        "osqp_previous": lambda: programs.compile(flask.grasp, "qp", "osqp", J=J, K=K,
                                                  settings=accuracy, extrapolate=False),
        "osqp_cold": lambda: programs.compile(flask.grasp, "qp", "osqp", J=J, K=K,
                                              settings={**accuracy, **cold_settings()}),
    }
    paths = [TimedPath(f"{name}/{mode}", mode, make)
             for mode in MODES for name, make in makers.items()]
    blocks = measure(paths, wrenches, rounds=rounds, warmup=min(2, len(wrenches)), fresh=True,
                     chunk=KEPT_CHUNK)
    tight = programs.compile(flask.grasp, "qp", "osqp", J=J, K=K).solve_many(wrenches)
    rows = []
    for mode in MODES:
        best: dict[str, float] = {}
        sols: dict[str, list] = {}
        solver_us: dict[str, float] = {}
        for name in makers:
            for r in range(rounds):  # a round's blocks: the whole trajectory, in order
                run = [b for b in iter_path_blocks(blocks, f"{name}/{mode}") if b.round == r]
                per = float(np.mean(np.concatenate([b.times for b in run])))
                if per < best.get(name, np.inf):
                    best[name], sols[name] = per, [s for b in run for s in b.solutions]
                    solver_us[name] = float(np.mean(solver_seconds(sols[name]))) * 1e6
        rows.append({
            "mode": mode,
            "n_points": n_points,
            "wrenches": len(wrenches),
            "runs": min(windows, len(wrenches)) if count is not None and count < n_points else 1,
            "eps": eps,
            "qpsolvers_us": best["qpsolvers"] * 1e6,
            "osqp_us": best["osqp"] * 1e6,
            "speedup": best["qpsolvers"] / best["osqp"],
            "osqp_previous_us": best["osqp_previous"] * 1e6,
            "speedup_previous": best["qpsolvers"] / best["osqp_previous"],
            "osqp_cold_us": best["osqp_cold"] * 1e6,
            "speedup_cold": best["qpsolvers"] / best["osqp_cold"],
            **{f"{k}_solver_us": solver_us[k] for k in makers},
            "max_rel_diff": _max_rel_diff(sols["qpsolvers"],
                                          [s for k in makers if k != "qpsolvers"
                                           for s in sols[k]]),
            "max_rel_error": _max_rel_diff(tight, [s for k in makers for s in sols[k]]),
            "found": min(sum(s.found for s in sols[k]) for k in sols) / len(wrenches),
            **{f"{k}_iterations": float(np.mean([s.iterations or 0 for s in sols[k]]))
               for k in makers},
            **{f"{k}_repaired": float(np.mean([bool(s.extras.get("repaired", False))
                                               for s in sols[k]]))
               for k in makers},
            **{f"{k}_resolves": float(np.mean([s.extras.get("resolves", 0) > 0
                                               for s in sols[k]]))
               for k in makers},
        })
    return pd.DataFrame(rows)


def trajectory_runs(n: int, count: int, windows: int) -> np.ndarray:
    """Return ``count`` of ``n`` wrench indices: ``windows`` runs of consecutive ones, spread.

    Parameters
    ----------
    n : int
        Wrenches of the trajectory.
    count : int
        Indices to return (at most ``n``).
    windows : int
        Runs of consecutive indices, as equal as can be, their starts evenly spaced from the
        first wrench to the last run's end at the last one.

    Returns
    -------
    ndarray of int, shape (count,)
    """
    windows = min(windows, count)
    sizes = np.full(windows, count // windows)
    sizes[: count % windows] += 1
    starts = np.linspace(0, n - sizes.max(), windows).astype(int)
    return np.concatenate([np.arange(s, s + k) for s, k in zip(starts, sizes)])


def _max_rel_diff(reference: list, others: list) -> float:
    """Largest ``|a - b| / |a|`` of the objectives, ``others`` cycled over ``reference``."""
    n = len(reference)
    diffs = [abs(a.objective - b.objective) / abs(a.objective)
             for i, b in enumerate(others) for a in [reference[i % n]] if a.found and b.found]
    return max(diffs) if diffs else float("nan")
