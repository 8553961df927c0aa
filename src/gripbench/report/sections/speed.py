"""The speed section: the tables of :mod:`gripbench.studies.speed` rendered (Markdown, plots).

Rendering needs only the stored tables (``speed_flask``, ``speed_fingers``,
``speed_resolution``, ``speed_fits``), never a solver. Every ratio is like against like:
the fastest exact path over the fast LP in the same mode, exact as the table's ``exact``
column says (its method's class decided when the study ran).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter

from gripbench.harness.plots import figure, plain_log_ticks, save_figure
from gripbench.report.markdown import dash_exact, markdown_table, title
from gripbench.report.sections.layer_overhead import NOT_MEASURED, render_speed_split, speed_split

__all__ = [
    "SPEED_TABLES",
    "exact_batch_ratios",
    "exact_rows",
    "fingers_ratios",
    "format_flask",
    "like_ratios",
    "render_speed",
    "speed_markdown",
    "speed_plots",
]

FAST = "polar_lp/fast"
SINGLE, BATCH = "single", "batch"
SPEED_TABLES = ("speed_flask", "speed_fingers", "speed_resolution", "speed_fits")


CALL = "(solver call)"
"""Suffix of the pseudo-path of Clarabel's bare solver call (not a path of its own)."""


def exact_rows(part: pd.DataFrame) -> pd.DataFrame:
    """Return the rows of exact paths (the bare solver call left out), by ``exact``.

    Tables stored before that column (an older report folder) fall back on the formulation
    the path's label starts with, as they were read when they were written.
    """
    exact = (part["exact"].astype(bool) if "exact" in part.columns
             else part.path.str.startswith("socp"))
    return part[exact & ~part.path.str.endswith(CALL)]


def like_ratios(table: pd.DataFrame) -> pd.DataFrame:
    """Exact over fast per-wrench medians, single against single and batch against batch.

    One row per (model where present, mode): ``exact`` (the fastest exact path of that
    mode), ``exact_us``, ``fast_us``, ``ratio`` and ``exact_vectorized`` (False: that exact
    path's ``solve_many`` is a loop over ``solve``, no batch path of its own).
    """
    keys = [k for k in ("model",) if k in table.columns]
    groups = table.groupby(keys, sort=False) if keys else [((), table)]
    rows = []
    for key, part in groups:
        key = key if isinstance(key, tuple) else (key,)
        for mode in (SINGLE, BATCH):
            fast = part[(part.path == FAST) & (part["mode"] == mode)]
            exact = exact_rows(part[part["mode"] == mode])
            if fast.empty or exact.empty:
                continue
            best = exact.loc[exact.median_us.idxmin()]
            f_us = float(fast.median_us.iloc[0])
            rows.append({**dict(zip(keys, key)), "mode": mode, "exact": best.path,
                         "exact_us": float(best.median_us), "fast_us": f_us,
                         "ratio": float(best.median_us) / f_us,
                         "exact_vectorized": bool(best.vectorized)})
    return pd.DataFrame(rows)


STRUCTURED, KEPT = "socp/batch", "socp/clarabel"


def exact_batch_ratios(table: pd.DataFrame) -> pd.DataFrame:
    """Compare the exact SOCP batched by its structure with Clarabel's, batch against batch.

    One row per model (where the table has one) and ``m`` (where it has one):
    ``batch_us`` (``socp/batch``), ``clarabel_us`` (``socp/clarabel``, both ``solve_many``
    per-wrench medians) and ``ratio = clarabel_us / batch_us``.
    """
    keys = [k for k in ("model", "m") if k in table.columns]
    part = table[table["mode"] == BATCH]
    rows = []
    for key, group in (part.groupby(keys, sort=True) if keys else [((), part)]):
        key = key if isinstance(key, tuple) else (key,)
        mine = group[group.path == STRUCTURED]
        kept = group[group.path == KEPT]
        if mine.empty or kept.empty:
            continue
        b, c = float(mine.median_us.iloc[0]), float(kept.median_us.iloc[0])
        rows.append({**dict(zip(keys, key)), "batch_us": b, "clarabel_us": c,
                     "ratio": c / b})
    return pd.DataFrame(rows, columns=[*keys, "batch_us", "clarabel_us", "ratio"])


def format_flask(table: pd.DataFrame) -> str:
    """Plain-text lines: the per-path medians and the like-for-like ratios."""
    lines = []
    for model, part in table.groupby("model", sort=False):
        head = part.iloc[0]
        lines.append(f"Per-wrench medians: whirling flask ({model}), m = 3, J = {head.J}, "
                     f"K = {head.K}, {head.n_points} wrenches, {head.rounds} rounds")
        width = max(len(p) for p in part.path)
        for row in part.itertuples():
            lines.append(f"  {row.path:<{width}} {row.mode:<6} {row.median_us:10.2f} us  "
                         f"(IQR {row.q25_us:.2f}-{row.q75_us:.2f})  found={row.all_found}")
        lines.append(f"  fast route: {head.route} ({head.n_faces} faces, {head.n_primitives} "
                     "primitive wrenches)")
    for r in like_ratios(table).itertuples():
        loop = "" if r.exact_vectorized else " (its solve_many loops over solve)"
        lines.append(f"ratio {r.model} {r.mode}: {r.exact}{loop} / {FAST} = {r.ratio:.1f}")
    split = speed_split(table)
    if split is None:
        lines.append(f"solver time: {NOT_MEASURED}")
        return "\n".join(lines)
    for model, part in split.groupby("model", sort=False):
        lines.append(f"Wall, solver and overhead per wrench (us, means): flask ({model})")
        width = max(len(p) for p in part.path)
        for row in part.itertuples():
            lines.append(f"  {row.path:<{width}} {row.mode:<6} wall {row.wall_us:9.2f}  "
                         f"solver {row.solver_us:9.2f}  overhead {row.overhead_us:9.2f}  "
                         f"(verification {row.verification_us:.2f})")
    return "\n".join(lines)


def fingers_ratios(fingers: pd.DataFrame) -> pd.DataFrame:
    """:func:`like_ratios` at each number of fingers ``m`` of the scaling study."""
    frames = [like_ratios(part).assign(m=m) for m, part in fingers.groupby("m", sort=True)]
    frames = [f for f in frames if not f.empty]
    if not frames:
        return pd.DataFrame(columns=["m", "mode", "exact", "exact_us", "fast_us", "ratio"])
    out = pd.concat(frames, ignore_index=True)
    return out[["m", "mode", "exact", "exact_us", "fast_us", "ratio", "exact_vectorized"]]


def speed_markdown(tables: dict[str, pd.DataFrame],
                   appendix: Callable[[str, str], str] | None = None) -> str:
    """Render the speed section: Markdown tables, each under a one-line title.

    ``appendix(heading, markdown) -> link line``, when given, takes the long per-path
    tables (the report's appendix); without it they stand in the section.
    """

    def long(short: str, heading: str, table: str) -> list[str]:
        if appendix is None:
            return [title(heading), table, ""]
        return [appendix(short, title(heading) + table), ""]

    flask = tables["speed_flask"]
    cols = ["model", "path", "mode", "vectorized", "median_us", "q25_us", "q75_us",
            "n_samples", "exact_over_path", "all_found", "max_rel_diff", "build_ms", "route"]
    ratios = like_ratios(flask)
    head = flask.iloc[0]
    every = head.get("single_every", 1)
    every = int(every) if pd.notna(every) else 1
    per_round = len(range(0, int(head.n_points), every))
    subset = (f"; mode single solves every {every}th wrench, {per_round} per round"
              if every > 1 else "")
    parts = [
        "## Speed: the linearized DFD against the exact SOCP, single and batch", "",
        "Command: `gripbench speed` (`--scaling` for the scaling tables). Mode `single`: one "
        "`solve` call per wrench; `batch`: one `solve_many` call, wall time over n. "
        "exact_over_path: the fastest exact path of the same mode over this path. "
        "vectorized: whether the backend's solve_many is a batch path of its own.", "",
        *long("Speed: every path on the flask",
              f"Per-wrench time on the flask (J = {head.J}, K = {head.K}, {head.n_points} "
               f"wrenches, {head.rounds} rounds{subset}), microseconds, by model, path and "
               "mode", markdown_table(flask[[c for c in cols if c in flask.columns]])),
        title("Like against like: fastest exact path over polar_lp/fast, per model and mode"),
        markdown_table(ratios, ".3g"), "",
    ]
    fingers, resolution = tables["speed_fingers"], tables["speed_resolution"]
    parts += [title("Like against like against the number of fingers m: fastest exact path "
                    "over polar_lp/fast, per mode (random soft-linear grasps, J = 10, K = 1)"),
              markdown_table(fingers_ratios(fingers), ".3g"), ""]
    fcols = ["m", "n_primitives", "path", "mode", "median_us", "exact_over_path",
             "all_found", "max_rel_diff", "build_ms"]
    parts += long("Speed: every path against m",
                  "Per-wrench time (us) against the number of fingers m (random soft-linear "
                  "grasps, J = 10, K = 1, smooth trajectory)", markdown_table(fingers[fcols]))
    rcols = ["J", "K", "n_primitives", "path", "mode", "median_us", "exact_over_path",
             "all_found", "max_rel_diff", "build_ms"]
    parts += long("Speed: every path against J and K",
                  "Per-wrench time (us) against J and K (flask, soft-elliptical; the exact "
                  "paths, which ignore J and K, timed once)",
                  markdown_table(dash_exact(resolution[rcols])))
    parts += [title("Growth exponents: least-squares slope of log(median time) on log(m) or "
                    "log(N), N = number of primitive wrenches (the paper claims O(m l))"),
              markdown_table(tables["speed_fits"], ".2f")]
    return "\n".join(parts)


_STYLE = {SINGLE: "-", BATCH: "--"}


def _colors(frames: Sequence[pd.DataFrame]) -> dict[tuple[str, str], Any]:
    """One colour per (path, mode) across the panels."""
    keys = list(dict.fromkeys(k for f in frames for k in zip(f.path, f["mode"])))
    cycle = [f"C{i}" for i in range(10)]
    return {k: cycle[i % len(cycle)] for i, k in enumerate(keys)}


def _log_axes(ax: Any, ticks: Sequence[int] | None = None) -> None:
    ax.set_xscale("log")
    ax.set_yscale("log")
    plain_log_ticks(ax)
    if ticks is not None:
        ax.set_xticks(list(ticks), [str(t) for t in ticks])
        ax.xaxis.set_minor_formatter(NullFormatter())
    ax.grid(True, which="major", alpha=0.3)


def _plot_flask(flask: pd.DataFrame) -> Figure:
    models = list(dict.fromkeys(flask.model))
    fig = figure(7.5, 1.0 + 0.3 * len(flask), left=2.6, top=0.3, hspace=0.35)
    axes = np.atleast_1d(fig.subplots(len(models), 1, sharex=True))
    for ax, model in zip(axes, models):
        part = flask[flask.model == model].sort_values("median_us")
        labels = [f"{p} ({m})" for p, m in zip(part.path, part["mode"])]
        err = np.vstack([part.median_us - part.q25_us, part.q75_us - part.median_us])
        colors = ["tab:orange" if m == BATCH else "tab:blue" for m in part["mode"]]
        ax.barh(labels, part.median_us, xerr=err, color=colors)
        ax.set_xscale("log")
        plain_log_ticks(ax, "x")
        ax.set_title(f"flask, soft-{model}, J = {part.J.iloc[0]}, K = {part.K.iloc[0]}: "
                     "blue single, orange batch", fontsize=9)
        ax.tick_params(axis="y", labelsize=8)
        ax.grid(True, axis="x", alpha=0.3)
    axes[-1].set_xlabel("per-wrench time (us, median and IQR)")
    return fig


def _plot_growth(fingers: pd.DataFrame, resolution: pd.DataFrame) -> Figure:
    """Time against m, time against N, and the like-for-like ratio against m."""
    fig = figure(15.0, 5.0, left=0.7, right=0.2, top=0.5, bottom=1.3, wspace=0.3)
    ax_m, ax_n, ax_r = fig.subplots(1, 3)
    color = _colors([fingers, resolution])
    for (path, mode), grp in fingers.groupby(["path", "mode"], sort=False):
        grp = grp.sort_values("m")
        ax_m.plot(grp.m, grp.median_us, _STYLE.get(mode, "-"), marker="o", markersize=3,
                  color=color[(path, mode)], label=f"{path} ({mode})")
    _log_axes(ax_m, sorted(int(m) for m in fingers.m.unique()))
    ax_m.set_xlabel("fingers m (random soft-linear grasps, J = 10, K = 1)")
    ax_m.set_ylabel("per-wrench time (us, median)")
    ax_m.set_title("against m: every path", fontsize=9)
    for (path, mode), grp in resolution.groupby(["path", "mode"], sort=False):
        if (grp.n_primitives == 0).all():  # an exact path, timed once: a level line
            ax_n.axhline(float(grp.median_us.iloc[0]), linestyle=":",
                         color=color[(path, mode)], label=f"{path} ({mode}), exact")
            continue
        grp = grp.groupby("n_primitives", as_index=False).median_us.median()
        ax_n.plot(grp.n_primitives, grp.median_us, _STYLE.get(mode, "-"), marker="o",
                  markersize=3, color=color[(path, mode)])
    sizes = sorted(int(n) for n in resolution.n_primitives.unique() if n > 0)
    _log_axes(ax_n, sizes[:: max(1, -(-len(sizes) // 6))])
    ax_n.set_xlabel("primitive wrenches N (flask, soft-elliptical, J x K grid)")
    ax_n.set_title("against N: linearized paths (exact dotted)", fontsize=9)
    ratios = fingers_ratios(fingers)
    for mode, part in ratios.groupby("mode", sort=False):
        ax_r.plot(part.m, part.ratio, _STYLE.get(mode, "-"), marker="o", color="black"
                  if mode == SINGLE else "tab:orange", label=f"{mode}")
    ax_r.axhline(1.0, color="grey", linewidth=0.8)
    _log_axes(ax_r, sorted(int(m) for m in fingers.m.unique()))
    ax_r.set_xlabel("fingers m")
    ax_r.set_ylabel("fastest exact / polar_lp/fast")
    ax_r.set_title("like against like: > 1 where the LP is faster", fontsize=9)
    ax_r.legend(fontsize=8, loc="upper left", bbox_to_anchor=(0.0, -0.12), ncol=2,
                frameon=False)  # below the axes, beside the figure legend
    handles, labels = ax_m.get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=8, frameon=False)
    fig.suptitle("Per-wrench time: solid single, dashed batch", fontsize=10)
    return fig


def speed_plots(out_dir: str | Path, tables: dict[str, pd.DataFrame],
                formats: tuple[str, ...] = ("png",)) -> list[Path]:
    """Write the study's plots in ``out_dir`` (PNG, and ``formats``); return their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figs = {"speed_flask.png": _plot_flask(tables["speed_flask"]),
            "speed_growth.png": _plot_growth(tables["speed_fingers"],
                                             tables["speed_resolution"])}
    return [p for name, fig in figs.items() for p in save_figure(fig, out / name, formats)]


def render_speed(tables: dict[str, pd.DataFrame], ctx: Any) -> str:
    """Render the report section (a :class:`~gripbench.report.study.RenderContext` ``ctx``)."""
    text = speed_markdown(tables, appendix=ctx.to_appendix)
    for path in speed_plots(ctx.out, tables, ctx.formats):
        ctx.figures.append(path)
        if path.suffix == ".png":
            text += f"\n\n![{path.name}]({path.name})"
    return text + "\n\n" + render_speed_split(tables, ctx)
