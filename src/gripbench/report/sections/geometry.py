"""The geometry section: inscribed ratio and volume fraction of the linearized sections.

From the table of :mod:`gripbench.studies.geometry` alone.
"""

from __future__ import annotations

import pandas as pd

from gripbench.report.markdown import markdown_table, title
from gripbench.report.study import RenderContext

__all__ = ["render_geometry"]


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
