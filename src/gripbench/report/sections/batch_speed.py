"""The batch-speed section: ``socp/batch`` against ``socp/clarabel``, like against like.

From the ``batch_speed`` table of :mod:`gripbench.studies.batch_speed` alone.
"""

from __future__ import annotations

from typing import Any

import pandas as pd

from gripbench.report.markdown import markdown_table, title

__all__ = ["HEADING", "model_gap", "render_batch_speed", "speed_ratios"]

HEADING = "The exact SOCP batched by its structure against Clarabel"


def speed_ratios(table: pd.DataFrame) -> pd.DataFrame:
    """One row per case and mode: both per-wrench times, ``ratio = clarabel / batch``.

    Also the batch backend's own columns: ``fallbacks``, ``max_rel_diff``,
    ``mean_iterations``, its solver time per wrench (``batch_solver``: the compiled
    kernel's share) and that time per Newton step (``step_time``).
    """
    wide = table.pivot_table(index=["case", "model", "m", "mode"], columns="backend",
                             values="time_per_wrench").reset_index()
    wide.columns.name = None
    wide = wide.rename(columns={"batch": "batch_time", "clarabel": "clarabel_time"})
    wide["ratio"] = wide["clarabel_time"] / wide["batch_time"]
    extra = table[table["backend"] == "batch"].set_index(["case", "mode"])
    keyed = wide.set_index(["case", "mode"])
    for col in ("fallbacks", "max_rel_diff", "mean_iterations"):
        keyed[col] = extra[col]
    keyed["batch_solver"] = extra["solver_per_wrench"]
    keyed["step_time"] = extra["solver_per_wrench"] / extra["mean_iterations"]
    return keyed.reset_index().sort_values(["mode", "m", "model"]).reset_index(drop=True)


def model_gap(ratios: pd.DataFrame) -> pd.DataFrame:
    """Soft-linear against elliptical on ``socp/batch``, per mode, for every grasp with both.

    One row per grasp (the case name without its model) and mode: ``linear_time``,
    ``elliptical_time`` and their ratio ``linear_over_elliptical`` (above 1: soft-linear is
    slower), with the Newton steps and the kernel time per step of both, which say whether a
    gap comes from more steps or from dearer ones. Empty when no grasp has both models.
    """
    rows = ratios.assign(grasp=ratios["case"].str.replace(r"-(linear|elliptical)$", "",
                                                          regex=True))
    cols = ["batch_time", "mean_iterations", "step_time"]
    wide = rows.pivot_table(index=["grasp", "mode"], columns="model", values=cols)
    if "linear" not in wide.columns.get_level_values(1) \
            or "elliptical" not in wide.columns.get_level_values(1):
        return pd.DataFrame(columns=["grasp", "mode", "linear_time", "elliptical_time",
                                     "linear_over_elliptical"])
    out = pd.DataFrame({
        "linear_time": wide[("batch_time", "linear")],
        "elliptical_time": wide[("batch_time", "elliptical")],
        "linear_over_elliptical": wide[("batch_time", "linear")]
        / wide[("batch_time", "elliptical")],
        "linear_steps": wide[("mean_iterations", "linear")],
        "elliptical_steps": wide[("mean_iterations", "elliptical")],
        "linear_step_time": wide[("step_time", "linear")],
        "elliptical_step_time": wide[("step_time", "elliptical")],
    }).dropna().reset_index()
    return out


def render_batch_speed(tables: dict[str, pd.DataFrame], ctx: Any) -> str:
    """Return the section: per case and mode both per-wrench times and their ratio."""
    ratios = speed_ratios(tables["batch_speed"])
    parts = [
        f"## {HEADING}", "",
        "`socp/batch` (an interior-point method for this problem's structure, 64 wrenches "
        "side by side in `solve_many`) and `socp/clarabel` (a kept Clarabel solver) timed "
        "side by side in one run on the flask and seeded random soft-finger grasps: "
        "`solve_many` over the whole batch (mode batch) and one `solve` per wrench (mode "
        "single), the fastest round counting. ratio: clarabel over batch (above 1: the batch "
        "backend is faster); batch_solver: socp/batch's kernel time per wrench; step_time: "
        "that time per Newton step.", "",
        title("Exact SOCP per-wrench time (s): socp/batch against socp/clarabel, per case "
              "and mode"),
        markdown_table(ratios, ".3g"),
    ]
    gap = model_gap(ratios)
    if len(gap):
        parts += [
            "", "The two soft-finger models on the same grasp, `socp/batch` only: the "
            "soft-linear cone takes five variables per contact (a friction cone and two "
            "spin rows) where the elliptical one takes four in one cone, so each Newton "
            "step costs more; the steps and step times say which part a gap comes from.",
            "",
            title("socp/batch, soft-linear against elliptical per grasp and mode (times in s)"),
            markdown_table(gap, ".3g"),
        ]
    return "\n".join(parts)
