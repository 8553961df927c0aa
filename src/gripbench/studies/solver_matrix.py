"""The solver matrix: every objective x formulation x backend/solver, in qpbenchmark's manner.

For each objective (:mod:`gripbench.programs.objectives`) and each formulation/backend/solver that
answers it (the ``socp/cvxpy`` and ``qp/qpsolvers`` backends once per installed solver),
on the flask (elliptical model) and on seeded random grasps of mixed contact types:

* ``success``: the share of wrenches solved and verified, among those the reference solves;
* ``sgm_single_us`` / ``sgm_batch_us``: the shifted geometric mean (shift 10 us, as
  qpbenchmark) over problems of the per-wrench time, one ``solve`` call per wrench (single)
  and ``solve_many`` over the problem's wrenches divided by their number (batch), after an
  untimed solve of the first wrench in each mode; failed solves count with their time;
* ``wall_<mode>_us``, ``solver_<mode>_us``, ``overhead_<mode>_us``,
  ``verification_<mode>_us``: per-wrench means of the wall time, the solver's own time
  (``Solution.solver_time``), their difference and gripbench's verification (the same
  per entry, scenario and mode in the study's ``solver_matrix_split`` table);
* ``max_rel_error``: the largest ``|objective - reference| / |reference|`` over the solved
  wrenches, against a tight-tolerance reference of the same problem: the linearized optimum
  (HiGHS primal LP; Clarabel on the QP at 1e-10) for the linearized formulations, the exact
  one (Clarabel at 1e-10) for the SOCP.

:func:`solver_matrix` returns the table, and
:func:`gripbench.report.sections.solver_matrix.matrix_findings` says its conclusions in
words, every figure read from the table. :func:`config` and :func:`run` are the report's
``solver_matrix`` study (also ``gripbench matrix``).
:func:`gripbench.studies.kept_osqp.kept_osqp_comparison` sets the kept OSQP model beside
qpsolvers' OSQP on the flask (and :mod:`.kept_daqp` the kept DAQP model beside qpsolvers'
DAQP), part of the same study.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from gripbench import programs
from gripbench.harness.metrics import shifted_geometric_mean
from gripbench.harness.solver_split import solver_seconds, split_means, verification_seconds
from gripbench.harness.tasks import Method
from gripbench.harness.timing import (
    MODES,
    gc_paused,
    time_batch,
    time_single,
)
from gripbench.model.grasp import Grasp
from gripbench.programs.objectives import OBJECTIVES
from gripbench.programs.registry import takes_solver
from gripbench.programs.solvers import backend_solvers
from gripbench.scenarios import random_grasp, random_wrenches, whirling_flask
from gripbench.studies.plugin_backends import with_plugins

__all__ = ["config", "matrix_entries", "run", "solver_matrix", "solver_name"]

SHIFT_US = 10.0
"""Shift of the shifted geometric means, microseconds (qpbenchmark's)."""

_TIGHT_CLARABEL = {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10}


def matrix_entries(objectives: Sequence[str] = OBJECTIVES) -> list[Method]:
    """Every installed objective x formulation x backend/solver combination, as methods.

    Each method carries its objective as the ``objective`` option; the ``socp/cvxpy`` and
    ``qp/qpsolvers`` backends come once per installed solver (``solver`` set), every other
    backend once with its own solver (``solver`` empty: not an option it takes).
    """
    entries = []
    for form, backend, objs in programs.objective_table():
        names, _ = backend_solvers(form, backend)
        by_name = takes_solver(form, backend)  # picks its solver by name
        for objective in objectives:
            if objective not in objs:
                continue
            for name in names if by_name else names[:1]:
                entries.append(Method(form, backend, name if by_name else "",
                                      (("objective", objective),)))
    return entries


def solver_name(entry: Method) -> str:
    """Return the solver of a matrix entry as the table names it (lower case)."""
    if entry.solver:
        return entry.solver.lower()
    names, _ = backend_solvers(entry.formulation, entry.backend)
    return names[0].lower() if names else entry.backend


def _reference(entry: Method) -> tuple[str, str, dict[str, Any]]:
    if entry.exact:
        return "socp", "clarabel", {"settings": _TIGHT_CLARABEL}
    if entry.objective == "norm2":
        return "qp", "qpsolvers", {"solver": "clarabel", "solver_options": {
            "tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10}}
    return "primal_lp", "highs", {}


def _problems(
    n_flask: int, n_random: int, n_wrenches: int, seed: int
) -> list[tuple[str, Grasp, np.ndarray]]:
    flask = whirling_flask("elliptical")
    _, wrenches = flask.trajectory(n_flask)
    cases = [("flask", flask.grasp, wrenches)]
    rng = np.random.default_rng(seed)
    for i in range(n_random):
        grasp = random_grasp(4, rng, model="mixed")
        w, _ = random_wrenches(n_wrenches, rng)
        cases.append((f"random-{i}", grasp, w))
    return cases


def _measure(problem: Any, wrenches: np.ndarray
             ) -> tuple[list, np.ndarray, float, dict[str, dict[str, np.ndarray]]]:
    """Time one problem single and batch (:mod:`gripbench.harness.timing`'s timers).

    Returns the single solutions, their times, the batch's per-wrench time and, per mode,
    the per-wrench ``wall``, ``solver`` and ``verification`` seconds. One untimed
    ``solve`` and ``solve_many`` of the first wrench go first, so that first-call costs
    (a kernel's loading, a modelling layer's first canonicalization) are not in the times.
    """
    problem.solve(wrenches[0])
    problem.solve_many(wrenches[:1])
    with gc_paused():
        times, singles = time_single(problem, wrenches)
    with gc_paused():
        batch, many = time_batch(problem, wrenches)
    parts = {mode: {"wall": wall, "solver": solver_seconds(sols),
                    "verification": verification_seconds(sols)}
             for mode, wall, sols in (("single", times, singles), ("batch", batch, many))}
    return singles, times, float(batch[0]), parts


def _split_row(parts: list[dict[str, dict[str, np.ndarray]]]) -> dict[str, float]:
    """``wall/solver/overhead/verification_<mode>_us``: means over every wrench of ``parts``."""
    row: dict[str, float] = {}
    for mode in MODES:
        joined = {k: np.concatenate([p[mode][k] for p in parts]) if parts else np.array([])
                  for k in ("wall", "solver", "verification")}
        split = split_means(joined["wall"], joined["solver"], joined["verification"])
        row.update({f"{name.removesuffix('_us')}_{mode}_us": value
                    for name, value in split.items()})
    return row


def solver_matrix(
    quick: bool = False,
    J: int = 8,
    K: int = 2,
    seed: int = 2024,
    entries: Sequence[Method] | None = None,
    progress: Callable[[str], None] | None = None,
    n_flask: int | None = None,
    n_random: int | None = None,
    n_wrenches: int | None = None,
) -> pd.DataFrame:
    """Run the matrix and return one row per objective x formulation x backend x solver.

    Parameters
    ----------
    quick : bool
        Fewer wrenches and random grasps (seconds to a minute instead of minutes).
    J, K : int
        Resolution of the linearized formulations.
    seed : int
        Seed of the random grasps and wrenches.
    entries : sequence of Method, optional
        The combinations to run (:func:`matrix_entries` by default).
    progress : callable, optional
        Called with a short label before each combination.
    n_flask, n_random, n_wrenches : int, optional
        Flask wrenches, random grasps and wrenches per random grasp (4, 2, 3 when quick;
        20, 4, 10 otherwise).

    Returns
    -------
    pandas.DataFrame
        Columns ``objective, formulation, backend, solver, exact, problems, wrenches,
        success, sgm_single_us, sgm_batch_us, max_rel_error`` and, per mode (``single``,
        ``batch``), ``wall_<mode>_us``, ``solver_<mode>_us``, ``overhead_<mode>_us`` and
        ``verification_<mode>_us``: per-wrench means over every wrench of every problem
        (:func:`~gripbench.harness.solver_split.split_means`; solver plus overhead is the
        wall time, NaN where the backend reports no solver time).
    """
    return _run_matrix(quick, J, K, seed, entries, progress, n_flask, n_random,
                       n_wrenches)[0]


def _run_matrix(
    quick: bool, J: int, K: int, seed: int, entries: Sequence[Method] | None,
    progress: Callable[[str], None] | None, n_flask: int | None, n_random: int | None,
    n_wrenches: int | None,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Run the matrix: :func:`solver_matrix`'s table and the split by scenario and mode.

    The second table has one row per entry, scenario (``flask``, ``random``) and mode:
    ``objective, formulation, backend, solver, scenario, mode, wrenches, wall_us,
    solver_us, overhead_us, verification_us`` (per-wrench means).
    """
    entries = list(matrix_entries() if entries is None else entries)
    n_flask = (4 if quick else 20) if n_flask is None else n_flask
    n_random = (2 if quick else 4) if n_random is None else n_random
    n_wrenches = (3 if quick else 10) if n_wrenches is None else n_wrenches
    problems = _problems(n_flask, n_random, n_wrenches, seed)
    references: dict[tuple, list[float]] = {}
    rows, split_rows = [], []
    for entry in entries:
        if progress is not None:
            progress(f"{entry.objective} {entry.formulation}/{entry.backend}/{solver_name(entry)}")
        ref_form, ref_backend, ref_options = _reference(entry)
        solved = total = 0
        single_us, batch_us, errors = [], [], []
        parts: dict[str, list[dict[str, dict[str, np.ndarray]]]] = {}
        for name, grasp, wrenches in problems:
            key = (name, entry.objective, ref_form, ref_backend)
            if key not in references:
                ref = programs.compile(grasp, ref_form, ref_backend, J=J, K=K,
                                       objective=entry.objective, **ref_options)
                references[key] = [s.objective if s.found else np.nan
                                   for s in ref.solve_many(wrenches)]
            ref_values = np.asarray(references[key])
            problem = entry.compile(grasp, J, K)
            sols, times, batch, split = _measure(problem, wrenches)
            parts.setdefault(_scenario(name), []).append(split)
            single_us.append(float(np.mean(times)) * 1e6)
            batch_us.append(batch * 1e6)
            for sol, ref_value in zip(sols, ref_values):
                if not np.isfinite(ref_value):
                    continue
                total += 1
                if sol.found:
                    solved += 1
                    errors.append(abs(sol.objective - ref_value) / max(abs(ref_value), 1e-300))
        rows.append({
            "objective": entry.objective,
            "formulation": entry.formulation,
            "backend": entry.backend,
            "solver": solver_name(entry),
            "exact": entry.exact,
            "problems": len(problems),
            "wrenches": total,
            "success": solved / total if total else np.nan,
            "sgm_single_us": shifted_geometric_mean(single_us, SHIFT_US),
            "sgm_batch_us": shifted_geometric_mean(batch_us, SHIFT_US),
            "max_rel_error": max(errors) if errors else np.nan,
            **_split_row([p for group in parts.values() for p in group]),
        })
        head = {"objective": entry.objective, "formulation": entry.formulation,
                "backend": entry.backend, "solver": solver_name(entry)}
        for scenario, group in parts.items():
            row = _split_row(group)
            wrenches_in = int(sum(len(p["single"]["wall"]) for p in group))
            for mode in MODES:
                split_rows.append({**head, "scenario": scenario, "mode": mode,
                                   "wrenches": wrenches_in,
                                   **{f"{k}_us": row[f"{k}_{mode}_us"] for k in
                                      ("wall", "solver", "overhead", "verification")}})
    return pd.DataFrame(rows), pd.DataFrame(split_rows)


def _scenario(problem: str) -> str:
    """Return a matrix problem's scenario: ``flask``, or ``random`` for ``random-<i>``."""
    return problem.split("-", 1)[0]


def config(quick: bool) -> dict[str, Any]:
    """Return the report's settings (the plugins recorded: their backends are in the matrix).

    Kept small: the matrix runs every installed objective x formulation x solver. Beside
    it, the kept-OSQP comparison on the flask at J = 16, K = 4 along the whole 300-point
    trajectory (10 ms steps, the flask's default) and a 3000-point one (1 ms steps: 300
    wrenches in ten runs of 30 consecutive ones, spread over the period), and the kept
    DAQP model beside qpsolvers' DAQP along the same 300-point trajectory.
    """
    if quick:
        return with_plugins({
            "J": 6, "K": 1, "n_flask": 3, "n_random": 1, "n_wrenches": 3, "seed": 2024,
            "kept": [{"n_points": 300, "count": 6, "J": 8, "K": 2, "rounds": 1}],
            "kept_daqp": {"n_points": 12, "J": 8, "K": 2, "rounds": 1, "warmup": 2}})
    return with_plugins({
        "J": 8, "K": 2, "n_flask": 6, "n_random": 2, "n_wrenches": 4, "seed": 2024,
        "kept": [{"n_points": 300, "J": 16, "K": 4, "rounds": 1},
                 {"n_points": 3000, "count": 300, "windows": 10, "J": 16, "K": 4,
                  "rounds": 1}],
        "kept_daqp": {"n_points": 300, "J": 16, "K": 4, "rounds": 5, "warmup": 20}})


def run(config: dict[str, Any], out: Path) -> dict[str, pd.DataFrame]:
    """Run the study: the matrix, its split by scenario and mode, the kept-model comparisons.

    ``config`` is :func:`config`'s; ``gripbench matrix`` gives its own (``quick``, ``J``,
    ``K`` and the problem counts of :func:`solver_matrix`; ``kept`` empty without
    ``--kept-osqp``, no ``kept_daqp``): only the tables it ran are returned.
    """
    matrix, split = _run_matrix(bool(config.get("quick", False)), config["J"], config["K"],
                                config.get("seed", 2024), None, None, config.get("n_flask"),
                                config.get("n_random"), config.get("n_wrenches"))
    tables = {"solver_matrix": matrix, "solver_matrix_split": split}
    if config.get("kept"):
        from gripbench.studies.kept_osqp import kept_osqp_comparison

        tables["kept_osqp"] = pd.concat([kept_osqp_comparison(**case)
                                         for case in config["kept"]], ignore_index=True)
    if "kept_daqp" in config:
        from gripbench.studies.kept_daqp import kept_daqp_comparison

        tables["kept_daqp"] = kept_daqp_comparison(**config["kept_daqp"])
    return tables
