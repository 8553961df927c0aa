"""Sections rendered from a sweep's result rows (``results.csv`` of any ``gripbench bench``).

Each function takes the rows and a :class:`~.study.RenderContext` and returns Markdown or
None. They are pure: pandas and matplotlib only, no solver package. The default report uses
them for its sweeps (:func:`render_sweeps`, the section of :mod:`gripbench.studies.sweeps`);
``gripbench report --from results.csv`` uses them for any sweep.
"""

from __future__ import annotations

import pandas as pd

from gripbench.harness.metrics import (
    SGM_SHIFT_US,
    closure_disagreements,
    error_summary,
    timing_summary,
)
from gripbench.harness.plots import plot_error_vs_J, plot_time_vs_edges, plot_time_vs_fingers
from gripbench.report.markdown import dash_exact, markdown_table, title
from gripbench.report.study import RenderContext

__all__ = [
    "ERROR_METHOD",
    "NESTED_NOTE",
    "error_method",
    "error_pivot_table",
    "render_sweeps",
    "section_disagreements",
    "section_errors",
    "section_status",
    "section_timing",
]

ERROR_METHOD = "polar_lp/highs"
"""The method whose linearization error the tables show by default (the paper's polar LP;
every LP method reaches the same optimum)."""

NESTED_NOTE = (
    "Only nested refinements (J -> 2J, K -> 2K) keep every edge of the coarser "
    "linearization, so only they are guaranteed not to raise the LP optimum for any grasp "
    "and wrench; a non-nested step (J = 6 -> 8, K = 3 -> 4) usually helps but need not."
)


def error_method(rows: pd.DataFrame) -> str | None:
    """:data:`ERROR_METHOD` when the rows have it, else the first LP method with errors."""
    with_err = rows[rows["rel_error"].notna()]
    if with_err.empty:
        return None
    methods = sorted(with_err["method"].unique())
    return ERROR_METHOD if ERROR_METHOD in methods else methods[0]


def error_pivot_table(rows: pd.DataFrame, method: str, stat: str) -> pd.DataFrame:
    """One error statistic as a table: a row per model (and K where it refines), J columns."""
    summary = error_summary(rows[rows["method"] == method], by=("model", "J", "K"))
    if summary.empty:
        return summary
    parts = []
    for model, part in summary.groupby("model", sort=True):
        table = part.pivot(index="K", columns="J", values=stat)
        if len(table) == 1:
            label = f"{model}" + (" (K = 1 only)" if model != "linear" else " (K ignored)")
            table.index = [label]
        else:
            table.index = [f"{model} K={k}" for k in table.index]
        parts.append(table)
    table = pd.concat(parts)
    table.index.name = "model / J"
    table.columns = [f"J={j}" for j in table.columns]
    return table


def _error_plot(ctx: RenderContext, rows: pd.DataFrame, scenario: str, method: str) -> str:
    img = ctx.save(plot_error_vs_J(rows, scenario=scenario, method=method),
                   f"{scenario}_error_vs_J.png")
    return f"\n\n{img}" if img else ""


def section_errors(rows: pd.DataFrame, ctx: RenderContext, scenario: str,
                   heading: str) -> str | None:
    """Render the linearization error of one scenario against J and K, per model (tables + plot)."""
    part = rows[rows["scenario"] == scenario]
    method = error_method(part)
    if method is None:
        return None
    lines = [f"## {heading}", "",
             f"Relative excess of the LP optimum (total normal force, {method}) over the "
             "exact SOCP optimum of the same wrench. " + NESTED_NOTE, ""]
    for stat in ("median", "max"):
        table = error_pivot_table(part, method, stat)
        lines += [title(f"{scenario}: {stat} relative error of the LP optimum, by model, "
                        "K and J"), markdown_table(table, ".3e", index=True), ""]
    by = ("model", "m", "J", "K") if part["m"].nunique() > 1 else ("model", "J", "K")
    summary = error_summary(part[part["method"] == method], by=by)
    link = ctx.table(summary, f"{scenario}_error_summary")
    heading = (f"{scenario}: error statistics ({method}) and contact-force difference "
               "(max over contacts of |f_LP - f_exact|, relative to the exact optimum)")
    lines += [ctx.to_appendix(f"Error statistics: {scenario}",
                              title(heading) + markdown_table(summary, ".3e")),
              "", f"Table: {link}."]
    return "\n".join(lines) + _error_plot(ctx, part, scenario, method)


def section_disagreements(rows: pd.DataFrame, ctx: RenderContext) -> str | None:
    """Force-closure and balance disagreements between the linearization and exact cones."""
    table = closure_disagreements(rows, by=("scenario", "model", "method", "J", "K"))
    if table.empty:
        return None
    link = ctx.table(table, "closure_disagreements")
    lines = ["## Where the linearization says no and the exact cones say yes", "",
             "`fc_no_exact_yes`: grasps whose linearized force-closure test at (J, K) fails "
             "while the exact conic test passes (the polar LP refuses them); "
             "`unbalanced_exact_yes`: wrenches the method did not balance while the exact "
             "SOCP did. `random-exact` grasps were drawn with the exact test only; "
             f"the others pass the linearized test by construction. Table: {link}.", ""]
    totals = table.groupby("scenario", sort=True)[["fc_no_exact_yes", "grasps"]].sum()
    lines += [title("Grasp evaluations refused by the linearized test although the exact "
                    "test accepts them, by scenario (all LP methods, models, J and K)"),
              markdown_table(totals.reset_index()), ""]
    for scenario, part in table.groupby("scenario", sort=True):
        lines += [ctx.to_appendix(
            f"Disagreements: {scenario}",
            title(f"{scenario}: disagreements by model, LP method, J and K")
            + markdown_table(part.drop(columns="scenario"))), ""]
    return "\n".join(lines)


def section_status(rows: pd.DataFrame, ctx: RenderContext) -> str:
    """Success and failure counts by method and status."""
    counts = (rows.groupby(["scenario", "method", "status"]).size().rename("rows")
              .reset_index().pivot_table(index=["scenario", "method"], columns="status",
                                         values="rows", fill_value=0).astype(int))
    counts.columns.name = None
    counts = counts.reset_index()
    link = ctx.table(counts, "status_counts")
    return "\n".join(["## Success and failure by status", "",
                      title("Rows by scenario, method and solution status (integer counts)"),
                      markdown_table(counts), "", f"Table: {link}."])


def section_timing(rows: pd.DataFrame, ctx: RenderContext, plots: bool = True) -> str | None:
    """Per-wrench solve times by method and mode, at selected resolutions, with plots.

    ``plots=False``: the tables only (the default report draws its timing plots in the
    speed section).
    """
    summary = timing_summary(rows)
    if summary.empty:
        return None
    link = ctx.table(summary, "timing_summary")
    lines = ["## Timing", "",
             "One timing method for every figure (warm-up, methods taking turns in rotating "
             "order every 50 wrenches, collector paused inside each timed block, "
             "perf_counter). Mode `single`: one `solve` call per wrench; `batch`: "
             "`solve_many` over a case's wrenches, its wall time over n. Times include "
             f"gripbench's verification. sgm: shifted geometric mean (shift {SGM_SHIFT_US:g} "
             "us); ratio_to_exact: sgm over the fastest exact path's of the same scenario, "
             f"model and mode; build: median per-grasp compile time. Full table: {link}."
             + ("" if plots else " The speed section plots the per-wrench times against "
                "the number of fingers and of primitive wrenches."), ""]
    for scenario, part in summary.groupby("scenario", sort=True):
        Js = sorted(j for j in part["J"].unique() if j > 0)
        Ks = sorted(k for k in part["K"].unique() if k > 0)
        keep = part["J"] == 0
        if Js:
            picks = {(Js[len(Js) // 2], Ks[0]), (Js[-1], Ks[-1]), (Js[-1], Ks[0])}
            keep |= pd.Series([(j, k) in picks for j, k in zip(part["J"], part["K"])],
                              index=part.index)
        table = dash_exact(part[keep].drop(columns="scenario"))
        lines += [ctx.to_appendix(
            f"Timing: {scenario}",
            title(f"{scenario}: per-wrench solve time (us) and per-grasp build time (ms) by "
                  "method and mode, at selected resolutions") + markdown_table(table, ".3g")),
            ""]
        if not plots:
            continue
        scen_rows = rows[rows["scenario"] == scenario]
        models = sorted(scen_rows["model"].unique())
        for model in ["elliptical"] if "elliptical" in models else models[:1]:
            for mode in sorted(scen_rows["mode"].unique()):
                sel = scen_rows[scen_rows["mode"] == mode]
                if sel["m"].nunique() > 1:
                    fig = plot_time_vs_fingers(sel, scenario=scenario, model=model, mode=mode)
                    name = f"{scenario}_time_vs_fingers_{model}_{mode}.png"
                else:
                    fig = plot_time_vs_edges(sel, scenario=scenario, model=model, mode=mode)
                    name = f"{scenario}_time_vs_edges_{model}_{mode}.png"
                img = ctx.save(fig, name)
                if img:
                    lines += [img, ""]
    return "\n".join(lines)


def render_sweeps(tables: dict[str, pd.DataFrame], ctx: RenderContext) -> str | None:
    """Errors (flask, random), disagreements, timing and status counts of the sweeps."""
    rows = tables["results"]
    parts = [
        section_errors(rows, ctx, "flask", "Linearization error on the flask"),
        section_errors(rows, ctx, "random", "Linearization error on random grasps"),
        section_disagreements(rows, ctx),
        section_timing(rows[rows["scenario"] != "random-exact"], ctx, plots=False),
        section_status(rows, ctx),
    ]
    return "\n\n".join(p for p in parts if p)
