"""Every formulation and backend side by side on the whirling flask, in one process.

:func:`compare_on_flask` compiles every registered (formulation, backend) pair once per
soft-finger model and times the flask trajectory with the one timing method of
:mod:`gripbench.harness.timing` in mode ``single`` (one ``solve`` call per wrench): after a
one-wrench warm-up, every problem solves a wrench before the next wrench, the order of the
problems rotating from one wrench to the next, with the collector paused inside each timed
call, so that slow drifts of the machine fall on all of them alike.
:func:`summarize_comparison` reduces the tidy table to optima ranges and median per-wrench
solve times. :func:`run` is the report's ``comparison`` study (table ``flask_comparison``;
section :mod:`gripbench.report.sections.comparison`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from gripbench.harness.timing import TimedPath, measure
from gripbench.programs import backends, compile, formulations  # noqa: A004
from gripbench.scenarios import whirling_flask
from gripbench.studies.plugin_backends import with_plugins

__all__ = ["COLUMNS", "compare_on_flask", "config", "run", "summarize_comparison"]

COLUMNS = (
    "model",
    "index",
    "time",
    "formulation",
    "backend",
    "solver",
    "found",
    "status",
    "backend_status",
    "total_normal_force",
    "residual",
    "cone_violation",
    "build_time",
    "solve_time",
    "backend_solve_time",
    "iterations",
    "mode",
)
"""Columns of the table returned by :func:`compare_on_flask`."""


def _pairs(selected: list[tuple[str, str]] | None) -> list[tuple[str, str]]:
    if selected is not None:
        return list(selected)
    return [(f, b) for f in formulations() for b in backends(f)]


def compare_on_flask(
    J: int = 10,
    K: int = 1,
    n_points: int = 300,
    models: tuple[str, ...] = ("linear", "elliptical"),
    pairs: list[tuple[str, str]] | None = None,
    options: dict[tuple[str, str], dict[str, Any]] | None = None,
) -> pd.DataFrame:
    """Solve the flask trajectory with every formulation and backend, interleaved.

    Parameters
    ----------
    J, K : int
        Linearization resolution of the linearized formulations (LP, QP).
    n_points : int
        Wrenches over one period (both ends included), as
        :meth:`~gripbench.scenarios.flask.WhirlingFlask.trajectory`.
    models : tuple of str
        Soft-finger models to run (``"linear"``, ``"elliptical"``).
    pairs : list of (formulation, backend), optional
        What to run; every registered pair by default.
    options : dict, optional
        Extra compile options per pair, e.g. ``{("qp", "qpsolvers"): {"solver": "osqp"}}``.

    Returns
    -------
    pandas.DataFrame
        One row per model x wrench x (formulation, backend), with :data:`COLUMNS`. Times
        are seconds: ``solve_time`` is one ``solve`` call (mode ``single``, solve and
        verification), ``backend_solve_time`` the backend's own, ``build_time`` the
        per-grasp compile time.
    """
    options = options or {}
    chosen = _pairs(pairs)
    rows: list[dict[str, Any]] = []
    for model in models:
        flask = whirling_flask(model=model)
        times, wrenches = flask.trajectory(n_points=n_points)
        problems = [
            compile(flask.grasp, f, b, J=J, K=K, **options.get((f, b), {})) for f, b in chosen
        ]
        paths = [TimedPath(str(k), "single", (lambda p=p: p))  # type: ignore[misc]
                 for k, p in enumerate(problems)]
        for block in measure(paths, wrenches, rounds=1, warmup=1, chunk=1):
            idx = block.start
            sol = block.solutions[0]
            rows.append(
                {
                    "model": model,
                    "index": idx,
                    "time": float(times[idx]),
                    "formulation": sol.formulation,
                    "backend": sol.backend,
                    "solver": sol.solver,
                    "found": sol.found,
                    "status": sol.status.value,
                    "backend_status": sol.backend_status,
                    "total_normal_force": sol.total_normal_force,
                    "residual": sol.residual,
                    "cone_violation": sol.cone_violation,
                    "build_time": sol.build_time,
                    "solve_time": float(block.times[0]),
                    "backend_solve_time": sol.extras.get("backend_solve_time", np.nan),
                    "iterations": sol.iterations,
                    "mode": "single",
                }
            )
    frame = pd.DataFrame.from_records(rows, columns=list(COLUMNS))
    frame["backend_solve_time"] = frame["backend_solve_time"].astype(float)
    order = ["model", "formulation", "backend", "index"]
    return frame.sort_values(order, kind="stable").reset_index(drop=True)


def summarize_comparison(table: pd.DataFrame) -> pd.DataFrame:
    """Optima ranges and median per-wrench times of a :func:`compare_on_flask` table.

    Parameters
    ----------
    table : pandas.DataFrame
        As returned by :func:`compare_on_flask`.

    Returns
    -------
    pandas.DataFrame
        One row per (model, formulation, backend): ``n``, ``n_found``, ``min_total`` and
        ``max_total`` (range of the total normal force over found solutions, N),
        ``median_solve_time`` and ``median_backend_solve_time`` (seconds),
        ``build_time`` (seconds) and ``time_ratio`` (median solve time over the fastest
        pair's of the same model).
    """
    found = table["total_normal_force"].where(table["found"])
    work = table.assign(found_total=found)
    summary = (
        work.groupby(["model", "formulation", "backend"], sort=True)
        .agg(
            solver=("solver", "first"),
            mode=("mode", "first"),
            n=("index", "size"),
            n_found=("found", "sum"),
            min_total=("found_total", "min"),
            max_total=("found_total", "max"),
            median_solve_time=("solve_time", "median"),
            median_backend_solve_time=("backend_solve_time", "median"),
            build_time=("build_time", "first"),
        )
        .reset_index()
    )
    fastest = summary.groupby("model")["median_solve_time"].transform("min")
    summary["time_ratio"] = summary["median_solve_time"] / fastest
    return summary


def config(quick: bool) -> dict[str, Any]:
    """Return the study's settings (the plugins recorded: their backends are in the table)."""
    return with_plugins({"J": 10, "K": 1, "n_points": 12 if quick else 100})


def run(config: dict[str, Any], out: Path) -> dict[str, pd.DataFrame]:
    """Every formulation and backend side by side on the flask (one timing method)."""
    table = compare_on_flask(J=config["J"], K=config["K"], n_points=config["n_points"])
    return {"flask_comparison": summarize_comparison(table)}
