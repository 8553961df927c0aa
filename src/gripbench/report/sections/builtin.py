"""The sections of the built-in studies, each rendered from that study's stored tables.

``render_<study>(tables, ctx) -> str | None``; pandas and matplotlib only (no solver).
"""

from __future__ import annotations

import pandas as pd

from gripbench.report.markdown import dash_exact, markdown_table, title
from gripbench.report.sections.sweep import (
    section_disagreements,
    section_errors,
    section_status,
    section_timing,
)
from gripbench.report.study import RenderContext
from gripbench.studies.flask_figure import fig3_title, plot_fig3

__all__ = [
    "render_comparison",
    "render_degenerate",
    "render_fig3",
    "render_flask_facts",
    "render_geometry",
    "render_sweeps",
]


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


def render_flask_facts(tables: dict[str, pd.DataFrame], ctx: RenderContext) -> str:
    """Render the flask's primitive wrenches, closure verdicts and total normal force range."""
    f = tables["flask_facts"].iloc[0]
    W = tables["flask_primitive_wrenches"]
    yes = {1: "yes", 0: "no"}
    return "\n".join([
        "## Foundation facts: the whirling flask", "",
        f"- Primitive wrenches (soft-linear model, J = {int(f.J)}, K = {int(f.K)}): "
        f"**{int(f.n_primitives)}** ({int(f.m)} fingers x (J + 2) edges), listed in the "
        "appendix and "
        "in [flask_primitive_wrenches.csv](flask_primitive_wrenches.csv).",
        f"- Force closure (linearized, J = {int(f.J)}): **{yes[int(f.force_closure)]}** "
        f"(L1 epsilon {f.epsilon:.5g} with L = {f.torque_scale_mm:g} mm); exact conic test: "
        f"**{yes[int(f.exact_force_closure)]}** (exact epsilon in "
        f"[{f.epsilon_exact_lower:.5g}, {f.epsilon_exact_upper:.5g}], see the grasp-quality "
        "section).",
        f"- Total normal force over one period ({int(f.n_points)} points): polar LP "
        f"**{f.lp_min:.4f} N to {f.lp_max:.4f} N** ({int(f.lp_found)}/{int(f.n_points)} "
        f"solved); exact SOCP **{f.exact_min:.4f} N to {f.exact_max:.4f} N** "
        f"({int(f.exact_found)}/{int(f.n_points)} solved).", "",
        ctx.to_appendix("Primitive wrenches of the flask",
                        title("Primitive wrenches of the flask (columns of W; contact.edge; "
                              "N and N mm)") + markdown_table(W, ".4g")),
    ])


def render_geometry(tables: dict[str, pd.DataFrame], ctx: RenderContext) -> str:
    """Render the inscribed ratio rho and the volume fraction of the linearized sections."""
    geo = tables["geometry"]
    parts = ["## Geometry of the linearization (no grasp involved)", "",
             "rho: the largest rho with rho S inside the polytope P of eq. (9); volume: "
             "vol(P) / vol(S). Both depend on J, K and the model only. The linear model and "
             "the elliptical one at K = 1 share their vertices (the bicone's J + 2 edges).",
             ""]
    for col, label in (("rho", "inscribed ratio rho"), ("volume_fraction", "volume fraction"),
                       ("edges", "edges per contact")):
        table = geo.pivot_table(index=["model", "K"], columns="J", values=col)
        if col == "edges":
            table = table.astype(int)
        table.columns = [f"J={j}" for j in table.columns]
        parts += [title(f"Linearized section: {label} by model, K and J"),
                  markdown_table(table, ".4f", index=True), ""]
    return "\n".join(parts)


def render_fig3(tables: dict[str, pd.DataFrame], ctx: RenderContext) -> str:
    """Fig. 3 with the exact SOCP dashed, per model, and the smoothness of each formulation."""
    forces, smooth = tables["fig3_forces"], tables["fig3_smoothness"]
    parts = ["## The flask's contact forces over one period (the paper's Fig. 3)", "",
             "Solid: the paper's polar LP; dashed: the exact SOCP of the same model. Data: "
             "[fig3_forces.csv](fig3_forces.csv).", ""]
    for model, part in forces.groupby("model", sort=False):
        lp = part[part["formulation"] == "polar_lp"]
        J, K, n = int(lp["J"].iloc[0]), int(lp["K"].iloc[0]), int(lp["t"].nunique())
        img = ctx.save(plot_fig3(part, fig3_title(model, J, K, n)), f"flask_fig3_{model}.png")
        parts += [img or "", ""]
    parts += [title("Smoothness of the force trajectories over the period: largest step "
                    "between consecutive points and total variation, per formulation"),
              markdown_table(dash_exact(smooth), ".4g"), "",
              "What Fig. 3 does not show: the LP's forces move from vertex to vertex of the "
              "polyhedral cone, so they jump where the exact forces glide."]
    return "\n".join(parts)


def render_comparison(tables: dict[str, pd.DataFrame], ctx: RenderContext) -> str:
    """Every formulation and backend side by side on the flask."""
    t = tables["flask_comparison"].copy()
    for col in ("median_solve_time", "median_backend_solve_time"):
        t[col.replace("time", "us")] = t.pop(col) * 1e6
    t["build_ms"] = t.pop("build_time") * 1e3
    return "\n".join([
        "## Formulations side by side on the flask", "",
        title("Flask: optimum range (N) and median per-wrench time (us, mode single) by "
              "formulation and backend, with the build time (ms)"),
        markdown_table(t, ".4g"),
    ])


def render_degenerate(tables: dict[str, pd.DataFrame], ctx: RenderContext) -> str:
    """Render the paper's step-4 pinv recovery on a degenerate face, and what gripbench does."""
    t = tables["degenerate_face"]
    return "\n".join([
        "## Step 4 of the paper on a degenerate face", "",
        "A symmetric grasp (four soft-linear fingers at 90 degrees on a circle) has "
        "supporting faces with more than six primitive wrenches. The paper's "
        "lambda_1 = -pinv(W_1) w_ext is then the minimum-norm solution, not a non-negative "
        "one; gripbench verifies every solution and recovers with the LP duals, else NNLS "
        "on the face (`auto`, the default).", "",
        title("Square grasp, one wrench: recovery of the edge coefficients on the "
              "supporting face"),
        markdown_table(t, ".4g"),
    ])
