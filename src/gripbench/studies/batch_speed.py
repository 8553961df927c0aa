"""Side-by-side timing of the exact SOCP: the vectorized ``socp/batch`` against ``socp/clarabel``.

:func:`measure_batch_socp` times both backends on the same grasps and wrenches in one run,
like against like: ``solve_many`` over the whole batch (mode ``batch``) and one ``solve``
call per wrench (mode ``single``), with the timing protocol of
:mod:`gripbench.harness.timing` (warm-up, rotating order, collector paused; single solves
in blocks of 10 wrenches taking turns); the fastest of the timed rounds counts, so both see
the same machine load. Cases: the whirling flask with both soft-finger models, and seeded
random soft-finger grasps of growing size ``m`` (the per-wrench growth with ``m``). The two
models of one grasp share its wrenches and are timed in the same rounds, their four paths
taking turns, so that soft-linear against elliptical is measured side by side as well.
:func:`config` and :func:`run` are the ``batch_speed`` study (table ``batch_speed``), not
part of a whole report: ``gripbench batch-speed`` runs it (``--out DIR`` stores it as every
study is stored), as does ``gripbench report --only batch_speed``. Its section
(:mod:`gripbench.report.sections.batch_speed`) turns the table into one row per case and
mode with the ratio ``clarabel / batch`` (above 1: the batch backend is faster).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from gripbench.harness.solver_split import solver_seconds
from gripbench.harness.timing import Block, TimedPath, iter_path_blocks, measure
from gripbench.model.grasp import Grasp
from gripbench.programs import compile as compile_problem
from gripbench.scenarios import random_grasp, random_wrenches, whirling_flask

__all__ = ["BackendCase", "config", "default_cases", "grasp_groups", "measure_batch_socp",
           "run"]

BACKENDS = ("batch", "clarabel")
"""The two ``socp`` backends compared."""


@dataclass(frozen=True, eq=False)
class BackendCase:
    """A grasp and its wrenches, named for the table."""

    name: str
    model: str
    grasp: Grasp
    wrenches: np.ndarray


def default_cases(n_wrenches: int = 300, sizes: Sequence[int] = (3, 5, 10, 20, 50),
                  seed: int = 0) -> list[BackendCase]:
    """Build the flask (both models, its trajectory) and random grasps of ``sizes`` contacts.

    Random grasps come in both soft-finger models, with ``n_wrenches`` seeded wrenches each.
    """
    cases = []
    for model in ("linear", "elliptical"):
        flask = whirling_flask(model)
        _, wrenches = flask.trajectory(n_wrenches)
        cases.append(BackendCase(f"flask-{model}", model, flask.grasp, wrenches))
    for m in sizes:
        for model in ("linear", "elliptical"):
            rng = np.random.default_rng(seed + 1000 * m)
            grasp = random_grasp(m, rng, model=model)
            wrenches, _ = random_wrenches(n_wrenches, rng)
            cases.append(BackendCase(f"random-{m}-{model}", model, grasp, wrenches))
    return cases


def _kept(problem: Any) -> Callable[[], Any]:
    """Return a recipe that gives back an already compiled problem (compiled once)."""
    return lambda: problem


def _best_round(blocks: list[Block], name: str) -> tuple[float, list, float]:
    """Return one path's fastest round time per wrench, round 0's solutions, solver time.

    The solver time is the fastest round's mean ``Solution.solver_time`` per wrench (NaN
    where a solution has none).
    """
    mine = list(iter_path_blocks(blocks, name))
    per_round: dict[int, list[float]] = {}
    solver: dict[int, list[float]] = {}
    for block in mine:
        per_round.setdefault(block.round, []).extend(block.times.tolist())
        solver.setdefault(block.round, []).extend(solver_seconds(block.solutions).tolist())
    fastest = min(per_round, key=lambda r: float(np.mean(per_round[r])))
    best = float(np.mean(per_round[fastest]))
    sols = [s for block in mine if block.round == 0 for s in block.solutions]
    return best, sols, float(np.mean(solver[fastest]))


def grasp_groups(cases: Sequence[BackendCase]) -> list[list[BackendCase]]:
    """Group the cases that are one grasp in both soft-finger models, on the same wrenches.

    A case named ``<grasp>-<model>`` joins the other cases of ``<grasp>`` when their
    wrenches are equal (the flask's trajectory and the seeded random grasps are); any other
    case is a group of its own. Order is kept.
    """
    groups: dict[str, list[BackendCase]] = {}
    for case in cases:
        suffix = f"-{case.model}"
        key = case.name[:-len(suffix)] if case.name.endswith(suffix) else case.name
        group = groups.get(key)
        if group is not None and np.array_equal(group[0].wrenches, case.wrenches):
            group.append(case)
        else:
            groups[key if group is None else case.name] = [case]
    return list(groups.values())


def _path_name(case: BackendCase, backend: str) -> str:
    """Name the timed path of one case's backend."""
    return f"{case.name}:{backend}"


def measure_batch_socp(
    cases: Sequence[BackendCase] | None = None,
    *,
    repeats: int = 3,
    n_single: int = 30,
) -> pd.DataFrame:
    """Time ``socp/batch`` and ``socp/clarabel`` side by side.

    The cases of one grasp in both soft-finger models (:func:`grasp_groups`) are timed in
    the same rounds, their paths taking turns, so that soft-linear against elliptical is a
    side-by-side comparison too, not only each model's batch against Clarabel.

    Parameters
    ----------
    cases : sequence of BackendCase, optional
        :func:`default_cases` by default.
    repeats : int
        Repeats per case, backend and mode; the fastest counts.
    n_single : int
        Wrenches (the first ones of each case) timed one ``solve`` at a time.

    Returns
    -------
    pandas.DataFrame
        One row per case, mode and backend: ``case, model, m, mode, backend, n,
        time_per_wrench`` (seconds, the fastest repeat), ``solver_per_wrench`` (the same
        round's mean ``Solution.solver_time``) and ``overhead_per_wrench`` (the difference),
        ``found`` (solutions found),
        ``unbalanceable``, ``fallbacks`` (batch backend: wrenches solved by its Clarabel
        fallback), ``mean_iterations`` and ``max_rel_diff`` (largest relative difference
        of the optimum from Clarabel's over the wrenches both found).
    """
    cases = default_cases() if cases is None else cases
    rows = []
    for group in grasp_groups(cases):
        problems = {(case.name, b): compile_problem(case.grasp, "socp", b)
                    for case in group for b in BACKENDS}
        all_wrenches = group[0].wrenches
        for mode, wrenches, chunk in (("batch", all_wrenches, None),
                                      ("single", all_wrenches[:n_single], 10)):
            paths = [TimedPath(_path_name(case, b), mode, _kept(problems[case.name, b]))
                     for case in group for b in BACKENDS]
            blocks = measure(paths, wrenches, rounds=repeats, warmup=min(len(wrenches), 20),
                             chunk=chunk)
            for case in group:
                rows += _case_rows(case, mode, len(wrenches), blocks)
    return pd.DataFrame(rows)


def _case_rows(case: BackendCase, mode: str, n: int, blocks: list[Block]) -> list[dict]:
    """Return the table's rows of one case and mode (one per backend) from its blocks."""
    best: dict[str, float] = {}
    solver: dict[str, float] = {}
    sols: dict[str, list] = {}
    for b in BACKENDS:
        best[b], sols[b], solver[b] = _best_round(blocks, _path_name(case, b))
    ref = np.array([s.total_normal_force if s.found else np.nan for s in sols["clarabel"]])
    rows = []
    for b in BACKENDS:
        got = np.array([s.total_normal_force if s.found else np.nan for s in sols[b]])
        both = np.isfinite(got) & np.isfinite(ref)
        diff = np.abs(got[both] - ref[both]) / np.maximum(np.abs(ref[both]), 1e-300)
        rows.append({
            "case": case.name,
            "model": case.model,
            "m": case.grasp.m,
            "mode": mode,
            "backend": b,
            "n": n,
            "time_per_wrench": best[b],
            "solver_per_wrench": solver[b],
            "overhead_per_wrench": best[b] - solver[b],
            "found": sum(s.found for s in sols[b]),
            "unbalanceable": sum(s.status == "unbalanceable" for s in sols[b]),
            "fallbacks": sum(bool(s.extras.get("fallback", False)) for s in sols[b]),
            "mean_iterations": float(np.mean([s.iterations or 0 for s in sols[b]])),
            "max_rel_diff": float(diff.max()) if diff.size else float("nan"),
        })
    return rows


def config(quick: bool) -> dict[str, Any]:
    """Return the study's settings (quick: 60 wrenches, sizes 3 and 20, one repeat)."""
    if quick:
        return {"n_wrenches": 60, "sizes": [3, 20], "repeats": 1, "n_single": 10}
    return {"n_wrenches": 300, "sizes": [3, 5, 10, 20, 50], "repeats": 3, "n_single": 30}


def run(config: dict[str, Any], out: Path) -> dict[str, pd.DataFrame]:
    """Time both backends on the flask and the random grasps of ``config["sizes"]``."""
    cases = default_cases(int(config["n_wrenches"]), sizes=tuple(config["sizes"]))
    return {"batch_speed": measure_batch_socp(cases, repeats=int(config["repeats"]),
                                              n_single=int(config["n_single"]))}
