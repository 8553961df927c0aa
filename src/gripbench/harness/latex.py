r"""Paper-ready LaTeX tables: escaped, readable column names with units, caption and label.

:func:`latex_table` turns a stored table into a booktabs ``table`` float that a LaTeX
engine compiles as it is: every cell and column name is escaped (``_``, ``%``, ``&``,
``#``, ``$``, ``{``, ``}``, ``~``, ``^``, ``\``), column names are spelt out with their
units (``median_us`` becomes "median ($\mu$s)"), and only the columns a paper would print
are kept (:data:`PAPER_COLUMNS` for the tables gripbench writes; bookkeeping columns are
dropped from any other). The CSV beside it keeps every column.
"""

from __future__ import annotations

import re

import numpy as np
import pandas as pd

__all__ = [
    "BOOKKEEPING", "CAPTIONS", "MAX_COLUMNS", "NAMES", "PAPER_COLUMNS", "column_title",
    "escape_latex", "latex_table",
]

_SPECIALS = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#",
             "_": r"\_", "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}",
             "^": r"\textasciicircum{}"}
_PATTERN = re.compile("|".join(re.escape(k) for k in _SPECIALS))

MAX_COLUMNS = 9
"""Columns of a LaTeX table of a table not in :data:`PAPER_COLUMNS` (the first ones kept)."""

PAPER_COLUMNS: dict[str, list[str]] = {
    "speed_flask": ["model", "path", "mode", "median_us", "q25_us", "q75_us",
                    "exact_over_path"],
    "speed_fingers": ["m", "n_primitives", "path", "mode", "median_us", "exact_over_path"],
    "speed_resolution": ["J", "K", "n_primitives", "path", "mode", "median_us"],
    "speed_fits": ["path", "mode", "variable", "exponent", "r2", "range"],
    "timing_summary": ["scenario", "model", "method", "J", "K", "mode", "median_us",
                       "sgm_us", "ratio_to_exact"],
    "route_costs": ["scenario", "model", "m", "J", "K", "n_primitives", "auto_route",
                    "auto_us", "socp_batch_us", "socp_clarabel_us", "auto_over_exact"],
    "flask_comparison": ["model", "formulation", "backend", "min_total", "max_total",
                         "median_solve_time", "time_ratio"],
    "solver_matrix": ["objective", "formulation", "backend", "solver", "success",
                      "sgm_single_us", "sgm_batch_us", "max_rel_error"],
    "findings": ["kind", "claim", "verdict", "name", "value"],
    "quality_ranking": ["J", "K", "n_grasps", "kendall_tau", "median_error", "max_error"],
    "fig3_smoothness": ["model", "formulation", "J", "K", "largest_step_N",
                        "total_variation_N", "largest_spin_step_Nmm"],
    "degenerate_face": ["recovery", "used", "face_size", "face_rank", "status",
                        "min_coefficient", "total_normal_force", "primal_optimum"],
}
"""The columns printed in each table's LaTeX file (the order they are printed in)."""

CAPTIONS: dict[str, str] = {
    "speed_flask": "Per-wrench time on the whirling flask by path and mode (median and "
                   "quartiles); exact/path: the fastest exact path of the same mode over it.",
    "speed_fingers": "Per-wrench time against the number of fingers m (random soft-linear "
                     "grasps, J = 10, K = 1).",
    "speed_resolution": "Per-wrench time against the resolution J, K (flask, soft-elliptical).",
    "speed_fits": "Growth exponents: least-squares slope of log time on log m or log N.",
    "timing_summary": "Per-wrench solve time of the sweeps by method and mode.",
    "route_costs": "The fast backend's automatic route against the exact SOCP, batch.",
    "flask_comparison": "Every formulation and backend on the flask: optimum range and time.",
    "solver_matrix": "Every objective on every formulation and solver: success, time, error.",
    "findings": "The numbers the report's Findings state.",
    "quality_ranking": "Linearized against exact Ferrari-Canny epsilon: error and ranking.",
    "fig3_smoothness": "Smoothness of the flask's contact forces over one period.",
    "degenerate_face": "Step 4 of the paper on a degenerate face: recovery of the "
                       "coefficients.",
}
"""Captions of the tables gripbench writes (others get one made from their name)."""

NAMES: dict[str, str] = {
    "exact_over_path": "exact/path", "ratio_to_exact": "ratio to exact",
    "auto_over_exact": "auto/exact", "r2": "$r^2$", "kendall_tau": r"Kendall $\tau$",
    "n_primitives": "N", "n_grasps": "grasps", "sgm_us": r"sgm ($\mu$s)",
    "median_solve_time": "median time (s)", "time_ratio": "time ratio",
    "min_total": "min total (N)", "max_total": "max total (N)",
    "rel_error": "relative error", "max_rel_error": "max relative error",
    "max_rel_diff": "max relative difference", "socp_batch_us": r"socp/batch ($\mu$s)",
    "socp_clarabel_us": r"socp/clarabel ($\mu$s)", "auto_us": r"auto ($\mu$s)",
    "sgm_single_us": r"single, sgm ($\mu$s)", "sgm_batch_us": r"batch, sgm ($\mu$s)",
}
"""Column titles spelt out (LaTeX already); other names follow :func:`column_title`."""

_UNITS = (("_us", r"$\mu$s"), ("_ms", "ms"), ("_Nmm", "N mm"), ("_N", "N"), ("_s", "s"))

BOOKKEEPING = frozenset({
    "task_key", "task_rows", "task_run", "message", "note", "timing", "vectorized",
    "n_samples", "rounds", "single_every", "all_found", "route", "p_value",
})
"""Columns a paper does not print (kept in the CSV)."""


def escape_latex(text: object) -> str:
    """Escape every LaTeX special character of ``text`` (``_``, ``%``, ``&`` and the rest)."""
    return _PATTERN.sub(lambda m: _SPECIALS[m.group(0)], str(text))


def column_title(name: str) -> str:
    """Return a readable, escaped LaTeX column title with its unit (``median_us``: median (us))."""
    if name in NAMES:
        return NAMES[name]
    for suffix, unit in _UNITS:
        if name.endswith(suffix) and len(name) > len(suffix):
            return f"{escape_latex(name[: -len(suffix)].replace('_', ' '))} ({unit})"
    return escape_latex(name.replace("_", " "))


def _columns(frame: pd.DataFrame, name: str) -> list[str]:
    if name in PAPER_COLUMNS:
        return [c for c in PAPER_COLUMNS[name] if c in frame.columns]
    return [c for c in frame.columns if c not in BOOKKEEPING][:MAX_COLUMNS]


def _cell(value: object) -> str:
    if value is None or (isinstance(value, float) and pd.isna(value)):
        return "--"
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, float):
        return escape_latex(f"{value:.4g}")
    return escape_latex(value)


def latex_table(frame: pd.DataFrame, name: str, caption: str | None = None) -> str:
    """Return ``frame`` as a compilable booktabs ``table`` float, labelled ``tab:<name>``.

    Parameters
    ----------
    frame : DataFrame
    name : str
        The table's name (``speed_flask``): picks the printed columns and caption, and
        makes the label (``tab:speed-flask``).
    caption : str, optional
        Overrides :data:`CAPTIONS`.
    """
    cols = _columns(frame, name)
    shown = frame[cols]
    numeric = [pd.api.types.is_numeric_dtype(shown[c]) and not pd.api.types.is_bool_dtype(
        shown[c]) for c in cols]
    spec = "".join("r" if n else "l" for n in numeric)
    text = caption or CAPTIONS.get(name) or f"Table {name.replace('_', ' ')}."
    lines = [r"\begin{table}[htbp]", r"\centering", rf"\caption{{{escape_latex(text)}}}",
             rf"\label{{tab:{re.sub(r'[^A-Za-z0-9]+', '-', name)}}}",
             rf"\begin{{tabular}}{{{spec}}}", r"\toprule",
             " & ".join(column_title(c) for c in cols) + r" \\", r"\midrule"]
    for row in shown.itertuples(index=False):
        lines.append(" & ".join(_cell(v) for v in row) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}", r"\end{table}"]
    return "\n".join(lines) + "\n"
