"""The batch-speed section: ``socp/batch`` against ``socp/clarabel``, like against like.

From the ``batch_speed`` table of :mod:`gripbench.studies.batch_speed` alone.
"""

from __future__ import annotations

from typing import Any

import pandas as pd

from gripbench.report.markdown import markdown_table, title

__all__ = ["HEADING", "render_batch_speed", "speed_ratios"]

HEADING = "The exact SOCP batched by its structure against Clarabel"


def speed_ratios(table: pd.DataFrame) -> pd.DataFrame:
    """One row per case and mode: both per-wrench times and ``ratio = clarabel / batch``."""
    wide = table.pivot_table(index=["case", "model", "m", "mode"], columns="backend",
                             values="time_per_wrench").reset_index()
    wide.columns.name = None
    wide = wide.rename(columns={"batch": "batch_time", "clarabel": "clarabel_time"})
    wide["ratio"] = wide["clarabel_time"] / wide["batch_time"]
    extra = table[table["backend"] == "batch"].set_index(["case", "mode"])
    keyed = wide.set_index(["case", "mode"])
    for col in ("fallbacks", "max_rel_diff", "mean_iterations"):
        keyed[col] = extra[col]
    return keyed.reset_index().sort_values(["mode", "m", "model"]).reset_index(drop=True)


def render_batch_speed(tables: dict[str, pd.DataFrame], ctx: Any) -> str:
    """Return the section: per case and mode both per-wrench times and their ratio."""
    ratios = speed_ratios(tables["batch_speed"])
    return "\n".join([
        f"## {HEADING}", "",
        "`socp/batch` (an interior-point method for this problem's structure, 64 wrenches "
        "side by side in `solve_many`) and `socp/clarabel` (a kept Clarabel solver) timed "
        "side by side in one run on the flask and seeded random soft-finger grasps: "
        "`solve_many` over the whole batch (mode batch) and one `solve` per wrench (mode "
        "single), the fastest round counting. ratio: clarabel over batch (above 1: the batch "
        "backend is faster).", "",
        title("Exact SOCP per-wrench time (s): socp/batch against socp/clarabel, per case "
              "and mode"),
        markdown_table(ratios, ".3g"),
    ])
