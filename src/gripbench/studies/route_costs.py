"""Where the fast polar LP's routes pay, measured: facet table, active set, ``auto``, exact.

:func:`route_costs` times ``solve_many`` (mode ``batch``) of ``polar_lp/fast`` with each
route forced (``facets``, ``active_set``) and with ``auto``, next to the exact paths
``socp/clarabel`` and ``socp/batch``, on the flask's ``J x K`` grid (a trajectory) and on
seeded random grasps of every contact type (random wrenches), with the one timing method
of :mod:`gripbench.harness.timing` (warm-up, rotating order, collector paused). Every
round compiles every path afresh (``fresh=True``), so that a route that learns (the active
set's basis pool) is timed from scratch, as a user's new problem runs, and the exact paths
keep no state either; compiling (the facet table's build included) is not timed, for any
path, and the build is recorded apart (``facet_build_s``).

It returns one row per case: the facet counts, the per-wrench medians (microseconds), the
route ``auto`` chose, the ratio of ``auto`` to the fastest exact path, and, where ``auto``
is slower than an exact path, why (``note``). The numbers behind
:data:`~gripbench.programs.fast_polar.backend.FACET_BUILD_COEF` come from this table's
``facet_build_s``. :func:`run` is the report's ``routes`` study (section
:mod:`gripbench.report.sections.routes`).
"""

from __future__ import annotations

import functools
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from gripbench.errors import GripbenchError
from gripbench.harness.timing import TimedPath, iter_path_blocks, measure
from gripbench.model.grasp import Grasp
from gripbench.programs import compile as compile_problem
from gripbench.programs.fast_polar.backend import PROBE_WARM, PROBE_WRENCHES, FastPolarLP
from gripbench.scenarios.flask import whirling_flask
from gripbench.scenarios.random_grasps import random_grasp
from gripbench.scenarios.random_grasps import random_wrenches as draw_wrenches

__all__ = ["RANDOM_CASES", "ROUTE_COLUMNS", "config", "route_costs", "run"]

ROUTE_COLUMNS = (
    "scenario", "model", "m", "J", "K", "n_primitives", "n_faces", "n_simplices", "facet_build_s",
    "auto_route", "facets_us", "active_set_us", "auto_us", "socp_clarabel_us",
    "socp_batch_us", "auto_over_exact", "auto_cpu_us", "exact_cpu_us",
    "auto_over_exact_cpu", "note",
)
"""Columns of :func:`route_costs`. Times are per-wrench medians of ``solve_many``: wall
time (``*_us``, the harness's), and the process's CPU time of the same calls
(``auto_cpu_us``; ``exact_cpu_us`` of the exact path with the least), which what other
processes take of a shared machine does not inflate."""

_EXACT = ("socp_clarabel_us", "socp_batch_us")


RANDOM_CASES: tuple[tuple[str, int, int, int], ...] = (
    ("elliptical", 10, 8, 2), ("elliptical", 6, 8, 2), ("elliptical", 4, 10, 4),
    ("hard", 10, 10, 1), ("mixed", 10, 8, 2),
)
"""Random grasps beyond the soft-linear ones of ``fingers``: ``(model, m, J, K)`` (the
benchmark suites' soft-elliptical ten fingers at J = 8, K = 2 first)."""


class _CpuTimed:
    """A compiled problem whose ``solve_many`` calls also record their process CPU time."""

    def __init__(self, problem: Any) -> None:
        self.problem = problem
        self.build_time = problem.build_time
        self.cpu: list[float] = []  # per-wrench seconds of each call

    @property
    def route(self) -> str:
        """The fast backend's route (see :attr:`FastPolarLP.route`)."""
        return str(self.problem.route)

    def solve_many(self, wrenches: np.ndarray) -> list:
        """Solve and record the process CPU seconds per wrench."""
        start = time.process_time()
        out = self.problem.solve_many(wrenches)
        self.cpu.append((time.process_time() - start) / max(len(wrenches), 1))
        return out


def _cpu_timed(*args: Any, **kwargs: Any) -> _CpuTimed:
    return _CpuTimed(compile_problem(*args, **kwargs))


def _case_row(scenario: str, model: str, grasp: Grasp, wrenches: np.ndarray, J: int, K: int,
              facet_max: int, rounds: int) -> dict:
    n_prim = grasp.n_primitives(J, K)
    row: dict = {"scenario": scenario, "model": model, "m": grasp.m, "J": J, "K": K,
                 "n_primitives": n_prim}
    methods = ["active_set", "auto"]
    note = ""
    if n_prim <= facet_max:
        try:
            table = FastPolarLP(grasp, J=J, K=K, method="facets")
            counts = table.facet_counts
            row.update(n_faces=counts["n_faces"], n_simplices=counts["n_simplices"],
                       facet_build_s=counts["facet_time"])
            methods.insert(0, "facets")
        except GripbenchError as exc:
            note = f"no facet table: {str(exc).splitlines()[0][:80]}"
    else:
        note = f"facet table not built: N = {n_prim} > {facet_max}"
    paths = [TimedPath(f"fast-{m}", "batch", functools.partial(
        _cpu_timed, grasp, "polar_lp", "fast", J=J, K=K, method=m)) for m in methods]
    paths += [TimedPath(f"socp-{b}", "batch", functools.partial(_cpu_timed, grasp, "socp", b))
              for b in ("clarabel", "batch")]
    blocks = measure(paths, wrenches, rounds=rounds, warmup=min(len(wrenches), 20), fresh=True)
    cpu: dict[str, float] = {}
    for path in paths:
        mine = list(iter_path_blocks(blocks, path.name))
        times = np.concatenate([b.times for b in mine])
        key = path.name.replace("fast-", "").replace("socp-", "socp_") + "_us"
        row[key] = float(np.median(times) * 1e6)
        cpu[key] = float(np.median([b.problem.cpu[-1] for b in mine]) * 1e6)
        if path.name == "fast-auto":
            row["auto_route"] = mine[0].problem.route
    exact = min(row[k] for k in _EXACT)
    row["auto_over_exact"] = row["auto_us"] / exact
    row["auto_cpu_us"] = cpu["auto_us"]
    row["exact_cpu_us"] = min(cpu[k] for k in _EXACT)
    row["auto_over_exact_cpu"] = row["auto_cpu_us"] / row["exact_cpu_us"]
    if row["auto_over_exact"] > 1.0:
        note = "; ".join(filter(None, (note, _why_slower(row))))
    row["note"] = note
    return row


def _why_slower(row: dict) -> str:
    """Say, from a case's row, why ``auto`` was slower than the fastest exact path."""
    best = min(_EXACT, key=lambda k: row[k])
    exact_name = best.removesuffix("_us").replace("socp_", "socp/")
    text = (f"auto ({row['auto_route']}) {row['auto_over_exact']:.2f}x {exact_name} "
            f"({row['auto_us']:.0f} against {row[best]:.0f} us)")
    forced: dict[str, float] = {}
    for key in ("facets", "active_set"):
        value = row.get(f"{key}_us")
        if value is not None and np.isfinite(value):
            forced[key] = float(value)
    faster = [k for k, v in forced.items() if v < row[best]]
    cpu = row.get("auto_over_exact_cpu", np.nan)
    if np.isfinite(cpu) and cpu < 1.0:  # in CPU time it won: other processes' load
        text += (f", but {cpu:.2f}x in CPU time ({row['auto_cpu_us']:.0f} against "
                 f"{row['exact_cpu_us']:.0f} us): the wall-time loss is the shared machine's "
                 "load on the shorter calls")
    if faster:
        fastest = min(faster, key=forced.__getitem__)
        return (f"{text}; {fastest} forced took {forced[fastest]:.0f} us: auto's "
                f"choice or its probe's cost ({PROBE_WARM + PROBE_WRENCHES} wrenches on both "
                "routes) lost it")
    costs = ", ".join(f"{k} {v:.0f} us" for k, v in forced.items())
    size = (f"N = {row['n_primitives']} columns per pivot" +
            (f", {int(row['n_faces'])} faces in the table" if np.isfinite(
                row.get("n_faces", np.nan)) else ""))
    return f"{text}; every fast route was slower here ({costs}; {size})"


def route_costs(
    flask_grid: Sequence[tuple[int, int]] = ((4, 1), (8, 1), (10, 1), (8, 2), (16, 1),
                                              (16, 2), (8, 4), (32, 1), (10, 4), (32, 4)),
    fingers: Sequence[int] = (3, 4, 6, 8, 10),
    random_cases: Sequence[tuple[str, int, int, int]] = RANDOM_CASES,
    n_wrenches: int = 100,
    facet_max: int = 300,
    rounds: int = 2,
    seed: int = 0,
) -> pd.DataFrame:
    """Per-wrench ``solve_many`` cost of each fast route and of the exact paths.

    Parameters
    ----------
    flask_grid : sequence of (J, K)
        Resolutions of the elliptical flask (its trajectory of ``n_wrenches`` points).
    fingers : sequence of int
        Finger counts of the seeded random soft-linear grasps (``J = 10, K = 1``,
        ``n_wrenches`` random wrenches each).
    random_cases : sequence of (model, m, J, K)
        Further seeded random grasps: contact model (``"linear"``, ``"elliptical"``,
        ``"hard"`` or ``"mixed"``, see :func:`gripbench.scenarios.random_grasp`), fingers
        and resolution.
    n_wrenches : int
    facet_max : int
        The forced facet route is built only up to this many primitive wrenches (beyond,
        Qhull's time in 6-D is the reason, recorded in ``note``).
    rounds : int
        Timed rounds (paths in rotating order).
    seed : int

    Returns
    -------
    DataFrame
        Columns :data:`ROUTE_COLUMNS`, one row per case.
    """
    rows = []
    flask = whirling_flask("elliptical")
    _, trajectory = flask.trajectory(n_points=n_wrenches)
    for J, K in flask_grid:
        rows.append(_case_row("flask", "elliptical", flask.grasp, trajectory, J, K, facet_max,
                              rounds))
    rng = np.random.default_rng(seed)
    cases: list[tuple[str, int, int, int]] = [("linear", m, 10, 1) for m in fingers]
    cases += [(str(c[0]), int(c[1]), int(c[2]), int(c[3])) for c in random_cases]
    for model, m, J, K in cases:
        grasp = random_grasp(m, rng, model=model)
        wrenches, _ = draw_wrenches(n_wrenches, rng)
        rows.append(_case_row("random", model, grasp, wrenches, J, K, facet_max, rounds))
    return pd.DataFrame(rows, columns=list(ROUTE_COLUMNS))


def config(quick: bool) -> dict[str, Any]:
    """Return the study's settings: the flask's ``(J, K)`` grid, finger counts, random cases."""
    if quick:
        return {"flask_grid": [[4, 1], [10, 1]], "fingers": [3],
                "random_cases": [["elliptical", 4, 8, 2]], "n_wrenches": 20, "rounds": 1}
    return {"flask_grid": [[4, 1], [8, 1], [10, 1], [8, 2], [16, 1], [16, 2], [8, 4],
                           [32, 1], [10, 4], [32, 4]],
            "fingers": [3, 4, 6, 8, 10],
            "random_cases": [["elliptical", 10, 8, 2], ["elliptical", 6, 8, 2],
                             ["elliptical", 4, 10, 4], ["hard", 10, 10, 1],
                             ["mixed", 10, 8, 2]],
            "n_wrenches": 300, "rounds": 1}


def run(config: dict[str, Any], out: Path) -> dict[str, pd.DataFrame]:
    """Each route of polar_lp/fast (forced and ``auto``) against the exact batch paths."""
    from gripbench.harness.progress import bar

    grid = [tuple(jk) for jk in config["flask_grid"]]
    with bar(1, "routes") as steps:
        cases = [tuple(c) for c in config.get("random_cases", [])]
        table = route_costs(flask_grid=grid, fingers=config["fingers"], random_cases=cases,
                            n_wrenches=config["n_wrenches"], rounds=config["rounds"])
        steps.update(1)
    return {"route_costs": table}
