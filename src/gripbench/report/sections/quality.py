"""The grasp-quality section: the Ferrari-Canny epsilon, linearized against exact.

From the tables of :mod:`gripbench.studies.quality` alone (a plot of the error and of
Kendall's tau against ``J``); it imports no solver package.
"""

from __future__ import annotations

from typing import Any

import pandas as pd

from gripbench.report.markdown import markdown_table, title

__all__ = ["HEADING", "render_quality"]

HEADING = "Grasp quality: the Ferrari-Canny epsilon, linearized and exact"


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


def render_quality(tables: dict[str, pd.DataFrame], ctx: Any) -> str | None:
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
