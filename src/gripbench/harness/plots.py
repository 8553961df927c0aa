"""PNG plots of a sweep: error against J, solve time against edges and against fingers.

Each function takes the tidy rows of a sweep, draws on a fresh
:class:`matplotlib.figure.Figure` (no global pyplot state) and returns it; the caller
saves it. Nothing is drawn for an empty selection: the functions return None then.

Every plot of gripbench (these, the report's, the speed study's, Fig. 3) starts from
:func:`figure`: fixed margins in inches instead of a layout engine, so that saving draws
the figure once (a constrained layout draws it two more times to measure its labels), and
is saved by :func:`save_png` at :data:`DPI`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter

from .columns import is_exact
from .metrics import error_summary

__all__ = [
    "DPI",
    "figure",
    "plot_error_vs_J",
    "plot_time_vs_edges",
    "plot_time_vs_fingers",
    "save_png",
]

DPI = 100
"""Resolution of the saved PNGs (dots per inch)."""


def save_png(fig: Figure, path: str | Path) -> Path:
    """Save ``fig`` as a PNG at :data:`DPI` (fast zlib level: the files are plots)."""
    path = Path(path)
    fig.savefig(path, dpi=DPI, pil_kwargs={"compress_level": 1})
    return path


def figure(
    width: float,
    height: float,
    *,
    left: float = 1.0,
    right: float = 0.15,
    bottom: float = 0.55,
    top: float = 0.45,
    wspace: float = 0.08,
    hspace: float = 0.3,
) -> Figure:
    """Make a figure of ``width x height`` inches with fixed margins (inches), no layout.

    ``wspace`` and ``hspace`` are the gaps between panels as fractions of a panel's size
    (as in :meth:`~matplotlib.figure.Figure.subplots_adjust`).
    """
    fig = Figure(figsize=(width, height))
    fig.subplots_adjust(left=left / width, right=1 - right / width, bottom=bottom / height,
                        top=1 - top / height, wspace=wspace, hspace=hspace)
    return fig


def plot_error_vs_J(
    df: pd.DataFrame, *, scenario: str, method: str = "polar_lp/highs", stat: str = "median"
) -> Figure | None:
    """Linearization error against ``J``, one line per ``K``, one panel per model (log y)."""
    summary = error_summary(df[(df["scenario"] == scenario) & (df["method"] == method)])
    if summary.empty:
        return None
    models = sorted(summary["model"].unique())
    fig = figure(5.0 * len(models), 4.0, top=0.6)
    axes = np.atleast_1d(fig.subplots(1, len(models), sharey=True))
    for ax, model in zip(axes, models):
        part = summary[summary["model"] == model]
        for K, rows in part.groupby("K"):
            rows = rows.sort_values("J")
            positive = rows[rows[stat] > 0]
            ax.plot(positive["J"], positive[stat], marker="o", label=f"K = {K}")
        ax.set_xscale("log", base=2)
        ax.set_yscale("log")
        ax.set_xticks(sorted(part["J"].unique()), [str(j) for j in sorted(part["J"].unique())])
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("J (edges per ring)")
        ks = sorted(part["K"].unique())
        ax.set_title(f"{scenario}, {_model_name(model)} (K = {', '.join(map(str, ks))})",
                     fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    axes[0].set_ylabel(f"{stat} relative excess of LP optimum")
    fig.suptitle(f"Linearization error of {method}, one line per K (nested J -> 2J, "
                 "K -> 2K never raise it)", fontsize=10)
    return fig


def _median_us(rows: pd.DataFrame, keys: list[str]) -> pd.DataFrame:
    timed = rows[rows["timing"].astype(bool) & rows["solve_time"].notna()]
    return (timed.groupby(keys)["solve_time"].median() * 1e6).rename("us").reset_index()


def _model_name(model: str | None) -> str:
    if model in ("linear", "elliptical"):
        return f"soft-{model}"
    return model or "all models"


def _modes(rows: pd.DataFrame, mode: str | None) -> tuple[pd.DataFrame, str]:
    if mode is None or "mode" not in rows.columns:
        return rows, ""
    return rows[rows["mode"] == mode], f", mode {mode}"


def plot_time_vs_edges(
    df: pd.DataFrame, *, scenario: str, model: str = "elliptical", mode: str | None = None
) -> Figure | None:
    """Median solve time per wrench against the number of edges, one panel per LP method.

    The x axis counts edges: primitive wrenches over all contacts (``n_primitives``). Each
    panel has one line per ``K`` (along ``J``); exact methods, which have no edges, are
    dashed horizontal lines in every panel.
    """
    rows, mode_text = _modes(df[(df["scenario"] == scenario) & (df["model"] == model)], mode)
    med = _median_us(rows, ["method", "J", "K", "n_primitives"])
    if med.empty:
        return None
    exact_mask = med["method"].str.split("/").str[0].map(is_exact)
    lin, exact = med[~exact_mask], med[exact_mask]
    methods = sorted(lin["method"].unique()) or ["exact"]
    fig = figure(4.2 * len(methods), 4.2, top=0.6)
    axes = np.atleast_1d(fig.subplots(1, len(methods), sharey=True))
    for ax, method in zip(axes, methods):
        for K, part in lin[lin["method"] == method].groupby("K"):
            part = part.sort_values("n_primitives")
            ax.plot(part["n_primitives"], part["us"], marker="o", label=f"K = {K}")
        for (name, part), color in zip(exact.groupby("method"), ("grey", "black", "brown")):
            ax.axhline(float(part["us"].median()), linestyle="--", color=color, alpha=0.7,
                       label=f"{name} (exact)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ticks = sorted(int(v) for v in lin["n_primitives"].unique())
        if ticks:
            shown = ticks if len(ticks) <= 6 else ticks[:: max(1, len(ticks) // 6)]
            ax.set_xticks(shown, [str(t) for t in shown])
            ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("edges (primitive wrenches over all contacts)")
        ax.set_title(method, fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    axes[0].set_ylabel("median solve time per wrench (us)")
    fig.suptitle(f"Solve time against edges ({scenario}, {_model_name(model)}{mode_text}; "
                 "one line per K along J)", fontsize=10)
    return fig


def plot_time_vs_fingers(
    df: pd.DataFrame, *, scenario: str = "random", model: str | None = None,
    J: int | None = None, K: int | None = None, mode: str | None = None,
) -> Figure | None:
    """Median solve time per wrench against the number of fingers ``m``, per method.

    Linearized methods are taken at one resolution (by default the largest ``J`` and
    ``K`` of the rows); exact methods at their only one.
    """
    rows = df[df["scenario"] == scenario]
    if model is not None:
        rows = rows[rows["model"] == model]
    rows, mode_text = _modes(rows, mode)
    lin_rows = rows[~rows["formulation"].map(is_exact)]
    if rows.empty:
        return None
    if not lin_rows.empty:
        J = int(lin_rows["J"].max()) if J is None else J
        K = int(lin_rows.loc[lin_rows["J"] == J, "K"].max()) if K is None else K
    keep = rows["formulation"].map(is_exact) | ((rows["J"] == J) & (rows["K"] == K))
    med = _median_us(rows[keep], ["method", "m"])
    if med.empty:
        return None
    fig = figure(6.5, 4.5, top=0.35)
    ax = fig.subplots()
    for method, part in med.groupby("method"):
        part = part.sort_values("m")
        style = "--" if is_exact(method.split("/")[0]) else "-"
        ax.plot(part["m"], part["us"], style, marker="o", label=method)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ms = sorted(int(m) for m in med["m"].unique())
    ax.set_xticks(ms, [str(m) for m in ms])
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("number of fingers m")
    ax.set_ylabel("median solve time per wrench (us)")
    ax.set_title(f"Solve time against fingers ({scenario}, {_model_name(model)}; LPs at "
                 f"J={J}, K={K}{mode_text})", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig
