"""The Findings on what each modelling layer costs, from the stored split tables.

For each modelling layer (cvxpy over Clarabel, qpsolvers over each QP solver, the kept OSQP
and Clarabel models, gripbench's own layer around its kernels) the microseconds per wrench
it adds to the solver's own time (wall minus solver) and their share of the wall time,
read from the solver matrix's ``solver_matrix_split`` and the speed study's
``speed_flask`` (:mod:`~.layer_overhead`); a "not measured" Finding where those
studies' tables were stored before ``Solution.solver_time`` existed.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from gripbench.report.sections.layer_overhead import (
    MATRIX_SPLIT_HEADING,
    NOT_MEASURED,
    SPEED_SPLIT_HEADING,
    matrix_split,
    speed_split,
)
from gripbench.report.verdict import Finding, g

__all__ = ["layer_findings"]


def _pick(table: pd.DataFrame, mode: str, **where: str) -> pd.Series | None:
    rows = table[table["mode"] == mode]
    for col, value in where.items():
        rows = rows[rows[col] == value]
    return None if rows.empty else rows.iloc[0]


def _said(row: pd.Series | None, values: dict[str, float], key: str, short: bool = False
          ) -> str:
    """``"<overhead> us (<share> %)"`` of a row (``short``: ``"<overhead> (<share>%)"``).

    Its numbers go into ``values``; "not measured" where the row has no solver time.
    """
    if row is None or not np.isfinite(row["solver_us"]):
        return "not measured"
    share = float(row["overhead_us"] / row["wall_us"])
    values[f"{key}_overhead_us"] = float(row["overhead_us"])
    values[f"{key}_overhead_share"] = share
    values[f"{key}_wall_us"] = float(row["wall_us"])
    us = float(row["overhead_us"])
    said = g(us, 3) if abs(us) < 1000 else f"{us:.0f}"  # 1970, not 1.97e+03
    if short:
        return f"{said} ({100 * share:.0f}%)"
    return f"{said} us ({100 * share:.0f} %)"


def _matrix_layers(split: pd.DataFrame, section: str) -> list[Finding]:
    """Find the costs of cvxpy over Clarabel, qpsolvers over each solver, the kept models."""
    out = []
    flask = split[split["scenario"] == "flask"] if "flask" in set(split["scenario"]) else split
    where = " on the flask" if "flask" in set(split["scenario"]) else ""
    values: dict[str, float] = {}
    cvx = [(mode, _pick(flask, mode, formulation="socp", backend="cvxpy", solver="clarabel",
                        objective="sum_normal")) for mode in ("single", "batch")]
    kept = [(mode, _pick(flask, mode, formulation="socp", backend="clarabel",
                         objective="sum_normal")) for mode in ("single", "batch")]
    if cvx[0][1] is not None:
        bits = "; ".join(f"{mode} {_said(row, values, f'cvxpy_clarabel_{mode}')}"
                         for mode, row in cvx)
        same = "; ".join(f"{mode} {_said(row, values, f'kept_clarabel_{mode}')}"
                         for mode, row in kept if row is not None)
        text = (f"socp/cvxpy/clarabel{where} (sum_normal): wall minus Clarabel's own time "
                f"per wrench {bits}; on the kept Clarabel solver (socp/clarabel) {same}.")
        out.append(Finding("cvxpy over Clarabel: what the modelling layer adds per wrench "
                           "(wall minus solver time, share of the wall time).", text, section,
                           values, source=("solver_matrix_split",)))
    qp = flask[(flask["formulation"] == "qp") & (flask["mode"] == "single")]
    if not qp.empty:
        values = {}
        listed = [(r.solver if r.backend == "qpsolvers" else f"kept qp/{r.backend}") + " "
                  + _said(pd.Series(r._asdict()), values, f"{r.backend}_{r.solver}_single",
                          short=True)
                  for r in qp.sort_values("overhead_us").itertuples()]
        text = (f"qp/qpsolvers{where} (norm2, single), wall minus the solver's own time, us "
                "per wrench (share of the wall): " + "; ".join(listed) + ".")
        out.append(Finding("qpsolvers over each QP solver, and the kept models: what the "
                           "layer adds per wrench.", text, section, values,
                           source=("solver_matrix_split",)))
    return out


def _own_layers(split: pd.DataFrame, section: str) -> list[Finding]:
    """Find the cost of gripbench's own layer around its kernels on the flask."""
    model = "linear" if "model" in split and "linear" in set(split["model"]) else None
    part = split[split["model"] == model] if model else split
    values: dict[str, float] = {}
    bits = []
    for path in ("polar_lp/fast", "socp/batch", "socp/clarabel"):
        said = []
        for mode in ("single", "batch"):
            row = _pick(part, mode, path=path)
            if row is None:
                continue
            key = f"{path.replace('/', '_')}_{mode}"
            text = _said(row, values, key)
            if np.isfinite(row.get("verification_us", np.nan)):
                values[f"{key}_verification_us"] = float(row["verification_us"])
                text += f", verification {g(float(row['verification_us']), 2)} us"
            said.append(f"{mode} {text}")
        if said:
            bits.append(f"{path} " + ", ".join(said))
    if not bits:
        return []
    flask = f"flask ({model})" if model else "flask"
    return [Finding("gripbench's own layer (validation, verification, Solution) around its "
                    "compiled kernels and the kept Clarabel solver.",
                    f"{flask}, wall minus solver per wrench: " + "; ".join(bits) + ".",
                    section, values, source=("speed_flask",))]


def layer_findings(tables: dict[str, dict[str, pd.DataFrame]]) -> list[Finding]:
    """For each modelling layer: the microseconds per wrench it adds and their share.

    From the solver matrix's split (cvxpy over Clarabel, qpsolvers over each solver, the kept
    OSQP and Clarabel models) and the speed study's flask table (gripbench's own kernels);
    a "not measured" Finding where those studies ran before solver times were stored.
    """
    out: list[Finding] = []
    stale = []
    if "solver_matrix" in tables:
        split = matrix_split(tables["solver_matrix"].get("solver_matrix_split"))
        if split is None:
            stale.append("solver_matrix")
        else:
            out += _matrix_layers(split, MATRIX_SPLIT_HEADING)
    if "speed" in tables:
        flask = speed_split(tables["speed"]["speed_flask"])
        if flask is None:
            stale.append("speed_flask")
        else:
            out += _own_layers(flask, SPEED_SPLIT_HEADING)
    if stale:
        out.append(Finding("What each modelling layer adds to the solver's own time.",
                           f"Solver time {NOT_MEASURED.split(':')[0]} in the stored "
                           f"{' and '.join(stale)} tables (they predate "
                           "Solution.solver_time).", "", {}, source=tuple(stale)))
    return out
