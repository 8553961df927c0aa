"""The scaling half of the speed study: per-wrench time against m and against (J, K).

:func:`scaling_study` times the paths of :func:`scaling_paths` (with the protocol of
:mod:`gripbench.harness.timing`, through :func:`gripbench.speed.measure_paths`) over the
number of fingers ``m`` (seeded random soft-linear grasps, ``J = 10, K = 1``, a smooth
random wrench trajectory) and over the resolution ``(J, K)`` of the elliptical flask, fits
log-log growth exponents of the per-wrench median against ``m`` and against the number of
primitive wrenches ``N = sum_i l_i`` (the paper's ``O(m l)``), per path and mode, and
compares the two routes of the fast backend (facet table vs active set) to find their
crossover.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from .errors import GripbenchError
from .grasp import Grasp
from .programs import compile as compile_problem
from .scenarios.flask import whirling_flask
from .scenarios.random_grasps import random_grasp
from .speed import (
    BATCH,
    CLARABEL,
    FAST,
    PRIMAL,
    SINGLE,
    SpeedPath,
    measure_paths,
    socp_batch_paths,
    summarize,
)

__all__ = [
    "ACTIVE_MANY",
    "FACETS_MANY",
    "ScalingResult",
    "fit_exponent",
    "report_scaling",
    "scaling_paths",
    "scaling_study",
    "smooth_wrenches",
]


def smooth_wrenches(n: int, rng: np.random.Generator, radius: float = 1.0,
                    harmonics: int = 2) -> np.ndarray:
    """Draw a smooth closed trajectory of external wrenches (n, 6), like a periodic motion.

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

def scaling_paths() -> tuple[SpeedPath, ...]:
    """Paths of the scaling study; the facet route only up to ``facet_max`` primitives."""
    return (
        SpeedPath(FACETS_MANY, "polar_lp", "fast", BATCH, (("method", "facets"),)),
        SpeedPath(ACTIVE_MANY, "polar_lp", "fast", BATCH, (("method", "active_set"),)),
        SpeedPath(FAST, "polar_lp", "fast", SINGLE),
        SpeedPath("polar_lp/highs", "polar_lp", "highs", SINGLE),
        SpeedPath(PRIMAL, "primal_lp", "highs", SINGLE),
        SpeedPath(CLARABEL, "socp", "clarabel", SINGLE),
        SpeedPath(CLARABEL, "socp", "clarabel", BATCH),
        *socp_batch_paths(),
    )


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
                               method="facets").facet_counts  # type: ignore[attr-defined]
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
    paths = [p for p in scaling_paths() if p.name != FACETS_MANY or run_facets]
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
    on_step: Callable[[str], None] | None = None,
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
    on_step : callable, optional
        Called with a label after each size (progress bars).

    Returns
    -------
    ScalingResult
    """
    step = on_step or (lambda label: None)
    finger_rows, route_rows = [], []
    for m in ms:
        rng = np.random.default_rng([seed, m])
        grasp = random_grasp(int(m), rng, "linear")
        wrenches = smooth_wrenches(n_points, rng)
        table, counts = _summaries(grasp, wrenches, 10, 1, repeats, facet_max, count_max)
        table.insert(0, "m", m)
        finger_rows.append(table)
        route_rows.append(_route_row(table, counts, study="fingers", m=m, J=10, K=1))
        step(f"m = {m}")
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
            step(f"J = {J}, K = {K}")
    fingers = pd.concat(finger_rows, ignore_index=True)
    resolution = pd.concat(res_rows, ignore_index=True)
    fits = _fits(fingers, resolution)
    routes = pd.DataFrame(route_rows)
    return ScalingResult(fingers, resolution, fits, routes, _crossover(routes, n_points))


def _route_row(table: pd.DataFrame, counts: dict, **key: Any) -> dict:
    batch = table[table["mode"] == BATCH]
    med = dict(zip(batch.path, batch.median_us))
    build = dict(zip(batch.path, batch.build_ms))
    auto = table.loc[(table.path == FAST) & (table["mode"] == SINGLE), "route"]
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
        for (path, mode), grp in frame.groupby(["path", "mode"], sort=False):
            grp = grp.sort_values(var)
            slope, r2 = fit_exponent(grp[var], grp.median_us)
            rows.append({"path": path, "mode": mode, "study": study, "variable": var,
                         "exponent": slope,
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




def report_scaling(quick: bool = False) -> ScalingResult:
    """Run the report's scaling study: the full grids, or a small one with ``quick``."""
    if quick:
        return scaling_study(ms=(3, 10), Js=(4, 8), Ks=(1, 2), n_points=30)
    return scaling_study(n_points=SCALING_POINTS, repeats=SCALING_ROUNDS)
