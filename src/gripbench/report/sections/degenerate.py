"""The degenerate-face section: the paper"s step 4 beside gripbench"s recovery.

From the table of :mod:`gripbench.studies.degenerate` alone.
"""

from __future__ import annotations

import pandas as pd

from gripbench.report.markdown import markdown_table, title
from gripbench.report.study import RenderContext

__all__ = ["render_degenerate"]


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
