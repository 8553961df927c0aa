"""The speed study: does the linearized DFD earn its place against the exact SOCP?

Every path is timed through gripbench's own API, so that each per-wrench time includes the
same input validation, verification (exact cones, equilibrium) and :class:`Solution`
construction:

* ``polar_lp/fast solve_many``: :mod:`gripbench.programs.fast_polar` on the whole
  trajectory at once; its per-wrench time is the batch wall time over ``n``.
* ``polar_lp/fast solve``: the same backend, one ``solve`` call per wrench.
* ``polar_lp/highs``, ``primal_lp/highs``: the paper's polar LP and the primal LP on kept
  HiGHS models (per wrench only the cost or the right-hand side changes).
* ``socp/clarabel``: the exact SOCP on a kept Clarabel solver, only ``b`` updated.
  ``socp/clarabel (solver call)`` is the same run's ``update`` + ``solve`` time alone,
  without gripbench's verification, the strictest yardstick.

:func:`flask_speed_ratio` measures them side by side in one process: after one untimed
warm-up pass, each of ``repeats`` rounds compiles every path afresh (its build time is
recorded apart) and solves the whole trajectory, the paths taking turns in a rotating
order. As in :mod:`timeit`, the garbage collector is run before and paused during each
timed trajectory, so that no path is charged for a collection of the others' garbage.
The headline ratio is ``median(socp/clarabel) / median(polar_lp/fast solve_many)`` over
all per-wrench times. Optima of the linearized paths are checked against the primal
LP's in the same run (largest relative difference).

:func:`scaling_study` repeats the measurement over the number of fingers ``m`` (seeded
random soft-finger grasps, ``J = 10, K = 1``, a smooth random wrench trajectory) and over
the resolution ``(J, K)`` of the elliptical flask, fits log-log growth exponents of the
per-wrench median against ``m`` and against the number of primitive wrenches
``N = sum_i l_i`` (the paper's ``O(m l)``), and compares the two routes of the fast
backend (facet table vs active set) to find their crossover.

Run ``python -m gripbench.speed`` (``--quick`` for a short run, ``--scaling`` for the
scaling tables, ``--out DIR`` to write ``speed.md`` and the plots).
"""

from __future__ import annotations

import argparse
import functools
import gc
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .errors import GripbenchError
from .grasp import Grasp
from .markdown import markdown_table, title
from .programs import compile as compile_problem
from .scenarios.flask import whirling_flask
from .scenarios.random_grasps import random_grasp

__all__ = [
    "FAST_MANY",
    "PATHS",
    "SCALING_PATHS",
    "ScalingResult",
    "TimedPath",
    "default_results",
    "fit_exponent",
    "flask_speed_ratio",
    "format_flask",
    "main",
    "measure_paths",
    "report_scaling",
    "scaling_study",
    "smooth_wrenches",
    "speed_markdown",
    "speed_plots",
    "summarize",
]

FAST_MANY = "polar_lp/fast solve_many"
FAST_ONE = "polar_lp/fast solve"
CLARABEL = "socp/clarabel"
CLARABEL_CALL = "socp/clarabel (solver call)"
PRIMAL = "primal_lp/highs"


@dataclass(frozen=True)
class TimedPath:
    """One timed path: a formulation and backend, and how wrenches are fed to it."""

    name: str
    formulation: str
    backend: str
    batch: bool  # True: one solve_many call; False: one solve call per wrench
    options: tuple[tuple[str, Any], ...] = ()


PATHS: tuple[TimedPath, ...] = (
    TimedPath(FAST_MANY, "polar_lp", "fast", True),
    TimedPath(FAST_ONE, "polar_lp", "fast", False),
    TimedPath("polar_lp/highs", "polar_lp", "highs", False),
    TimedPath(PRIMAL, "primal_lp", "highs", False),
    TimedPath(CLARABEL, "socp", "clarabel", False),
)
"""The paths of the flask comparison."""


def _run_path(path: TimedPath, grasp: Grasp, wrenches: np.ndarray, J: int, K: int) -> dict:
    """Compile afresh, solve the whole trajectory; per-wrench times and optima."""
    problem = compile_problem(grasp, path.formulation, path.backend, J=J, K=K,
                              **dict(path.options))
    if path.batch:
        sols = problem.solve_many(wrenches)
    else:
        sols = [problem.solve(w) for w in wrenches]
    out = {
        "build_time": problem.build_time,
        "time": np.array([s.solve_time for s in sols]),
        "objective": np.array([s.total_normal_force for s in sols]),
        "found": np.array([s.found for s in sols]),
        "route": getattr(problem, "route", ""),
        "problem": problem,
    }
    if path.name == CLARABEL or path.formulation == "socp":
        out["solver_call"] = np.array([s.extras.get("backend_solve_time", np.nan)
                                       for s in sols])
    return out


def measure_paths(
    grasp: Grasp,
    wrenches: np.ndarray,
    *,
    J: int = 10,
    K: int = 1,
    repeats: int = 5,
    paths: Sequence[TimedPath] = PATHS,
    warmup: bool = True,
) -> pd.DataFrame:
    """Per-wrench times of several paths, interleaved, in this process.

    Parameters
    ----------
    grasp : Grasp
    wrenches : ndarray, shape (n, 6)
    J, K : int
        Linearization resolution for the linearized paths.
    repeats : int
        Timed rounds; each compiles every path afresh and solves all wrenches, the paths
        taking turns in a rotating order.
    paths : sequence of TimedPath
    warmup : bool
        One untimed round first (imports, caches, first-call costs).

    Returns
    -------
    pandas.DataFrame
        Long format, one row per (path, round, wrench): ``path``, ``round``, ``wrench``,
        ``time_s``, ``objective``, ``found``, ``build_s``, ``route``; ``socp`` paths add a
        ``... (solver call)`` row set with the backend's own solve time.
    """
    n = len(wrenches)
    frames: list[pd.DataFrame] = []
    rounds = range(-1 if warmup else 0, int(repeats))
    for r in rounds:
        shift = r % max(len(paths), 1)
        for path in paths[shift:] + paths[:shift]:
            gc.collect()
            gc.disable()  # as timeit does: no collector pauses inside a timed run
            try:
                res = _run_path(path, grasp, wrenches, J, K)
            finally:
                gc.enable()
            if r < 0:
                continue
            series = [(path.name, res["time"])]
            if "solver_call" in res:
                series.append((f"{path.name} (solver call)", res["solver_call"]))
            for name, times in series:
                frames.append(pd.DataFrame({
                    "path": name, "round": r, "wrench": np.arange(n), "time_s": times,
                    "objective": res["objective"], "found": res["found"],
                    "build_s": res["build_time"], "route": res["route"],
                }))
    return pd.concat(frames, ignore_index=True)


def summarize(samples: pd.DataFrame, reference: str = PRIMAL,
              baseline: str = CLARABEL) -> pd.DataFrame:
    """Per-path medians (microseconds), optimum agreement and speed-up over ``baseline``.

    ``max_rel_diff`` compares each linearized path's optima with ``reference``'s (the
    primal LP) wrench by wrench; ``speedup`` is ``median(baseline) / median(path)``.
    """
    ref = samples[(samples.path == reference) & (samples["round"] == samples["round"].min())]
    ref_obj = ref.set_index("wrench")["objective"]
    rows = []
    for name, grp in samples.groupby("path", sort=False):
        t = grp.time_s.to_numpy() * 1e6
        first = grp[grp["round"] == grp["round"].min()].set_index("wrench")["objective"]
        linear = not name.startswith("socp")
        rel = (np.abs(first - ref_obj) / np.maximum(np.abs(ref_obj), 1e-300)).max() \
            if linear and len(ref_obj) else np.nan
        rows.append({
            "path": name,
            "median_us": float(np.median(t)),
            "q25_us": float(np.percentile(t, 25)),
            "q75_us": float(np.percentile(t, 75)),
            "n_samples": int(t.size),
            "all_found": bool(grp.found.all()),
            "max_rel_diff": float(rel),
            "build_ms": float(grp.build_s.median() * 1e3),
            "route": str(grp.route.iloc[0]),
        })
    table = pd.DataFrame(rows)
    if baseline in set(table.path):
        base = float(table.loc[table.path == baseline, "median_us"].iloc[0])
        table["speedup"] = base / table.median_us
    else:
        table["speedup"] = np.nan
    return table


def flask_speed_ratio(
    n_points: int = 300,
    J: int = 10,
    K: int = 1,
    repeats: int = 5,
    model: str = "linear",
    verbose: bool = False,
) -> pd.DataFrame:
    """The flask comparison: per-wrench medians of every path and the headline ratio.

    Parameters
    ----------
    n_points : int
        Wrenches over one period of the whirling flask.
    J, K : int
    repeats : int
        Timed rounds (see :func:`measure_paths`).
    model : {"linear", "elliptical"}
        Soft-finger model of the flask.
    verbose : bool
        Print the table and the ratio.

    Returns
    -------
    pandas.DataFrame
        :func:`summarize`'s table. ``attrs`` holds ``ratio`` (median Clarabel SOCP over
        median fast ``solve_many``), ``ratio_single`` (over fast ``solve``),
        ``ratio_solver_call`` (Clarabel's bare solver call over fast ``solve_many``),
        ``route`` and ``facet_counts`` of the fast backend, and the set-up.
    """
    flask = whirling_flask(model)
    _, wrenches = flask.trajectory(n_points=n_points)
    samples = measure_paths(flask.grasp, wrenches, J=J, K=K, repeats=repeats)
    table = summarize(samples)
    med = dict(zip(table.path, table.median_us))
    fast = compile_problem(flask.grasp, "polar_lp", "fast", J=J, K=K)
    table.attrs.update(
        ratio=med.get(CLARABEL, np.nan) / med[FAST_MANY],
        ratio_single=med.get(CLARABEL, np.nan) / med[FAST_ONE],
        ratio_solver_call=med.get(CLARABEL_CALL, np.nan) / med[FAST_MANY],
        route=fast.route, facet_counts=fast.facet_counts,
        setup=f"whirling flask ({model}), m = 3, J = {J}, K = {K}, {n_points} wrenches, "
              f"{repeats} rounds",
    )
    if verbose:
        print(format_flask(table))
    return table


def format_flask(table: pd.DataFrame) -> str:
    """Plain-text lines: the per-path medians and the ratios."""
    a = table.attrs
    lines = [f"Per-wrench medians: {a.get('setup', '')}"]
    width = max(len(p) for p in table.path)
    for row in table.itertuples():
        lines.append(f"  {row.path:<{width}}  {row.median_us:10.2f} us  "
                     f"(IQR {row.q25_us:.2f}-{row.q75_us:.2f})  found={row.all_found}  "
                     f"max rel diff vs primal LP {row.max_rel_diff:.1e}")
    fc = a.get("facet_counts", {})
    lines.append(f"fast route: {a.get('route')} ({fc.get('n_faces')} faces, "
                 f"{fc.get('n_simplices')} simplices, {fc.get('n_primitives')} primitive "
                 "wrenches)")
    lines.append(f"ratio socp/clarabel / polar_lp/fast solve_many = {a.get('ratio', np.nan):.1f}")
    lines.append(f"ratio socp/clarabel / polar_lp/fast solve      = "
                 f"{a.get('ratio_single', np.nan):.1f}")
    lines.append(f"ratio clarabel solver call / fast solve_many   = "
                 f"{a.get('ratio_solver_call', np.nan):.1f}")
    return "\n".join(lines)


# ---------------------------------------------------------------------------- scaling


def smooth_wrenches(n: int, rng: np.random.Generator, radius: float = 1.0,
                    harmonics: int = 2) -> np.ndarray:
    """A smooth closed trajectory of external wrenches (n, 6), like a periodic motion.

    ``w(t) = c_0 + sum_k a_k cos(k t) + b_k sin(k t)`` over one period, with standard
    normal coefficients (torques times ``radius``).
    """
    t = np.linspace(0.0, 2 * np.pi, int(n), endpoint=False)
    scale = np.r_[np.ones(3), np.full(3, radius)]
    coef = rng.standard_normal((2 * harmonics + 1, 6)) * scale
    basis = [np.ones_like(t)]
    for k in range(1, harmonics + 1):
        basis += [np.cos(k * t), np.sin(k * t)]
    return np.column_stack(basis) @ coef


def fit_exponent(sizes: Sequence[float], times: Sequence[float]) -> tuple[float, float]:
    """Least-squares slope of ``log(time)`` on ``log(size)`` and its R^2."""
    x, y = np.log(np.asarray(sizes, float)), np.log(np.asarray(times, float))
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if x.size < 2 or np.ptp(x) == 0:
        return float("nan"), float("nan")
    slope, intercept = np.polyfit(x, y, 1)
    resid = y - (slope * x + intercept)
    ss = float(((y - y.mean()) ** 2).sum())
    return float(slope), float(1 - (resid ** 2).sum() / ss) if ss > 0 else float("nan")


SCALING_POINTS = 100
"""Wrenches per trajectory in the report's scaling study."""
SCALING_ROUNDS = 3
"""Timed rounds per size: a batch path gives one time per round, so three make its median
robust to one disturbed round."""

FACETS_MANY = "polar_lp/fast facets"
ACTIVE_MANY = "polar_lp/fast active_set"

SCALING_PATHS: tuple[TimedPath, ...] = (
    TimedPath(FACETS_MANY, "polar_lp", "fast", True, (("method", "facets"),)),
    TimedPath(ACTIVE_MANY, "polar_lp", "fast", True, (("method", "active_set"),)),
    TimedPath(FAST_ONE, "polar_lp", "fast", False),
    TimedPath("polar_lp/highs", "polar_lp", "highs", False),
    TimedPath(PRIMAL, "primal_lp", "highs", False),
    TimedPath(CLARABEL, "socp", "clarabel", False),
)
"""Paths of the scaling study; the facet route only up to ``facet_max`` primitives."""


@dataclass
class ScalingResult:
    """Tables of :func:`scaling_study`.

    Attributes
    ----------
    fingers : DataFrame
        One row per (m, path): ``m``, ``n_primitives``, summary columns.
    resolution : DataFrame
        One row per (J, K, path): ``J``, ``K``, ``n_primitives``, summary columns.
    fits : DataFrame
        Growth exponents: ``path``, ``study``, ``variable``, ``exponent``, ``r2``, ``points``.
    routes : DataFrame
        Facet table vs active set per size: per-wrench medians, build times, facet counts.
    crossover : dict
        ``n_primitives`` from which the active set is faster per wrench, and notes.
    """

    fingers: pd.DataFrame
    resolution: pd.DataFrame
    fits: pd.DataFrame
    routes: pd.DataFrame
    crossover: dict


def _facet_counts(grasp: Grasp, J: int, K: int) -> dict:
    """Facet statistics of the fast backend's facet route (or why there are none)."""
    try:
        return compile_problem(grasp, "polar_lp", "fast", J=J, K=K,
                               method="facets").facet_counts
    except GripbenchError as exc:  # Qhull trouble is a finding, not a crash of the study
        return {"facet_error": str(exc).splitlines()[0][:120]}


def _summaries(grasp: Grasp, wrenches: np.ndarray, J: int, K: int, repeats: int,
               facet_max: int, count_max: int) -> tuple[pd.DataFrame, dict]:
    n_prim = grasp.n_primitives(J, K)
    if n_prim <= count_max:
        counts = _facet_counts(grasp, J, K)
    else:
        counts = {"facet_error": f"not enumerated: N > {count_max}"}
    run_facets = n_prim <= facet_max and counts.get("n_faces") is not None
    if counts.get("n_faces") is not None and not run_facets:
        counts["facet_error"] = f"route not timed: N > {facet_max}"
    paths = [p for p in SCALING_PATHS if p.name != FACETS_MANY or run_facets]
    samples = measure_paths(grasp, wrenches, J=J, K=K, repeats=repeats, paths=paths,
                            warmup=False)
    table = summarize(samples)
    table.insert(0, "n_primitives", n_prim)
    return table, counts


def scaling_study(
    ms: Sequence[int] = (3, 5, 10, 20, 50),
    Js: Sequence[int] = (4, 8, 16, 32),
    Ks: Sequence[int] = (1, 2, 4, 8),
    n_points: int = 100,
    repeats: int = 1,
    facet_max: int = 200,
    count_max: int = 400,
    seed: int = 0,
) -> ScalingResult:
    """Per-wrench time of every path against ``m`` and against ``(J, K)``, with fits.

    Parameters
    ----------
    ms : sequence of int
        Finger counts of the seeded random soft-linear grasps (``J = 10, K = 1``).
    Js, Ks : sequence of int
        Resolutions of the elliptical flask (its soft-linear model ignores ``K``).
    n_points : int
        Wrenches per trajectory.
    repeats : int
        Timed rounds per size.
    facet_max : int
        Largest number of primitive wrenches for which the facet route is timed (Qhull's
        time and the facet count explode beyond).
    count_max : int
        Largest number of primitive wrenches for which the facets are still counted.
    seed : int

    Returns
    -------
    ScalingResult
    """
    finger_rows, route_rows = [], []
    for m in ms:
        rng = np.random.default_rng([seed, m])
        grasp = random_grasp(int(m), rng, "linear")
        wrenches = smooth_wrenches(n_points, rng)
        table, counts = _summaries(grasp, wrenches, 10, 1, repeats, facet_max, count_max)
        table.insert(0, "m", m)
        finger_rows.append(table)
        route_rows.append(_route_row(table, counts, study="fingers", m=m, J=10, K=1))
    flask = whirling_flask("elliptical")
    _, wrenches = flask.trajectory(n_points=n_points)
    res_rows = []
    for J in Js:
        for K in Ks:
            table, counts = _summaries(flask.grasp, wrenches, J, K, repeats, facet_max,
                                       count_max)
            table.insert(0, "K", K)
            table.insert(0, "J", J)
            res_rows.append(table)
            route_rows.append(_route_row(table, counts, study="resolution", m=3, J=J, K=K))
    fingers = pd.concat(finger_rows, ignore_index=True)
    resolution = pd.concat(res_rows, ignore_index=True)
    fits = _fits(fingers, resolution)
    routes = pd.DataFrame(route_rows)
    return ScalingResult(fingers, resolution, fits, routes, _crossover(routes, n_points))


def _route_row(table: pd.DataFrame, counts: dict, **key: Any) -> dict:
    med = dict(zip(table.path, table.median_us))
    build = dict(zip(table.path, table.build_ms))
    auto = table.loc[table.path == FAST_ONE, "route"]
    f_us, a_us = med.get(FACETS_MANY, np.nan), med.get(ACTIVE_MANY, np.nan)
    f_ms, a_ms = build.get(FACETS_MANY, np.nan), build.get(ACTIVE_MANY, np.nan)
    # wrenches after which the facet table's extra build time has paid for itself
    break_even = (f_ms - a_ms) * 1e3 / (a_us - f_us) if a_us > f_us else np.nan
    return {
        **key,
        "n_primitives": int(table.n_primitives.iloc[0]),
        "facets_us": f_us,
        "active_set_us": a_us,
        "facets_build_ms": f_ms,
        "active_set_build_ms": a_ms,
        "break_even_wrenches": max(break_even, 0.0) if np.isfinite(break_even) else np.nan,
        "auto_route": auto.iloc[0] if len(auto) else "",
        "n_faces": counts.get("n_faces"),
        "n_simplices": counts.get("n_simplices"),
        "max_face_size": counts.get("max_face_size"),
        "facet_note": counts.get("facet_error", "") or "",
    }


def _fits(fingers: pd.DataFrame, resolution: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for study, frame, var in (("fingers (J=10, K=1)", fingers, "m"),
                              ("resolution (flask)", resolution, "n_primitives")):
        for path, grp in frame.groupby("path", sort=False):
            grp = grp.sort_values(var)
            slope, r2 = fit_exponent(grp[var], grp.median_us)
            rows.append({"path": path, "study": study, "variable": var, "exponent": slope,
                         "r2": r2, "points": len(grp),
                         "range": f"{grp[var].min()}-{grp[var].max()}"})
    return pd.DataFrame(rows)


def _crossover(routes: pd.DataFrame, n_points: int) -> dict:
    both = routes.dropna(subset=["facets_us", "active_set_us"]).sort_values("n_primitives")
    faster = both[both.active_set_us < both.facets_us]
    slower = both[both.active_set_us >= both.facets_us]
    total_f = both.facets_build_ms * 1e3 + n_points * both.facets_us
    total_a = both.active_set_build_ms * 1e3 + n_points * both.active_set_us
    cheaper = both[total_f <= total_a]
    return {
        "sizes_compared": len(both),
        "active_set_faster_from": int(faster.n_primitives.min()) if len(faster) else None,
        "facets_faster_up_to": int(slower.n_primitives.max()) if len(slower) else None,
        "facets_cheaper_incl_build_up_to": int(cheaper.n_primitives.max())
        if len(cheaper) else None,
        "n_points": n_points,
        "note": "per-wrench medians of solve_many on freshly compiled problems (the active "
                "set learns its bases along the trajectory); 'incl. build' adds each route's "
                "build time to one trajectory of n_points wrenches",
    }


# ------------------------------------------------------------------------ report output


def report_scaling(quick: bool = False) -> ScalingResult:
    """The report's scaling study: the full grids, or a small one with ``quick``."""
    if quick:
        return scaling_study(ms=(3, 10), Js=(4, 8), Ks=(1, 2), n_points=30)
    return scaling_study(n_points=SCALING_POINTS, repeats=SCALING_ROUNDS)


@functools.lru_cache(maxsize=2)
def default_results(quick: bool = False) -> tuple[pd.DataFrame, ScalingResult]:
    """The report's study (cached per ``quick``): the flask ratio and the scaling study.

    ``quick=False`` takes about a minute on two cores; ``quick=True`` a few seconds.
    """
    if quick:
        flask = flask_speed_ratio(n_points=100, repeats=2)
    else:
        flask = flask_speed_ratio(n_points=300, repeats=5)
    return flask, report_scaling(quick)


def speed_markdown(
    flask: pd.DataFrame | None = None,
    scaling: ScalingResult | None = None,
    *,
    quick: bool = False,
) -> str:
    """The speed section of the report: Markdown tables, each under a one-line title.

    Runs :func:`default_results` for whatever is not given.
    """
    if flask is None or scaling is None:
        dflask, dscaling = default_results(quick)
        flask = dflask if flask is None else flask
        scaling = dscaling if scaling is None else scaling
    a = flask.attrs
    fc = a.get("facet_counts", {})
    cols = ["path", "median_us", "q25_us", "q75_us", "speedup", "all_found", "max_rel_diff",
            "build_ms", "route"]
    parts = [
        "## Speed: the fast linearized DFD against the exact SOCP", "",
        "Command: `python -m gripbench.speed` (add `--scaling` for the tables below).", "",
        title(f"Per-wrench time on the flask ({a.get('setup', '')}), microseconds; speedup "
               "= median socp/clarabel / median of the path"),
        markdown_table(flask[cols]), "",
        f"Ratio socp/clarabel over polar_lp/fast solve_many: **{a.get('ratio', np.nan):.1f}**; "
        f"over polar_lp/fast solve: {a.get('ratio_single', np.nan):.1f}; Clarabel's bare "
        f"solver call over fast solve_many: {a.get('ratio_solver_call', np.nan):.1f}. "
        f"Fast route: {a.get('route')} ({fc.get('n_faces')} faces of conv(W) from "
        f"{fc.get('n_simplices')} Qhull simplices, largest face {fc.get('max_face_size')} "
        f"primitive wrenches). solve_many times are the batch wall time over n.", "",
    ]
    fcols = ["m", "n_primitives", "path", "median_us", "speedup", "all_found", "max_rel_diff",
             "build_ms"]
    parts += [title("Per-wrench time (us) against the number of fingers m (random soft-linear "
                     "grasps, J = 10, K = 1, smooth trajectory)"),
              markdown_table(scaling.fingers[fcols]), ""]
    rcols = ["J", "K", "n_primitives", "path", "median_us", "speedup", "all_found",
             "max_rel_diff", "build_ms"]
    parts += [title("Per-wrench time (us) against J and K (flask, soft-elliptical)"),
              markdown_table(scaling.resolution[rcols]), ""]
    parts += [title("Growth exponents: least-squares slope of log(median time) on log(m) or "
                     "log(N), N = number of primitive wrenches (the paper claims O(m l))"),
              markdown_table(scaling.fits, ".2f"), ""]
    rt = scaling.routes[["study", "m", "J", "K", "n_primitives", "facets_us", "active_set_us",
                         "facets_build_ms", "active_set_build_ms", "break_even_wrenches",
                         "auto_route", "n_faces", "n_simplices", "max_face_size",
                         "facet_note"]]
    co = scaling.crossover
    parts += [title("Fast backend routes: facet table vs active set (per-wrench us, build ms, "
                     "facet counts)"),
              markdown_table(rt), "",
              _crossover_sentence(co),
              "break_even_wrenches: wrenches after which the facet table's longer build has "
              "paid for itself."]
    return "\n".join(parts)


def _crossover_sentence(co: dict[str, Any]) -> str:
    """The crossover of the two fast routes in words (sizes where none was timed say so)."""
    faster = co.get("active_set_faster_from")
    per_wrench = (
        f"per wrench, the active set is faster from N = {faster} primitive wrenches"
        if faster is not None
        else "per wrench, the facet table is faster at every size where both were timed"
    )
    upto = co.get("facets_faster_up_to")
    if upto is not None:
        per_wrench += f" (facet table faster up to N = {upto})"
    cheaper = co.get("facets_cheaper_incl_build_up_to")
    incl = (f"the facet table is cheaper up to N = {cheaper}" if cheaper is not None
            else "the active set is cheaper at every size")
    return (f"Crossover: {per_wrench}; counting the build time into one trajectory of "
            f"{co.get('n_points')} wrenches, {incl} ({co.get('note')}). ")


def speed_plots(
    out_dir: str | Path,
    flask: pd.DataFrame | None = None,
    scaling: ScalingResult | None = None,
    *,
    quick: bool = False,
) -> list[Path]:
    """PNG plots of the study in ``out_dir`` (matplotlib Agg); returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if flask is None or scaling is None:
        dflask, dscaling = default_results(quick)
        flask = dflask if flask is None else flask
        scaling = dscaling if scaling is None else scaling
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths: list[Path] = []

    fig, ax = plt.subplots(figsize=(7, 3.2))
    order = flask.sort_values("median_us")
    err = np.vstack([order.median_us - order.q25_us, order.q75_us - order.median_us])
    ax.barh(order.path, order.median_us, xerr=err, color="tab:blue")
    ax.set_xscale("log")
    ax.set_xlabel("per-wrench time (us, median and IQR)")
    ax.set_title(f"Flask: ratio Clarabel / fast solve_many = {flask.attrs.get('ratio', 0):.1f}")
    fig.tight_layout()
    paths.append(_save(fig, out / "speed_flask.png"))

    for frame, var, name, label in (
        (scaling.fingers, "m", "speed_vs_fingers.png", "fingers m (J = 10, K = 1)"),
        (scaling.resolution, "n_primitives", "speed_vs_primitives.png",
         "primitive wrenches N (flask, J x K grid)"),
    ):
        fig, ax = plt.subplots(figsize=(6.5, 4))
        for path, grp in frame.groupby("path", sort=False):
            grp = grp.groupby(var, as_index=False).median_us.median().sort_values(var)
            ax.plot(grp[var], grp.median_us, marker="o", label=path)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(label)
        ax.set_ylabel("per-wrench time (us, median)")
        ax.legend(fontsize=7)
        ax.grid(True, which="both", alpha=0.3)
        fig.tight_layout()
        paths.append(_save(fig, out / name))
    return paths


def _save(fig: Any, path: Path) -> Path:
    import matplotlib.pyplot as plt

    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# -------------------------------------------------------------------------------- CLI


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m gripbench.speed``: print the flask medians and the ratio."""
    parser = argparse.ArgumentParser(prog="python -m gripbench.speed", description=__doc__
                                     .split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="short run (CI)")
    parser.add_argument("--n-points", type=int, default=None, help="flask wrenches (300)")
    parser.add_argument("--repeats", type=int, default=None, help="timed rounds (5)")
    parser.add_argument("-J", type=int, default=10)
    parser.add_argument("-K", type=int, default=1)
    parser.add_argument("--model", choices=("linear", "elliptical"), default="linear")
    parser.add_argument("--scaling", action="store_true", help="also the scaling study")
    parser.add_argument("--out", type=Path, default=None,
                        help="write speed.md and the plots here")
    argv = list(argv) if argv is not None else None
    if argv and argv[0] == "--":  # ``gripbench speed -- --quick`` passes the separator on
        argv = argv[1:]
    args = parser.parse_args(argv)
    n_points = args.n_points or (100 if args.quick else 300)
    repeats = args.repeats or (2 if args.quick else 5)
    start = time.perf_counter()
    flask = flask_speed_ratio(n_points=n_points, J=args.J, K=args.K, repeats=repeats,
                              model=args.model)
    print(format_flask(flask))
    scaling = None
    if args.scaling or args.out is not None:
        scaling = report_scaling(args.quick)
        print()
        print(markdown_table(scaling.fits, ".2f"))
        print(scaling.crossover)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "speed.md").write_text(speed_markdown(flask, scaling) + "\n")
        for p in speed_plots(args.out, flask, scaling):
            print(f"wrote {p}")
        print(f"wrote {args.out / 'speed.md'}")
    print(f"({time.perf_counter() - start:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

