"""The flask-facts section: primitive wrenches, closure verdicts, total normal force range.

From the tables of :mod:`gripbench.studies.flask_facts` alone.
"""

from __future__ import annotations

import pandas as pd

from gripbench.report.markdown import markdown_table, title
from gripbench.report.study import RenderContext

__all__ = ["render_flask_facts"]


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
