"""PNG plots of a sweep: error against J, solve time against edges and against fingers.

Each function takes the tidy rows of a sweep, draws on a fresh
:class:`matplotlib.figure.Figure` (no global pyplot state) and returns it; the caller
saves it. Nothing is drawn for an empty selection: the functions return None then.

Every plot of gripbench (these, the report's, the speed study's, Fig. 3) starts from
:func:`figure`: fixed margins in inches instead of a layout engine, so that saving draws
the figure once (a constrained layout draws it two more times to measure its labels), and
is saved by :func:`save_figure` (or :func:`save_png`): PNG at :data:`DPI` for the report,
and every format asked for (``png``, ``pdf``, ``svg``) at :data:`PRINT_DPI` when a paper
needs them. Legends stand below the axes (:func:`legend_below`), never on the data; log
axes carry plain numbers (:func:`plain_log_ticks`), not powers of ten.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, NullFormatter

from gripbench.harness.columns import exact_methods, exact_rows
from gripbench.harness.metrics import error_summary

__all__ = [
    "DPI",
    "FORMATS",
    "PRINT_DPI",
    "figure",
    "legend_below",
    "legend_rows",
    "parse_formats",
    "plain_log_ticks",
    "plot_error_vs_J",
    "plot_time_vs_edges",
    "plot_time_vs_fingers",
    "save_figure",
    "save_png",
]

DPI = 100
"""Resolution of the report's PNGs (dots per inch): a screen's."""
PRINT_DPI = 300
"""Resolution of every file written for print (``--format``): a journal's minimum."""
FORMATS = ("png", "pdf", "svg")
"""Plot formats gripbench writes."""


def parse_formats(text: str | None) -> tuple[str, ...]:
    """Return the formats of ``"png,pdf"`` (None: PNG only); ValueError for an unknown one."""
    if text is None:
        return ("png",)
    formats = tuple(dict.fromkeys(f.strip().lower() for f in str(text).split(",") if f.strip()))
    bad = [f for f in formats if f not in FORMATS]
    if bad or not formats:
        raise ValueError(f"plot formats must be a comma-separated list of {', '.join(FORMATS)}"
                         f", got {text!r}")
    return formats


def save_png(fig: Figure, path: str | Path) -> Path:
    """Save ``fig`` as a PNG at :data:`DPI` (fast zlib level: the files are plots)."""
    path = Path(path)
    fig.savefig(path, dpi=DPI, pil_kwargs={"compress_level": 1})
    return path


def save_figure(fig: Figure, path: str | Path, formats: tuple[str, ...] = ("png",)
                ) -> list[Path]:
    """Save ``fig`` as ``path`` (a ``.png``) and beside it in every other format asked for.

    ``formats == ("png",)`` (the report's default): one PNG at :data:`DPI`. Otherwise every
    listed format at :data:`PRINT_DPI` (the PNG too: it is then meant for print); the PNG
    is always written, since the Markdown report shows it. Returns the paths written.
    """
    path = Path(path)
    if tuple(formats) == ("png",):
        return [save_png(fig, path)]
    out = []
    for fmt in dict.fromkeys(("png", *formats)):
        target = path.with_suffix(f".{fmt}")
        if fmt == "png":
            fig.savefig(target, dpi=PRINT_DPI, pil_kwargs={"compress_level": 1})
        else:
            fig.savefig(target, dpi=PRINT_DPI)
        out.append(target)
    return out


def plain_log_ticks(ax: Any, axis: str = "both") -> None:
    """Label the log axes of ``ax`` with plain numbers (``20``, ``0.01``), no minor labels."""
    fmt = FuncFormatter(lambda v, _pos: f"{v:g}")
    for name in ("x", "y") if axis == "both" else (axis,):
        target = getattr(ax, f"{name}axis")
        if getattr(ax, f"get_{name}scale")() == "log":
            target.set_major_formatter(fmt)
            target.set_minor_formatter(NullFormatter())


def legend_below(fig: Figure, axes: Any, ncol: int = 4, fontsize: float = 7) -> None:
    """One legend for the figure, centred below the axes (it covers no data).

    The labels of every axis are gathered (each label once, so that one parameter keeps
    one colour in the legend); the figure's bottom margin must leave room for it
    (about 0.22 inch per row of ``ncol`` entries below the x label).
    """
    handles, labels = [], []
    for ax in np.atleast_1d(axes).ravel():
        for h, label in zip(*ax.get_legend_handles_labels()):
            if label not in labels:
                handles.append(h)
                labels.append(label)
    if labels:
        fig.legend(handles, labels, loc="lower center", ncol=min(ncol, len(labels)),
                   fontsize=fontsize, frameon=False)


def legend_rows(n_labels: int, ncol: int = 4) -> float:
    """Inches below the x label that :func:`legend_below` needs for ``n_labels`` entries."""
    return 0.22 * -(-n_labels // ncol)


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
    fig = figure(5.0 * len(models), 4.0, top=0.6,
                 bottom=0.6 + legend_rows(summary["K"].nunique()))
    axes = np.atleast_1d(fig.subplots(1, len(models), sharey=True))
    colour = {k: f"C{i}" for i, k in enumerate(sorted(summary["K"].unique()))}  # K's, all panels
    for ax, model in zip(axes, models):
        part = summary[summary["model"] == model]
        for K, rows in part.groupby("K"):
            rows = rows.sort_values("J")
            positive = rows[rows[stat] > 0]
            ax.plot(positive["J"], positive[stat], marker="o", label=f"K = {K}",
                    color=colour[K])
        ax.set_xscale("log", base=2)
        ax.set_yscale("log")
        ax.set_xticks(sorted(part["J"].unique()), [str(j) for j in sorted(part["J"].unique())])
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("J (edges per ring)")
        ks = sorted(part["K"].unique())
        ax.set_title(f"{scenario}, {_model_name(model)} (K = {', '.join(map(str, ks))})",
                     fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
        plain_log_ticks(ax, "y")
    legend_below(fig, axes)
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
    exact_mask = med["method"].isin(exact_methods(rows))
    lin, exact = med[~exact_mask], med[exact_mask]
    methods = sorted(lin["method"].unique()) or ["exact"]
    n_labels = lin["K"].nunique() + exact["method"].nunique()
    fig = figure(4.2 * len(methods), 4.2, top=0.6, bottom=0.6 + legend_rows(n_labels))
    axes = np.atleast_1d(fig.subplots(1, len(methods), sharey=True))
    colour = {k: f"C{i}" for i, k in enumerate(sorted(lin["K"].unique()))}  # K's, all panels
    for ax, method in zip(axes, methods):
        for K, part in lin[lin["method"] == method].groupby("K"):
            part = part.sort_values("n_primitives")
            ax.plot(part["n_primitives"], part["us"], marker="o", label=f"K = {K}",
                    color=colour[K])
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
        plain_log_ticks(ax, "y")
    legend_below(fig, axes)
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
    exact = exact_rows(rows)
    lin_rows = rows[~exact]
    if rows.empty:
        return None
    if not lin_rows.empty:
        J = int(lin_rows["J"].max()) if J is None else J
        K = int(lin_rows.loc[lin_rows["J"] == J, "K"].max()) if K is None else K
    keep = exact | ((rows["J"] == J) & (rows["K"] == K))
    med = _median_us(rows[keep], ["method", "m"])
    if med.empty:
        return None
    exact_names = exact_methods(rows)
    fig = figure(6.5, 4.5, top=0.35, bottom=0.6 + legend_rows(med["method"].nunique(), 3))
    ax = fig.subplots()
    for method, part in med.groupby("method"):
        part = part.sort_values("m")
        style = "--" if method in exact_names else "-"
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
    plain_log_ticks(ax, "y")
    legend_below(fig, ax, ncol=3, fontsize=8)
    return fig
