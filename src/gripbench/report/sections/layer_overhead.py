"""Solver time against overhead, rendered from the stored tables: tables, charts, Findings.

Render side of the split of :mod:`gripbench.harness.solver_split` (pandas and matplotlib
only, no solver import). The speed study's ``speed_flask`` (per model, path and mode) and
the solver matrix's ``solver_matrix_split`` (per entry, scenario and mode) hold, per wrench,
the wall time, the solver's own time (``Solution.solver_time``), the overhead (wall minus
solver) and gripbench's verification time. Each scenario gets one stacked bar chart
(solver and overhead per path and mode); :mod:`.layer_costs` says for each
modelling layer how many microseconds per wrench it adds and what share of the wall time
that is.
Tables stored before the solver times existed have no such columns: their sections say
"not measured", and so does the Finding.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from gripbench.harness.plots import figure, save_figure
from gripbench.report.markdown import markdown_table, title

__all__ = [
    "MATRIX_SPLIT_HEADING",
    "NOT_MEASURED",
    "SPEED_SPLIT_HEADING",
    "matrix_split",
    "plot_split",
    "render_matrix_split",
    "render_speed_split",
    "speed_split",
]

SPEED_SPLIT_HEADING = "Where the flask's wall time goes: the solver and the rest"
MATRIX_SPLIT_HEADING = "Where the solver matrix's wall time goes: the solver and the rest"
NOT_MEASURED = ("not measured: these stored tables predate `Solution.solver_time` (run the "
                "study again to measure it)")
_COLUMNS = ["wall_us", "solver_us", "overhead_us", "verification_us"]
_CALL = "(solver call)"


def _has_split(table: pd.DataFrame | None) -> bool:
    return table is not None and {"wall_us", "solver_us", "overhead_us"} <= set(table.columns)


def speed_split(flask: pd.DataFrame) -> pd.DataFrame | None:
    """Return the flask's split per model, path and mode (None: the table predates it).

    Columns ``model, path, mode, wall_us, solver_us, overhead_us, verification_us,
    solver_share`` (the solver's share of the wall time); the ``(solver call)`` pseudo path
    is left out (it is a solver time itself).
    """
    if not _has_split(flask):
        return None
    keep = flask[~flask["path"].str.endswith(_CALL)]
    keys = [k for k in ("model", "path", "mode") if k in keep.columns]
    out = keep[keys + [c for c in _COLUMNS if c in keep.columns]].reset_index(drop=True)
    out["solver_share"] = out["solver_us"] / out["wall_us"]
    return out


def matrix_split(split: pd.DataFrame | None) -> pd.DataFrame | None:
    """Return the solver matrix's split with a ``path`` column (None: not stored).

    ``path`` is ``formulation/backend/solver (objective)``.
    """
    if not _has_split(split):
        return None
    assert split is not None
    out = split.copy()
    out.insert(0, "path", [f"{r.formulation}/{r.backend}/{r.solver} ({r.objective})"
                           for r in split.itertuples()])
    out["solver_share"] = out["solver_us"] / out["wall_us"]
    return out


def plot_split(part: pd.DataFrame, heading: str) -> Figure:
    """One stacked bar chart: per path and mode, the solver's time and the overhead (us).

    A path whose solver time is not measured shows its wall time as overhead, hatched.
    """
    rows = part.sort_values(["mode", "wall_us"], ascending=[False, True])
    labels = [f"{p} ({m})" for p, m in zip(rows["path"], rows["mode"])]
    solver = rows["solver_us"].to_numpy(dtype=float)
    measured = np.isfinite(solver)
    solver = np.where(measured, solver, 0.0)
    rest = np.where(measured, rows["overhead_us"].to_numpy(dtype=float),
                    rows["wall_us"].to_numpy(dtype=float))
    fig = figure(8.0, 1.1 + 0.28 * len(rows), left=2.4, top=0.45)
    ax = fig.subplots()
    ax.barh(labels, solver, color="tab:blue", label="solver's own time")
    bars = ax.barh(labels, rest, left=solver, color="tab:gray", label="overhead (wall - solver)")
    for bar, ok in zip(bars, measured):
        if not ok:
            bar.set_hatch("//")
    ax.set_xlabel("per-wrench time (us, mean); hatched: solver time not reported")
    ax.set_title(heading, fontsize=9)
    ax.tick_params(axis="y", labelsize=7)
    ax.grid(True, axis="x", alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    return fig


def _charts(table: pd.DataFrame, by: Sequence[str], stem: str, what: str, ctx: Any
            ) -> list[str]:
    """Save one chart per scenario (``by`` columns) in ``ctx.out``; return their images.

    ``what`` is the chart's title with ``{}`` for the scenario.
    """
    lines: list[str] = []
    if ctx is None:  # rendered without a report folder: tables only
        return lines
    for key, part in table.groupby(list(by), sort=False):
        key = key if isinstance(key, tuple) else (key,)
        name = "-".join(str(k) for k in key)
        fig = plot_split(part, what.format(" ".join(str(k) for k in key))
                         + ": solver and overhead per wrench")
        for path in save_figure(fig, Path(ctx.out) / f"{stem}_{name}.png", ctx.formats):
            ctx.figures.append(path)
            if path.suffix == ".png":
                lines.append(f"![{path.name}]({path.name})")
    return lines


def render_speed_split(tables: dict[str, pd.DataFrame], ctx: Any) -> str:
    """Render the speed study's split: a table and one chart per flask model."""
    parts = [f"### {SPEED_SPLIT_HEADING}", ""]
    split = speed_split(tables["speed_flask"])
    if split is None:
        return "\n".join([*parts, f"Solver time: {NOT_MEASURED}."])
    parts += ["Per path and mode, the mean per-wrench wall time, the solver's own time "
              "(`Solution.solver_time`: what the solver reports, or a clock around exactly "
              "its call; docs/solver_time.md), the overhead (wall minus solver: the modelling "
              "layer, gripbench's validation, verification and Solution) and gripbench's "
              "verification alone. NaN: the backend reports no solver time.", "",
              title("Flask: wall, solver and overhead per wrench (us, means), by model, path "
                    "and mode"), markdown_table(split, ".3g"), ""]
    by = ["model"] if "model" in split else ["mode"]
    parts += _charts(split, by, "overhead_flask", "flask, soft-{}", ctx)
    return "\n".join(parts)


def render_matrix_split(tables: dict[str, pd.DataFrame], ctx: Any) -> str:
    """Render the solver matrix's split: a table and one chart per scenario."""
    parts = [f"### {MATRIX_SPLIT_HEADING}", ""]
    split = matrix_split(tables.get("solver_matrix_split"))
    if split is None:
        return "\n".join([*parts, f"Solver time: {NOT_MEASURED}."])
    cols = ["scenario", "path", "mode", "wrenches", *_COLUMNS, "solver_share"]
    parts += ["Per objective, formulation, backend and solver, scenario and mode: the mean "
              "per-wrench wall time, the solver's own time, the overhead (wall minus solver) "
              "and gripbench's verification (means over the wrenches, after an untimed first "
              "solve in each mode; means take a loaded machine's preemptions in full).",
              "", title("Solver matrix: wall, solver and overhead per wrench (us, means), by "
                        "scenario, path and mode"),
              markdown_table(split[cols], ".3g"), ""]
    parts += _charts(split, ["scenario"], "overhead_matrix", "solver matrix, {}", ctx)
    return "\n".join(parts)
