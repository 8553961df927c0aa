"""The side-by-side section: every formulation and backend on the flask.

From the table of :mod:`gripbench.studies.comparison` alone.
"""

from __future__ import annotations

import pandas as pd

from gripbench.report.markdown import markdown_table, title
from gripbench.report.study import RenderContext

__all__ = ["render_comparison"]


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
