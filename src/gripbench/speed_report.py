"""The speed study rendered from its tables (Markdown, plots) and its command line.

Rendering needs only the stored tables (``speed_flask``, ``speed_fingers``,
``speed_resolution``, ``speed_fits``, ``speed_routes``, ``speed_crossover``), never a
solver; :func:`main` (``gripbench speed`` / ``python -m gripbench.speed_report``) measures first.
Every ratio is like against like: the fastest exact path over the fast LP in the same mode.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from .markdown import markdown_table, title

__all__ = [
    "SPEED_TABLES",
    "format_flask",
    "like_ratios",
    "main",
    "render_speed",
    "speed_markdown",
    "speed_plots",
]

FAST = "polar_lp/fast"
SINGLE, BATCH = "single", "batch"
SPEED_TABLES = ("speed_flask", "speed_fingers", "speed_resolution", "speed_fits",
                "speed_routes", "speed_crossover")


def _exact(part: pd.DataFrame) -> pd.DataFrame:
    return part[part.path.str.startswith("socp") & ~part.path.str.endswith("(solver call)")]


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
            exact = _exact(part[part["mode"] == mode])
            if fast.empty or exact.empty:
                continue
            best = exact.loc[exact.median_us.idxmin()]
            f_us = float(fast.median_us.iloc[0])
            rows.append({**dict(zip(keys, key)), "mode": mode, "exact": best.path,
                         "exact_us": float(best.median_us), "fast_us": f_us,
                         "ratio": float(best.median_us) / f_us,
                         "exact_vectorized": bool(best.vectorized)})
    return pd.DataFrame(rows)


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
    return "\n".join(lines)


def _crossover_sentence(co: dict[str, Any]) -> str:
    faster: Any = co.get("active_set_faster_from")
    per_wrench = (
        f"per wrench, the active set is faster from N = {int(faster)} primitive wrenches"
        if pd.notna(faster)
        else "per wrench, the facet table is faster at every size where both were timed"
    )
    upto: Any = co.get("facets_faster_up_to")
    if pd.notna(upto):
        per_wrench += f" (facet table faster up to N = {int(upto)})"
    cheaper: Any = co.get("facets_cheaper_incl_build_up_to")
    incl = (f"the facet table is cheaper up to N = {int(cheaper)}" if pd.notna(cheaper)
            else "the active set is cheaper at every size")
    return (f"Crossover: {per_wrench}; counting the build time into one trajectory of "
            f"{int(co['n_points'])} wrenches, {incl} ({co.get('note')}).")


def speed_markdown(tables: dict[str, pd.DataFrame]) -> str:
    """Render the speed section: Markdown tables, each under a one-line title."""
    flask = tables["speed_flask"]
    cols = ["model", "path", "mode", "vectorized", "median_us", "q25_us", "q75_us",
            "exact_over_path", "all_found", "max_rel_diff", "build_ms", "route"]
    ratios = like_ratios(flask)
    head = flask.iloc[0]
    parts = [
        "## Speed: the linearized DFD against the exact SOCP, single and batch", "",
        "Command: `gripbench speed` (`--scaling` for the scaling tables). Mode `single`: one "
        "`solve` call per wrench; `batch`: one `solve_many` call, wall time over n. "
        "exact_over_path: the fastest exact path of the same mode over this path. "
        "vectorized: whether the backend's solve_many is a batch path of its own.", "",
        title(f"Per-wrench time on the flask (J = {head.J}, K = {head.K}, {head.n_points} "
              f"wrenches, {head.rounds} rounds), microseconds, by model, path and mode"),
        markdown_table(flask[cols]), "",
        title("Like against like: fastest exact path over polar_lp/fast, per model and mode"),
        markdown_table(ratios, ".3g"), "",
    ]
    fcols = ["m", "n_primitives", "path", "mode", "median_us", "exact_over_path",
             "all_found", "max_rel_diff", "build_ms"]
    parts += [title("Per-wrench time (us) against the number of fingers m (random soft-linear "
                    "grasps, J = 10, K = 1, smooth trajectory)"),
              markdown_table(tables["speed_fingers"][fcols]), ""]
    rcols = ["J", "K", "n_primitives", "path", "mode", "median_us", "exact_over_path",
             "all_found", "max_rel_diff", "build_ms"]
    parts += [title("Per-wrench time (us) against J and K (flask, soft-elliptical)"),
              markdown_table(tables["speed_resolution"][rcols]), ""]
    parts += [title("Growth exponents: least-squares slope of log(median time) on log(m) or "
                    "log(N), N = number of primitive wrenches (the paper claims O(m l))"),
              markdown_table(tables["speed_fits"], ".2f"), ""]
    co = tables["speed_crossover"].iloc[0].to_dict()
    parts += [title("Fast backend routes: facet table vs active set (per-wrench us, build ms, "
                    "facet counts)"),
              markdown_table(tables["speed_routes"]), "", _crossover_sentence(co),
              " break_even_wrenches: wrenches after which the facet table's longer build has "
              "paid for itself."]
    return "\n".join(parts)


def speed_plots(out_dir: str | Path, tables: dict[str, pd.DataFrame]) -> list[Path]:
    """PNG plots of the study in ``out_dir``; returns their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths: list[Path] = []
    flask = tables["speed_flask"]
    models = list(dict.fromkeys(flask.model))
    fig = Figure(figsize=(7.5, 1.2 + 0.35 * len(flask)), layout="constrained")
    axes = np.atleast_1d(fig.subplots(len(models), 1, sharex=True))
    for ax, model in zip(axes, models):
        part = flask[flask.model == model].sort_values("median_us")
        labels = [f"{p} ({m})" for p, m in zip(part.path, part["mode"])]
        err = np.vstack([part.median_us - part.q25_us, part.q75_us - part.median_us])
        colors = ["tab:orange" if m == BATCH else "tab:blue" for m in part["mode"]]
        ax.barh(labels, part.median_us, xerr=err, color=colors)
        ax.set_xscale("log")
        ax.set_title(f"flask, soft-{model}, J = {part.J.iloc[0]}, K = {part.K.iloc[0]}: "
                     "blue single, orange batch", fontsize=9)
        ax.tick_params(axis="y", labelsize=8)
    axes[-1].set_xlabel("per-wrench time (us, median and IQR)")
    paths.append(_save(fig, out / "speed_flask.png"))
    for frame, var, name, label in (
        (tables["speed_fingers"], "m", "speed_vs_fingers.png", "fingers m (J = 10, K = 1)"),
        (tables["speed_resolution"], "n_primitives", "speed_vs_primitives.png",
         "primitive wrenches N (flask, soft-elliptical, J x K grid)"),
    ):
        fig = Figure(figsize=(6.8, 4.3), layout="constrained")
        ax = fig.subplots()
        for (path, mode), grp in frame.groupby(["path", "mode"], sort=False):
            grp = grp.groupby(var, as_index=False).median_us.median().sort_values(var)
            ax.plot(grp[var], grp.median_us, "--" if mode == BATCH else "-", marker="o",
                    label=f"{path} ({mode})")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(label)
        ax.set_ylabel("per-wrench time (us, median)")
        ax.set_title(f"Per-wrench time against {var} (solid single, dashed batch)",
                     fontsize=9)
        ax.legend(fontsize=7)
        ax.grid(True, which="both", alpha=0.3)
        paths.append(_save(fig, out / name))
    return paths


def _save(fig: Figure, path: Path) -> Path:
    fig.savefig(path, dpi=110)
    return path


def render_speed(tables: dict[str, pd.DataFrame], ctx: Any) -> str:
    """Render the report section (a :class:`~gripbench.report.study.RenderContext` ``ctx``)."""
    text = speed_markdown(tables)
    for path in speed_plots(ctx.out, tables):
        ctx.figures.append(path)
        text += f"\n\n![{path.name}]({path.name})"
    return text


def main(argv: Sequence[str] | None = None) -> int:
    """``gripbench speed``: measure the flask paths and print the medians and ratios."""
    from .speed import flask_speed_ratio
    from .speed_scaling import report_scaling

    parser = argparse.ArgumentParser(prog="gripbench speed",
                                     description="The speed study: linearized DFD against "
                                                 "the exact SOCP, single and batch.")
    parser.add_argument("--quick", action="store_true", help="short run (CI)")
    parser.add_argument("--n-points", type=int, default=None, help="flask wrenches (300)")
    parser.add_argument("--repeats", type=int, default=None, help="timed rounds (5)")
    parser.add_argument("-J", type=int, default=10)
    parser.add_argument("-K", type=int, default=1)
    parser.add_argument("--model", choices=("linear", "elliptical"), action="append",
                        help="soft-finger model(s) of the flask (default: both)")
    parser.add_argument("--scaling", action="store_true", help="also the scaling study")
    parser.add_argument("--out", type=Path, default=None,
                        help="write speed.md, the tables and the plots here")
    argv = list(argv) if argv is not None else None
    if argv and argv[0] == "--":  # ``gripbench speed -- --quick`` passes the separator on
        argv = argv[1:]
    args = parser.parse_args(argv)
    n_points = args.n_points or (100 if args.quick else 300)
    repeats = args.repeats or (2 if args.quick else 5)
    start = time.perf_counter()
    flask = pd.concat([flask_speed_ratio(n_points=n_points, J=args.J, K=args.K,
                                         repeats=repeats, model=model)
                       for model in (args.model or ["linear", "elliptical"])],
                      ignore_index=True)
    print(format_flask(flask))
    if args.scaling or args.out is not None:
        res = report_scaling(args.quick)
        tables = {"speed_flask": flask, "speed_fingers": res.fingers,
                  "speed_resolution": res.resolution, "speed_fits": res.fits,
                  "speed_routes": res.routes, "speed_crossover": pd.DataFrame([res.crossover])}
        print()
        print(markdown_table(res.fits, ".2f"))
        if args.out is not None:
            from .report.study import write_table

            for name, frame in tables.items():
                write_table(args.out, name, frame)
            (args.out / "speed.md").write_text(speed_markdown(tables) + "\n")
            for p in speed_plots(args.out, tables):
                print(f"wrote {p}")
            print(f"wrote {args.out / 'speed.md'}")
    print(f"({time.perf_counter() - start:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
