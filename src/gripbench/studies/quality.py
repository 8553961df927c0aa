"""The grasp-quality study: how the linearization distorts the Ferrari-Canny epsilon.

:func:`run` (a report study: ``run(config, out) -> tables``) measures, for the L1 epsilon of
:func:`gripbench.grasp_quality`:

* ``quality_flask``: the linearized epsilon of the flask (soft-linear and soft-elliptical)
  over ``J`` and ``K`` against the exact bracket, with the relative error
  ``(exact - linearized) / exact`` (exact = the bracket's midpoint; the bracket's own
  relative width is in ``exact_gap``) and the time of each evaluation;
* ``quality_random``: the same on a seeded population of random soft-elliptical grasps, one
  row per grasp and resolution;
* ``quality_ranking``: per ``(J, K)``, Kendall's tau between the linearized and the exact
  epsilon over the population (1: the linearization ranks the grasps exactly as the exact
  cones do).

:func:`render` turns the stored tables into the report section (a plot of the error and of
tau against ``J``); it imports no solver package.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from gripbench.report.markdown import markdown_table, title

__all__ = ["HEADING", "config", "render", "run"]

HEADING = "Grasp quality: the Ferrari-Canny epsilon, linearized and exact"


def config(quick: bool) -> dict[str, Any]:
    """Return the study's settings (quick: a small population and a looser bracket)."""
    return {
        "J": [4, 8] if quick else [4, 8, 16],
        "K": [1, 2],
        "flask_torque_scale_mm": 100.0,
        "flask_tol": 1e-3,
        "n_grasps": 4 if quick else 12,
        "m": 4,
        "seed": 14,
        "random_tol": 1e-2 if quick else 3e-3,
    }


def _timed(fn: Any, *args: Any, **kwargs: Any) -> tuple[Any, float]:
    start = time.perf_counter()
    value = fn(*args, **kwargs)
    return value, time.perf_counter() - start


def _rows(grasp: Any, label: str, cfg: dict[str, Any], L: float, tol: float,
          refines_K: bool) -> list[dict[str, Any]]:
    from gripbench.analysis.quality import grasp_quality

    exact, t_exact = _timed(grasp_quality, grasp, torque_scale=L, exact=True, tol=tol,
                            time_limit=None)  # a stored table: no wall-time bound
    rows = []
    for J in cfg["J"]:
        for K in (cfg["K"] if refines_K else [1]):
            lin, t_lin = _timed(grasp_quality, grasp, torque_scale=L, J=J, K=K)
            rows.append({
                "grasp": label, "torque_scale": L, "J": J, "K": K, "linearized": lin.value,
                "exact": exact.value, "exact_lower": exact.lower, "exact_upper": exact.upper,
                "exact_gap": exact.gap, "error": (exact.value - lin.value) / exact.value,
                "time_linearized_s": t_lin, "time_exact_s": t_exact,
                "exact_lps": exact.n_lps,
            })
    return rows


def run(cfg: dict[str, Any], out: Path | None = None) -> dict[str, pd.DataFrame]:
    """Run the study: the tables ``quality_flask``, ``quality_random``, ``quality_ranking``."""
    from scipy.stats import kendalltau

    from gripbench.scenarios.flask import whirling_flask
    from gripbench.scenarios.random_grasps import random_geometry

    flask_rows = []
    for model in ("linear", "elliptical"):
        grasp = whirling_flask(model).grasp
        flask_rows += _rows(grasp, f"flask soft-{model}", cfg, cfg["flask_torque_scale_mm"],
                            cfg["flask_tol"], model == "elliptical")
    rng = np.random.default_rng(cfg["seed"])
    random_rows = []
    for i in range(cfg["n_grasps"]):
        grasp = random_geometry(cfg["m"], rng, models=("elliptical",)).grasp("elliptical")
        random_rows += _rows(grasp, f"random {i}", cfg, 1.0, cfg["random_tol"], True)
    flask = pd.DataFrame(flask_rows)
    random = pd.DataFrame(random_rows)
    ranking = []
    for (J, K), group in random.groupby(["J", "K"]):
        tau = kendalltau(group["linearized"], group["exact"])
        ranking.append({"J": J, "K": K, "n_grasps": len(group), "kendall_tau": tau.statistic,
                        "p_value": tau.pvalue, "median_error": group["error"].median(),
                        "max_error": group["error"].max()})
    return {"quality_flask": flask, "quality_random": random,
            "quality_ranking": pd.DataFrame(ranking)}


def _plot(random: pd.DataFrame, ranking: pd.DataFrame) -> Any:
    from gripbench.harness.plots import figure, legend_below, legend_rows, plain_log_ticks

    n_k = random["K"].nunique()
    fig = figure(9, 3.4 + legend_rows(2 * n_k), top=0.3, wspace=0.35,
                 bottom=0.6 + legend_rows(2 * n_k))
    ax1, ax2 = fig.subplots(1, 2)
    colour = {k: f"C{i}" for i, k in enumerate(sorted(random["K"].unique()))}  # one per K
    for K, group in random.groupby("K"):
        stats = group.groupby("J")["error"].agg(["median", "max"])
        ax1.plot(stats.index, stats["median"], "o-", color=colour[K], label=f"K = {K}, median")
        ax1.plot(stats.index, stats["max"], "x--", color=colour[K], label=f"K = {K}, max")
    ax1.set_xscale("log", base=2)
    ax1.set_yscale("log")
    ax1.set_xlabel("J")
    ax1.set_ylabel("(exact - linearized) / exact")
    ax1.set_title("epsilon error, random grasps")
    plain_log_ticks(ax1)
    for K, group in ranking.groupby("K"):
        ax2.plot(group["J"], group["kendall_tau"], "o-", color=colour.get(K, "black"))
    ax2.set_xscale("log", base=2)
    plain_log_ticks(ax2)
    ax2.set_ylim(-0.05, 1.05)
    ax2.set_xlabel("J")
    ax2.set_ylabel("Kendall tau")
    ax2.set_title("ranking agreement with exact (colour: K)")
    legend_below(fig, ax1)
    return fig


def render(tables: dict[str, pd.DataFrame], ctx: Any) -> str | None:
    """Render the report section: flask table, random-grasp error and ranking, with a plot."""
    flask, random, ranking = (tables.get(k) for k in
                              ("quality_flask", "quality_random", "quality_ranking"))
    if flask is None or random is None or ranking is None:
        return None
    image = ctx.save(_plot(random, ranking), "quality_epsilon.png")
    times = random[["time_linearized_s", "time_exact_s"]].median()
    shown = flask[["grasp", "J", "K", "linearized", "exact_lower", "exact_upper", "error",
                   "time_linearized_s"]]
    parts = [
        f"## {HEADING}", "",
        "L1 Ferrari-Canny epsilon (`gb.grasp_quality`): the radius of the largest ball about "
        "the origin inside the convex hull of the wrenches `[f; tau / L]` that unit total "
        "normal force can produce. Linearized: the smallest facet offset of the hull of the "
        "primitive wrenches. Exact: a certified bracket (LP branch and bound on the polar "
        "body, exact support functions); `error` is `(exact - linearized) / exact` with the "
        "bracket's midpoint, whose relative width is `exact_gap` in the tables.", "",
        title(f"The flask (L = {flask['torque_scale'].iloc[0]:g} mm)"),
        markdown_table(shown, ".5g"), "",
        title("Ranking agreement over random soft-elliptical grasps (Kendall tau)"),
        markdown_table(ranking, ".3g"), "",
        f"Time per evaluation (median over the random grasps, single calls): linearized "
        f"{times['time_linearized_s'] * 1e3:.0f} ms, exact bracket "
        f"{times['time_exact_s']:.2f} s.",
    ]
    if image:
        parts += ["", image]
    return "\n".join(parts)
