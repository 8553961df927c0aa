"""Metrics of a sweep's tidy table: linearization error, closure disagreements, timing.

All functions take the long-format rows of :func:`~.sweep.run_sweep`
(columns :data:`~.tasks.COLUMNS`) and return small DataFrames.

* Linearization error: ``rel_error = (LP optimum - exact optimum) / exact optimum``, the
  relative excess of the linearized optimum (total normal force) over the exact SOCP
  optimum of the same grasp and wrench; summarised by median, mean, p95 and max.
* Disagreements: grasps the linearized force-closure test rejects while the exact test
  accepts, and wrenches that a method cannot balance while the exact problem can.
* Timing: median and p90 per wrench, build time per grasp, shifted geometric mean (shift
  10, in microseconds, as qpbenchmark aggregates), and ratios against the fastest exact
  path of the same run; the success rate is the share of ``found`` solutions (verified
  against :class:`gripbench.Tolerances`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from gripbench.harness.columns import exact_methods, exact_rows

__all__ = [
    "LP_FORMULATIONS",
    "closure_disagreements",
    "error_pivot",
    "error_summary",
    "shifted_geometric_mean",
    "timing_summary",
]

LP_FORMULATIONS = ("polar_lp", "primal_lp")
"""Formulations whose optimum is the linearized one (their excess is the linearization
error); the QP's excess also contains the price of its quadratic objective."""

SGM_SHIFT_US = 10.0
"""Shift of the shifted geometric mean, in microseconds."""


def shifted_geometric_mean(values: Sequence[float], shift: float = 10.0) -> float:
    """``exp(mean(log(v + shift))) - shift`` (NaN for no values).

    Parameters
    ----------
    values : sequence of float
        Non-negative values (times, in the unit the shift is in).
    shift : float
        The shift ``sh``; qpbenchmark uses 10.
    """
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return float("nan")
    if np.any(v < 0) or shift < 0:
        raise ValueError("the shifted geometric mean needs non-negative values and shift")
    return float(np.exp(np.mean(np.log(v + shift))) - shift)


def _p(q: float):
    def quantile(x: pd.Series) -> float:
        return float(np.quantile(x, q)) if len(x) else float("nan")

    quantile.__name__ = f"p{round(q * 100)}"
    return quantile


def error_summary(
    df: pd.DataFrame,
    by: Sequence[str] = ("scenario", "model", "method", "J", "K"),
    formulations: Sequence[str] = LP_FORMULATIONS,
) -> pd.DataFrame:
    """Median, mean, p95 and max of ``rel_error`` and of ``force_diff`` per group.

    Only rows of ``formulations`` where both the method and the exact reference found a
    solution count; ``n`` says how many.
    """
    rows = df[df["formulation"].isin(formulations) & df["rel_error"].notna()]
    grouped = rows.groupby(list(by), sort=True)
    out = grouped["rel_error"].agg(["size", "median", "mean", _p(0.95), "max"])
    out.columns = ["n", "median", "mean", "p95", "max"]
    out["force_diff_median"] = grouped["force_diff"].median()
    out["force_diff_max"] = grouped["force_diff"].max()
    return out.reset_index()


def error_pivot(
    df: pd.DataFrame,
    *,
    scenario: str,
    model: str,
    method: str,
    stat: str = "median",
) -> pd.DataFrame:
    """One statistic of the linearization error as a ``K`` x ``J`` table (rows K)."""
    summary = error_summary(df[(df["scenario"] == scenario) & (df["model"] == model)
                               & (df["method"] == method)])
    if summary.empty:
        return pd.DataFrame()
    return summary.pivot(index="K", columns="J", values=stat)


def closure_disagreements(
    df: pd.DataFrame, by: Sequence[str] = ("scenario", "model", "method", "J", "K")
) -> pd.DataFrame:
    """Where the linearization says no while the exact problem says yes.

    Columns: ``grasps`` (distinct cases), ``fc_no_exact_yes`` (grasps whose linearized
    force-closure test fails while the exact one passes), ``wrenches``,
    ``exact_balanced`` (wrenches the exact reference balances) and
    ``unbalanced_exact_yes`` (of those, the ones this method did not balance).
    Exact methods are left out.
    """
    rows = df[~exact_rows(df) & (df["wrench"] >= 0)]
    if rows.empty:
        return pd.DataFrame()
    keys = list(by)
    per_grasp = rows.drop_duplicates([*keys, "case"])
    grasp_flag = (per_grasp["fc_linearized"] == 0) & (per_grasp["fc_exact"] == 1)
    a = per_grasp.assign(flag=grasp_flag).groupby(keys)["flag"].agg(["size", "sum"])
    a.columns = ["grasps", "fc_no_exact_yes"]
    exact_ok = rows["exact_optimum"].notna()
    b = rows.assign(exact_ok=exact_ok, miss=exact_ok & ~rows["found"]).groupby(keys).agg(
        wrenches=("wrench", "size"),
        exact_balanced=("exact_ok", "sum"),
        unbalanced_exact_yes=("miss", "sum"),
    )
    return a.join(b).reset_index()


def timing_summary(
    df: pd.DataFrame,
    by: Sequence[str] = ("scenario", "model", "method", "J", "K"),
    shift_us: float = SGM_SHIFT_US,
) -> pd.DataFrame:
    """Per-wrench solve times and per-grasp build times of the timing rows.

    Columns: ``n`` (solves), ``success`` (share found), ``median_us``, ``p90_us``,
    ``sgm_us`` (shifted geometric mean of all solve times, failed ones included, shift
    ``shift_us``), ``build_ms`` (median over grasps of the per-grasp build time), and
    ``ratio_to_exact``: ``sgm_us`` over the smallest ``sgm_us`` of an exact method in the
    same scenario, model and mode (the fastest exact path of the same run, like against
    like: single against single, batch against batch). Rows are grouped by ``mode`` too.
    """
    rows = df[df["timing"] & df["solve_time"].notna()]
    if rows.empty:
        return pd.DataFrame()
    keys = list(by)
    if "mode" in rows.columns and "mode" not in keys:
        keys.append("mode")
    us = rows.assign(us=rows["solve_time"] * 1e6)
    grouped = us.groupby(keys, sort=True)
    out = pd.DataFrame(
        {
            "n": grouped.size(),
            "success": grouped["found"].mean(),
            "median_us": grouped["us"].median(),
            "p90_us": grouped["us"].quantile(0.9),
            "sgm_us": grouped["us"].apply(lambda x: shifted_geometric_mean(x, shift_us)),
        }
    )
    builds = us.drop_duplicates([*keys, "case"]).groupby(keys)["build_time"].median()
    out["build_ms"] = builds * 1e3
    out = out.reset_index()
    scope = [k for k in ("scenario", "model", "mode") if k in keys]
    exact = out[out["method"].isin(exact_methods(df))]
    if scope and not exact.empty:
        best = exact.groupby(scope)["sgm_us"].min().rename("exact_sgm_us")
        out = out.merge(best, left_on=scope, right_index=True, how="left")
        out["ratio_to_exact"] = out["sgm_us"] / out["exact_sgm_us"]
        out = out.drop(columns="exact_sgm_us")
    else:
        out["ratio_to_exact"] = np.nan
    return out
