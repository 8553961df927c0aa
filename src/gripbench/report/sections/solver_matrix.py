"""The solver matrix section and its Findings, rendered from the stored tables alone.

Render side of :mod:`gripbench.studies.solver_matrix` (pandas only, no solver import): the
``solver_matrix`` table (one row per objective x formulation x backend/solver) and the
``kept_osqp`` table (the kept OSQP model beside qpsolvers' OSQP, single and batch), the
``kept_daqp`` table (the kept, hot-started DAQP model beside qpsolvers' DAQP) and the
``solver_matrix_split`` table (wall, solver and overhead per entry, scenario and mode:
:mod:`.layer_overhead`).
"""

from __future__ import annotations

from typing import Any

import pandas as pd

from gripbench.report.markdown import markdown_table, title
from gripbench.report.sections.layer_overhead import render_matrix_split

__all__ = ["MATRIX", "kept_daqp_sentence", "matrix_findings", "render_solver_matrix",
           "solver_matrix_values"]

MATRIX = "Solver matrix: every objective on every formulation and solver"
"""Heading of the section (the Findings link to it)."""


def _best(rows: pd.DataFrame, min_success: float) -> pd.Series | None:
    good = rows[rows["success"] >= min_success]
    return None if good.empty else good.sort_values("sgm_single_us").iloc[0]


def _name(row: Any) -> str:
    return f"{row['formulation']}/{row['backend']}/{row['solver']}"


def matrix_findings(table: pd.DataFrame, min_success: float = 1.0) -> list[str]:
    """Write one sentence per objective, figures from ``table``.

    Each names the fastest fully successful combination (single mode) and the
    combinations that fell short of full success.
    """
    lines = []
    for objective, rows in table.groupby("objective", sort=False):
        best = _best(rows, min_success)
        failing = rows[rows["success"] < min_success]
        if best is None:
            lines.append(f"{objective}: no combination solved every wrench.")
            continue
        text = (
            f"{objective}: fastest fully successful combination {_name(best)} "
            f"({best['sgm_single_us']:.0f} us single, {best['sgm_batch_us']:.0f} us batch, "
            f"largest relative error {best['max_rel_error']:.1e})"
        )
        if not failing.empty:
            names = ", ".join(
                f"{r.formulation}/{r.backend}/{r.solver} ({r.success:.0%})"
                for r in failing.itertuples()
            )
            text += f"; below full success: {names}"
        lines.append(text + ".")
    return lines


def solver_matrix_values(tables: dict[str, pd.DataFrame]) -> dict[str, float]:
    """Return the numbers the Findings line states, by name (for ``findings.csv``)."""
    values: dict[str, float] = {}
    matrix = tables["solver_matrix"]
    for objective, rows in matrix.groupby("objective", sort=False):
        best = _best(rows, 1.0)
        if best is not None:
            values[f"{objective}_best_sgm_single_us"] = float(best["sgm_single_us"])
            values[f"{objective}_best_sgm_batch_us"] = float(best["sgm_batch_us"])
            values[f"{objective}_best_max_rel_error"] = float(best["max_rel_error"])
    kept = tables.get("kept_osqp")
    if kept is not None:
        for r in kept.itertuples():
            tail = f"_{r.n_points}" if "n_points" in kept else ""
            values[f"kept_osqp_speedup_{r.mode}{tail}"] = float(r.speedup)
            for part in ("previous", "cold"):
                if f"speedup_{part}" in kept:
                    values[f"kept_osqp_{part}_speedup_{r.mode}{tail}"] = \
                        float(getattr(r, f"speedup_{part}"))
    daqp = tables.get("kept_daqp")
    if daqp is not None:
        for r in daqp.itertuples():
            values[f"kept_daqp_speedup_{r.mode}"] = float(r.ratio)
        values["kept_daqp_mean_iterations"] = float(daqp["daqp_mean_iterations"].iloc[0])
        values["kept_daqp_cold_mean_iterations"] = float(
            daqp["daqp_cold_mean_iterations"].iloc[0])
        values["kept_daqp_max_rel_diff"] = float(daqp["rel_diff_daqp"].max())
    return values


def _trajectory_part(rows: pd.DataFrame) -> str:
    """Say one trajectory's speedups (and what makes them) in words."""
    text = ", ".join(f"{r.speedup:.2f}x {r.mode}" for r in rows.itertuples())
    first = rows.iloc[0]
    if "n_points" in rows:
        runs = int(first["runs"]) if "runs" in rows else 1
        which = (f"{first['wrenches']} consecutive wrenches" if runs == 1 else
                 f"{first['wrenches']} wrenches in {runs} runs of consecutive ones")
        text = f"along the {first['n_points']}-point trajectory ({which}) {text}"
    if "speedup_previous" in rows:
        text += "; warm started from OSQP's last iterate only (not extrapolated) " + ", ".join(
            f"{r.speedup_previous:.2f}x {r.mode}" for r in rows.itertuples())
    if "speedup_cold" in rows:
        text += "; without the warm start " + ", ".join(
            f"{r.speedup_cold:.2f}x {r.mode}" for r in rows.itertuples())
    if "osqp_iterations" in rows:
        previous = (f"{first['osqp_previous_iterations']:.0f} (kept, last iterate), "
                    if "osqp_previous_iterations" in rows else "")
        text += (f"; mean OSQP iterations per wrench {first['qpsolvers_iterations']:.0f} "
                 f"(qpsolvers), {first['osqp_iterations']:.0f} (kept, extrapolated), {previous}"
                 f"{first['osqp_cold_iterations']:.0f} (kept, cold)")
    if "osqp_repaired" in rows:
        text += (f"; repaired on OSQP's active-set guess {first['qpsolvers_repaired']:.0%} "
                 f"(qpsolvers), {first['osqp_repaired']:.0%} (kept)")
    if "osqp_resolves" in rows:
        text += (f"; solved again tighter {first['qpsolvers_resolves']:.0%} (qpsolvers), "
                 f"{first['osqp_resolves']:.0%} (kept) of the wrenches")
    return text


def kept_sentence(kept: pd.DataFrame) -> str:
    """Return the kept-OSQP comparison in words, figures from ``kept``."""
    groups = [rows for _, rows in kept.groupby("n_points", sort=False)] \
        if "n_points" in kept else [kept]
    accuracy = "at the same tolerances"
    if "eps" in kept:
        accuracy = (f"both at eps {kept['eps'].iloc[0]:g} with polishing (an answer that is "
                    "not polished or fails the verification is solved exactly on OSQP's "
                    "active-set guess, or else again at tighter tolerances)")
    text = (
        "qp/osqp (one OSQP model per grasp, bounds updated, warm started from the answer "
        "extrapolated along the trajectory where the new wrench continues it) against "
        f"qp/qpsolvers with OSQP {accuracy}, per wrench on the flask: "
        + "; and ".join(_trajectory_part(rows) for rows in groups)
        + f" (largest relative difference of the optima {kept['max_rel_diff'].max():.1e}"
    )
    if "max_rel_error" in kept:
        text += f", against OSQP at 1e-10 {kept['max_rel_error'].max():.1e}"
    return text + ")."


def render_solver_matrix(tables: dict[str, pd.DataFrame], ctx: Any) -> str:
    """Return the solver matrix section: the table, its findings and the kept-OSQP comparison."""
    matrix = tables["solver_matrix"]
    parts = [
        f"## {MATRIX}", "",
        "Per objective, formulation, backend and solver, on the flask (elliptical) and seeded "
        "random grasps of mixed contact types: success (verified solutions among the wrenches "
        "the reference solves), shifted geometric mean of the per-wrench time (shift 10 us) "
        "single (`solve`) and batch (`solve_many`), and the largest relative error of the "
        "objective against a tight-tolerance reference of the same problem (HiGHS for the "
        "LPs, Clarabel at 1e-10 for the QP and the SOCP).", "",
        title("Solver matrix (times in us per wrench)"),
        markdown_table(matrix, ".3g"), "",
        *[f"- {line}" for line in matrix_findings(matrix)],
    ]
    kept = tables.get("kept_osqp")
    if kept is not None:
        work = [c for c in kept.columns
                if c.endswith(("_iterations", "_repaired", "_resolves"))]
        keys = [c for c in ("mode", "n_points") if c in kept]
        parts += ["", title("Kept OSQP model against qpsolvers' OSQP on the flask "
                            "(us per wrench)"),
                  markdown_table(kept.drop(columns=work), ".3g")]
        if work:
            parts += ["", title("The same runs: mean OSQP iterations per wrench and the "
                                "shares of wrenches repaired and solved again"),
                      markdown_table(kept[keys + work], ".3g")]
        parts += ["", kept_sentence(kept)]
    daqp = tables.get("kept_daqp")
    if daqp is not None and not daqp.empty:
        parts += ["", title("Kept DAQP model (qp/daqp, hot started) against qpsolvers' DAQP "
                            "on the flask (us per wrench)"),
                  markdown_table(daqp, ".3g"), "", kept_daqp_sentence(daqp)]
    parts += ["", render_matrix_split(tables, ctx)]
    return "\n".join(parts)


def kept_daqp_sentence(daqp: pd.DataFrame) -> str:
    """Return the kept-DAQP comparison in words, figures from ``daqp``."""
    first = daqp.iloc[0]
    ratios = ", ".join(f"{r.ratio:.2f}x {r.mode}" for r in daqp.itertuples())
    return (
        f"qp/daqp (one DAQP model per grasp, the working set carried from wrench to wrench) "
        f"against qp/qpsolvers with DAQP (set up afresh on every call), elliptical flask, "
        f"J = {int(first['J'])}, K = {int(first['K'])}, {int(first['n_points'])}-point "
        f"trajectory: {ratios}; DAQP iterations per wrench {first['daqp_mean_iterations']:.2f}"
        f" after the first ({int(first['daqp_first_iterations'])}), "
        f"{first['daqp_cold_mean_iterations']:.1f} from an empty working set; optima within "
        f"{daqp['rel_diff_daqp'].max():.1e} of Clarabel's at tight tolerance.")
