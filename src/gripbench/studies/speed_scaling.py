"""The scaling half of the speed study: per-wrench time against m and against (J, K).

:func:`scaling_study` times the paths of :func:`scaling_paths` (with the protocol of
:mod:`gripbench.harness.timing`, through :func:`.speed.measure_paths`) over the
number of fingers ``m`` (seeded random soft-linear grasps, ``J = 10, K = 1``, a smooth
random wrench trajectory) and over the resolution ``(J, K)`` of the elliptical flask, fits
log-log growth exponents of the per-wrench median against ``m`` and against the number of
primitive wrenches ``N = sum_i l_i`` (the paper's ``O(m l)``), per path and mode. The
exact paths do not depend on ``(J, K)``: they are timed at every ``m`` but once on the
flask. The fast backend's forced routes (facet table, active set) against ``auto`` and the
exact paths are the routes study's (:func:`.route_costs.route_costs`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from gripbench.harness.path_timing import (
    BATCH,
    CLARABEL,
    CLARABEL_CALL,
    FAST,
    PRIMAL,
    SINGLE,
    MethodPath,
    measure_paths,
    plugin_paths,
    socp_batch_paths,
    summarize,
)
from gripbench.harness.tasks import Method
from gripbench.model.grasp import Grasp
from gripbench.scenarios.flask import whirling_flask
from gripbench.scenarios.random_grasps import random_grasp

__all__ = [
    "SCALING_POINTS",
    "SCALING_ROUNDS",
    "ScalingResult",
    "exact_paths",
    "fit_exponent",
    "linearized_paths",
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
SCALING_ROUNDS = 1
"""Timed rounds per size: one (the study's answer is the growth over sizes, and the fits
use every size; the flask comparison has the repeated rounds)."""


def linearized_paths() -> tuple[MethodPath, ...]:
    """Return the linearized paths of the scaling study (they depend on ``J`` and ``K``).

    A plugin's LP backend (``gripbench report --plugin FILE``) is timed in batch mode.
    """
    return (
        (Method.parse(FAST), BATCH),
        (Method.parse(FAST), SINGLE),
        (Method("polar_lp", "highs"), SINGLE),
        (Method.parse(PRIMAL), SINGLE),
        *plugin_paths(("polar_lp", "primal_lp"), modes=(BATCH,)),
    )


def exact_paths() -> tuple[MethodPath, ...]:
    """Return the exact paths of the scaling study: Clarabel and the batch backends, both modes.

    ``socp/batch``'s ``single`` mode runs one wrench through a kernel of its own (no lanes),
    so it competes for the fastest exact single path too.
    """
    return (
        (Method.parse(CLARABEL), SINGLE),
        (Method.parse(CLARABEL), BATCH),
        *socp_batch_paths(),
    )


def scaling_paths() -> tuple[MethodPath, ...]:
    """Every path of the scaling study (:func:`linearized_paths` and :func:`exact_paths`)."""
    return linearized_paths() + exact_paths()


@dataclass
class ScalingResult:
    """Tables of :func:`scaling_study`.

    Attributes
    ----------
    fingers : DataFrame
        One row per (m, path, mode): ``m``, ``n_primitives``, summary columns.
    resolution : DataFrame
        One row per (J, K, path, mode): ``J``, ``K``, ``n_primitives``, summary columns;
        the exact paths (which ignore ``J`` and ``K``) once, with ``J = K = 0``.
    fits : DataFrame
        Growth exponents: ``path``, ``mode``, ``study``, ``variable``, ``exponent``,
        ``r2``, ``points``, ``range``.
    """

    fingers: pd.DataFrame
    resolution: pd.DataFrame
    fits: pd.DataFrame


def _summary(grasp: Grasp, wrenches: np.ndarray, J: int, K: int, repeats: int,
             paths: Sequence[MethodPath]) -> pd.DataFrame:
    # the warm-up keeps one-off costs (the first call of a compiled kernel in the process:
    # seconds) out of the timed rounds; without it the first case's batch time was 1.5 s
    # per wrench against 60 us for the next one
    samples = measure_paths(grasp, wrenches, J=J, K=K, repeats=repeats, paths=paths,
                            warmup=True)
    table = summarize(samples)
    table.insert(0, "n_primitives", grasp.n_primitives(J, K))
    return table


def _exact_over(table: pd.DataFrame, exact: pd.DataFrame) -> pd.Series:
    """Divide the fastest exact path's median of the same mode by each row's median."""
    best = exact[exact.path != CLARABEL_CALL].groupby("mode").median_us.min()
    return table["mode"].map(best) / table.median_us


def scaling_study(
    ms: Sequence[int] = (3, 5, 10, 20, 50),
    Js: Sequence[int] = (4, 8, 16, 32),
    Ks: Sequence[int] = (1, 2, 4, 8),
    n_points: int = 100,
    repeats: int = 1,
    seed: int = 0,
    on_step: Callable[[str], None] | None = None,
) -> ScalingResult:
    """Per-wrench time of every path against ``m`` and against ``(J, K)``, with fits.

    Parameters
    ----------
    ms : sequence of int
        Finger counts of the seeded random soft-linear grasps (``J = 10, K = 1``); every
        path of :func:`scaling_paths` at each.
    Js, Ks : sequence of int
        Resolutions of the elliptical flask (its soft-linear model ignores ``K``): the
        :func:`linearized_paths` at each; the :func:`exact_paths`, which do not depend on
        ``J`` and ``K``, once, in the same rotation as the first resolution (their
        ``exact_over_path`` ratios at the other resolutions divide by those times).
    n_points : int
        Wrenches per trajectory.
    repeats : int
        Timed rounds per size.
    seed : int
    on_step : callable, optional
        Called with a label after each size (progress bars).

    Returns
    -------
    ScalingResult
    """
    step = on_step or (lambda label: None)
    finger_rows = []
    for m in ms:
        rng = np.random.default_rng([seed, m])
        grasp = random_grasp(int(m), rng, "linear")
        wrenches = smooth_wrenches(n_points, rng)
        table = _summary(grasp, wrenches, 10, 1, repeats, scaling_paths())
        table.insert(0, "m", m)
        finger_rows.append(table)
        step(f"m = {m}")
    flask = whirling_flask("elliptical")
    _, wrenches = flask.trajectory(n_points=n_points)
    res_rows = []
    exact_names = {method.label for method, _ in exact_paths()} | {CLARABEL_CALL}
    for k, (J, K) in enumerate((J, K) for J in Js for K in Ks):
        paths = linearized_paths() + (exact_paths() if k == 0 else ())
        table = _summary(flask.grasp, wrenches, J, K, repeats, paths)
        table.insert(0, "K", K)
        table.insert(0, "J", J)
        exact = table.path.isin(exact_names)
        table.loc[exact, ["J", "K", "n_primitives"]] = 0
        res_rows.append(table)
        step(f"J = {J}, K = {K}")
    fingers = pd.concat(finger_rows, ignore_index=True)
    resolution = pd.concat(res_rows, ignore_index=True)
    exact = resolution[resolution.path.isin(exact_names)]
    resolution["exact_over_path"] = _exact_over(resolution, exact)
    return ScalingResult(fingers, resolution, _fits(fingers, resolution))


def _fits(fingers: pd.DataFrame, resolution: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for study, frame, var in (("fingers (J=10, K=1)", fingers, "m"),
                              ("resolution (flask)", resolution, "n_primitives")):
        for (path, mode), grp in frame.groupby(["path", "mode"], sort=False):
            grp = grp.sort_values(var)
            if grp[var].nunique() < 2:  # exact paths: timed once against N
                continue
            slope, r2 = fit_exponent(grp[var], grp.median_us)
            rows.append({"path": path, "mode": mode, "study": study, "variable": var,
                         "exponent": slope,
                         "r2": r2, "points": len(grp),
                         "range": f"{grp[var].min()}-{grp[var].max()}"})
    return pd.DataFrame(rows)


def report_scaling(quick: bool = False) -> ScalingResult:
    """Run the report's scaling study: the full grids, or a small one with ``quick``."""
    if quick:
        return scaling_study(ms=(3, 10), Js=(4, 8), Ks=(1, 2), n_points=30)
    return scaling_study(n_points=SCALING_POINTS, repeats=SCALING_ROUNDS)

