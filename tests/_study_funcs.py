"""A custom study for the report tests: how a contributor adds a study and its section."""

from __future__ import annotations

import pandas as pd


def run_squares(config: dict, out) -> dict[str, pd.DataFrame]:
    """Run the study's experiment: a table of squares."""
    n = config["n"]
    return {"squares": pd.DataFrame({"k": range(n), "square": [k * k for k in range(n)]})}


def render_squares(tables: dict[str, pd.DataFrame], ctx) -> str:
    """Render the study's section from its stored table alone."""
    t = tables["squares"]
    return f"## Squares\n\nThe largest square is {int(t['square'].max())}."
