"""The routes section: the fast backend's routes against the exact SOCP, per case.

From the ``route_costs`` table of :mod:`gripbench.studies.route_costs` alone.
"""

from __future__ import annotations

from typing import Any

import pandas as pd

from gripbench.report.markdown import markdown_table, title

__all__ = ["ROUTES_HEADING", "render_routes", "route_summary"]

ROUTES_HEADING = "The fast backend's routes against the exact SOCP"


def route_summary(table: pd.DataFrame) -> dict[str, Any]:
    """Count what the routes section and its finding state, from the ``route_costs`` table.

    ``cases``; ``auto_facets`` (cases where ``auto`` took the facet table); ``both_timed``
    and ``facets_faster`` (cases where both forced routes were timed, and where the facet
    table was faster per wrench); ``auto_over_exact_min`` / ``_max`` (wall time) and
    ``auto_over_exact_cpu_max`` (process CPU time); ``auto_loses``
    (cases where ``auto`` was slower than the fastest exact path) and ``losing`` (their
    descriptions with the table's ``note``).
    """
    both = table.dropna(subset=["facets_us", "active_set_us"])
    lose = table[table.auto_over_exact > 1.0]
    return {
        "cases": len(table),
        "auto_facets": int((table.auto_route == "facets").sum()),
        "both_timed": len(both),
        "facets_faster": int((both.facets_us < both.active_set_us).sum()),
        "auto_over_exact_min": float(table.auto_over_exact.min()),
        "auto_over_exact_max": float(table.auto_over_exact.max()),
        "auto_over_exact_cpu_max": float(table.auto_over_exact_cpu.max())
        if "auto_over_exact_cpu" in table else float("nan"),
        "auto_loses": len(lose),
        "losing": [f"{r.scenario} m = {r.m}, J = {r.J}, K = {r.K} (N = {r.n_primitives}): "
                   f"{r.note}" for r in lose.itertuples()],
    }


def render_routes(tables: dict[str, pd.DataFrame], ctx: Any) -> str:
    """Render the routes section: each fast route and ``auto`` against the exact paths."""
    t = tables["route_costs"]
    s = route_summary(t)
    where = ("; ".join(s["losing"]) if s["losing"]
             else "nowhere in these cases")
    return "\n".join([
        f"## {ROUTES_HEADING}", "",
        "`polar_lp/fast` `solve_many` (mode batch) with each route forced (`facets`: the "
        "facet table, `active_set`: the warm dual active set) and with `auto` (the table "
        "when its build fits the budget, then the route its first large batch measured "
        "cheaper; the active set beyond), next to the exact batch paths `socp/clarabel` "
        "(its solve_many loops over solve) and `socp/batch` (one compiled interior-point "
        "loop per wrench), per case (`gripbench.studies.route_costs`). Every round compiles every "
        "path afresh, so the active set learns its bases from scratch; compiling (the "
        "table's build too) is not timed. Flask rows follow a trajectory, random rows take "
        "scattered wrenches. Per-wrench medians in microseconds (wall time); "
        "facet_build_s: the facet table's build time; auto_over_exact: auto over the "
        "fastest exact path; *_cpu_us: the process's CPU time of the same calls, which other "
        "processes on a shared machine do not inflate; note: why auto was slower, where it "
        "was.", "",
        f"`auto` took the facet table in {s['auto_facets']} of {s['cases']} cases; where "
        f"both routes were timed ({s['both_timed']} cases) the facet table was faster per "
        f"wrench in {s['facets_faster']}. auto over the fastest exact path: "
        f"{s['auto_over_exact_min']:.3g} to {s['auto_over_exact_max']:.3g} (in CPU time at "
        f"most {s['auto_over_exact_cpu_max']:.3g}); auto was slower than the exact path "
        f"{where}.", "",
        title("Fast backend routes against the exact paths, per case (flask J x K grid, "
              "random grasps of each contact type)"),
        markdown_table(t, ".3g"),
    ])
