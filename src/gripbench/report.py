"""The benchmark report: one Markdown file and PNG plots from a default sweep.

:func:`write_report` runs the default sweeps (:func:`default_sweeps`: the whirling flask
over one period on a fine ``J``, ``K`` grid, and seeded random grasps of 2 to 50 fingers),
stores their rows in ``<out>/results.csv``, and writes ``<out>/report.md`` made of
sections. A section is a function ``section(ctx) -> str | None`` taking the
:class:`ReportContext` and returning Markdown (None to leave itself out); the report is
the list :data:`SECTIONS`, so adding a section is one line. Sections from other modules
(:mod:`gripbench.comparison`, :mod:`gripbench.speed`, :mod:`gripbench.flask_figure`) are
used when they can be imported.

Every table has a one-line title; the header holds the date, CPU and package versions, so
that two reports diff cleanly.
"""

from __future__ import annotations

import datetime as _dt
import importlib.metadata
import platform
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from . import speed
from .closure import force_closure, force_closure_margin
from .comparison import compare_on_flask, summarize_comparison
from .contact_models import HardFinger, SoftFinger
from .flask_figure import reproduce_fig3
from .geometry import geometry_table
from .harness.metrics import (
    SGM_SHIFT_US,
    closure_disagreements,
    error_pivot,
    error_summary,
    timing_summary,
)
from .harness.plots import plot_error_vs_J, plot_time_vs_edges, plot_time_vs_fingers
from .harness.store import ResultStore
from .harness.sweep import ScenarioSpec, SweepConfig, all_methods, parse_methods, run_sweep
from .markdown import markdown_table, title
from .programs import compile as compile_problem
from .scenarios.flask import whirling_flask
from .verify import Tolerances

__all__ = [
    "SECTIONS",
    "ReportContext",
    "default_sweeps",
    "environment",
    "flask_facts",
    "write_report",
]

ERROR_METHOD = "polar_lp/highs"
"""The method whose linearization error the tables show (the paper's polar LP; every LP
method reaches the same optimum, and the sweep records them all)."""

_PACKAGES = (
    "gripbench", "numpy", "scipy", "pandas", "highspy", "cvxpy", "clarabel", "osqp",
    "qpsolvers", "matplotlib",
)


# -- small helpers -----------------------------------------------------------------------
def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def environment() -> dict[str, str]:
    """Date, CPU, Python and package versions for the report header."""
    import os

    info = {
        "Date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC"),
        "CPU": f"{_cpu()} ({os.cpu_count()} cores)",
        "Platform": platform.platform(),
        "Python": platform.python_version(),
    }
    for name in _PACKAGES:
        try:
            info[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            info[name] = "not installed"
    return info


# -- the sweeps --------------------------------------------------------------------------
def default_sweeps(quick: bool = False) -> list[SweepConfig]:
    """The sweeps of the default report.

    Full:

    * ``flask``: the flask over one period (300 points, soft-linear and soft-elliptical)
      with ``J`` in 4..32 and ``K`` in 1..8, every registered method but the QP (its
      per-wrench time grows to tens of milliseconds at J = 32, K = 8; it runs in the other
      sweeps and in the side-by-side comparison);
    * ``random``: random force-closure grasps of 2, 3, 5, 10, 20 and 50 fingers (3 grasps
      each, 10 wrenches each; soft-linear, soft-elliptical and mixed contacts) with ``J``
      in {4, 8, 16} and ``K`` in {1, 2, 4}, every registered method;
    * ``random-exact`` (accuracy only, not timed): grasps kept by the *exact*
      force-closure test, for the disagreements of the linearized test.

    Quick (tests, CI): the same with 12 flask points, ``J`` in {4, 8}, ``K`` in {1, 2} and
    a few small random grasps.
    """
    no_qp = tuple(m for m in all_methods() if m.formulation != "qp")
    disagree = parse_methods(["primal_lp/highs", "polar_lp/highs", "socp"])
    if quick:
        return [
            SweepConfig((ScenarioSpec.make("flask", n_points=12),), J=(4, 8), K=(1, 2),
                        methods=no_qp, label="flask"),
            SweepConfig((ScenarioSpec.make("random", m=[3, 10], n_grasps=1, n_wrenches=4),),
                        models=("linear", "elliptical"), J=(4, 8), K=(1, 2), label="random"),
            SweepConfig((ScenarioSpec.make("random-exact", m=[3], n_grasps=3, n_wrenches=3),),
                        J=(4, 8), K=(1, 2), methods=disagree, timing=False,
                        label="random-exact"),
        ]
    return [
        SweepConfig((ScenarioSpec.make("flask", n_points=300),),
                    J=(4, 6, 8, 12, 16, 24, 32), K=(1, 2, 3, 4, 6, 8), methods=no_qp,
                    label="flask"),
        SweepConfig((ScenarioSpec.make("random", m=[2, 3, 5, 10, 20, 50], n_grasps=3,
                                       n_wrenches=10, models=["linear", "elliptical",
                                                              "mixed"]),),
                    J=(4, 8, 16), K=(1, 2, 4), label="random"),
        SweepConfig((ScenarioSpec.make("random-exact", n_grasps=10),), J=(4, 8, 16),
                    K=(1, 2, 4), methods=disagree, timing=False, label="random-exact"),
    ]


# -- context -----------------------------------------------------------------------------
@dataclass
class ReportContext:
    """What the sections share: output folder, results, and what to print to stdout."""

    out: Path
    quick: bool
    results: pd.DataFrame
    sweeps: list[SweepConfig]
    sweep_seconds: float = 0.0
    figures: list[Path] = field(default_factory=list)
    headline: list[str] = field(default_factory=list)

    def save(self, fig: Any, name: str) -> str | None:
        """Save a figure as ``<out>/<name>`` and return the Markdown image line."""
        if fig is None:
            return None
        path = self.out / name
        fig.savefig(path, dpi=120)
        self.figures.append(path)
        return f"![{name}]({name})"


# -- sections ----------------------------------------------------------------------------
def flask_facts(J: int = 10, K: int = 1, n_points: int = 300) -> dict[str, Any]:
    """The flask's foundation facts: primitive wrenches, force closure, total force range.

    Returns a dict with ``W`` (6, N) for the soft-linear model at ``(J, K)`` (36 columns at
    the paper's ``J = 10``), the linearized ``margin`` and ``force_closure`` verdict, the
    ``exact_force_closure`` verdict, and the range of the total normal force over one period
    from the polar LP (``lp_range``) and the exact SOCP (``exact_range``), each as (min, max)
    in N (None when no wrench was solved).
    """
    flask = whirling_flask("linear")
    grasp = flask.grasp
    lin = grasp.linearize(J, K)
    _, wrenches = flask.trajectory(n_points)
    facts: dict[str, Any] = {
        "W": lin.W,
        "contact_of_column": lin.contact_of_column,
        "edge_of_column": lin.edge_of_column,
        "margin": force_closure_margin(grasp, J=J, K=K),
        "force_closure": force_closure(grasp, J=J, K=K),
    }
    facts["exact_force_closure"] = force_closure(grasp, exact=True)
    sols = compile_problem(grasp, "polar_lp", J=J, K=K).solve_many(wrenches)
    totals = np.array([s.total_normal_force for s in sols if s.found])
    facts["lp_found"] = (len(totals), len(sols))
    facts["lp_range"] = (float(totals.min()), float(totals.max())) if len(totals) else None
    exact = compile_problem(grasp, "socp").solve_many(wrenches)
    et = np.array([s.total_normal_force for s in exact if s.found])
    facts["exact_range"] = (float(et.min()), float(et.max())) if len(et) else None
    return facts


def section_foundation(ctx: ReportContext) -> str:
    """(a) The flask's 36 primitive wrenches, force-closure verdict, total normal force range."""
    n_points = 12 if ctx.quick else 300
    facts = flask_facts(n_points=n_points)
    W = facts["W"]
    labels = [f"w{i + 1}.{j + 1}" for i, j in zip(facts["contact_of_column"],
                                                    facts["edge_of_column"])]
    frame = pd.DataFrame(W, index=["f_x", "f_y", "f_z", "tau_x", "tau_y", "tau_z"],
                         columns=labels)
    frame.to_csv(ctx.out / "flask_primitive_wrenches.csv")
    shown = np.where(np.abs(W) < 1e-12 * np.abs(W).max(), 0.0, W)  # round-off zeros
    compact = pd.DataFrame(shown.T, columns=["f_x (N)", "f_y", "f_z", "tau_x (N mm)", "tau_y",
                                         "tau_z"])
    compact.insert(0, "wrench", labels)
    exact_fc = facts["exact_force_closure"]
    lp_lo, lp_hi = facts["lp_range"] or (np.nan, np.nan)
    lines = [
        "## Foundation facts: the whirling flask",
        "",
        f"- Primitive wrenches (soft-linear model, J = 10, K = 1): **{W.shape[1]}** "
        f"(3 fingers x (J + 2) edges); the 6 x {W.shape[1]} matrix W is in "
        "[flask_primitive_wrenches.csv](flask_primitive_wrenches.csv).",
        f"- Force closure (linearized, J = 10): **{'yes' if facts['force_closure'] else 'no'}**"
        f" (margin {facts['margin']:.4g}); exact conic test: **"
        + ("yes" if exact_fc else "no") + "**.",
        f"- Total normal force over one period ({n_points} points, polar LP, J = 10): "
        f"**{lp_lo:.4f} N to {lp_hi:.4f} N** ({facts['lp_found'][0]}/{facts['lp_found'][1]} "
        "solved)",
    ]
    if facts["exact_range"] is not None:
        lo, hi = facts["exact_range"]
        lines[-1] += f"; exact SOCP: **{lo:.4f} N to {hi:.4f} N**."
    ctx.headline += [
        f"flask: {W.shape[1]} primitive wrenches (soft-linear, J=10), one per line:",
        compact.to_string(index=False, float_format=lambda v: f"{v:.4g}"),
        f"flask: force closure {'yes' if facts['force_closure'] else 'no'} (linearized, "
        f"margin {facts['margin']:.4g}); exact: " + ("yes" if exact_fc else "no"),
        f"flask: total normal force {lp_lo:.4f} .. {lp_hi:.4f} N over one period (polar LP)"
        + ("" if facts["exact_range"] is None else
           f", {facts['exact_range'][0]:.4f} .. {facts['exact_range'][1]:.4f} N (exact SOCP)"),
    ]
    lines += ["", title("Primitive wrenches of the flask (columns of W; contact.edge)"),
              markdown_table(compact, ".4g")]
    return "\n".join(lines)


_NESTED_NOTE = (
    "Only nested refinements (J -> 2J, K -> 2K) keep every edge of the coarser "
    "linearization, so only they are guaranteed to lower the error for every grasp and "
    "wrench; a non-nested step (J = 6 -> 8, K = 3 -> 4) usually helps but need not."
)


def section_flask_error(ctx: ReportContext) -> str | None:
    """The flask's linearization error against J and K (the closing note's table)."""
    df = ctx.results
    flask = df[df["scenario"] == "flask"]
    if flask.empty or flask["rel_error"].notna().sum() == 0:
        return None
    parts = ["## Linearization error on the flask", "",
             f"Relative excess of the LP optimum (total normal force, {ERROR_METHOD}) over "
             "the exact SOCP optimum of the same wrench, over one period. "
             + _NESTED_NOTE, ""]
    for stat in ("median", "max"):
        ell = error_pivot(flask, scenario="flask", model="elliptical", method=ERROR_METHOD,
                          stat=stat)
        lin = error_pivot(flask, scenario="flask", model="linear", method=ERROR_METHOD,
                          stat=stat)
        table = pd.concat(
            [lin.rename(index=lambda k: "linear (K ignored)"),
             ell.rename(index=lambda k: f"elliptical K={k}")]
        )
        table.index.name = "model / J"
        table.columns = [f"J={j}" for j in table.columns]
        parts += [title(f"Flask: {stat} relative error of the LP optimum, by model, J and K"),
                  markdown_table(table, ".3e", index=True), ""]
    summary = error_summary(flask[flask["method"] == ERROR_METHOD],
                            by=("model", "J", "K"))
    summary.to_csv(ctx.out / "flask_error_summary.csv", index=False)
    parts += [title("Flask: error statistics over one period, and contact-force difference "
                     "(max over contacts of |f_LP - f_exact|, relative to the exact optimum)"),
              markdown_table(summary, ".3e")]
    fig = ctx.save(plot_error_vs_J(flask, scenario="flask", method=ERROR_METHOD),
                   "flask_error_vs_J.png")
    if fig:
        parts += ["", fig]
    return "\n".join(parts)


def section_random_error(ctx: ReportContext) -> str | None:
    """Linearization error over the random grasps, by model, J, K and fingers."""
    df = ctx.results
    rand = df[df["scenario"] == "random"]
    if rand.empty or rand["rel_error"].notna().sum() == 0:
        return None
    rows = rand[rand["method"] == ERROR_METHOD]
    summary = error_summary(rows, by=("model", "J", "K"))
    by_m = error_summary(rows, by=("model", "m", "J", "K"))
    finest = by_m[(by_m["J"] == by_m["J"].max()) & (by_m["K"] == by_m["K"].max())
                  | ((by_m["model"] == "linear") & (by_m["J"] == by_m["J"].max()))]
    parts = ["## Linearization error on random grasps", "",
             f"Seeded random force-closure grasps on a sphere ({rows['case'].nunique()} "
             f"grasps, {rows['m'].min()} to {rows['m'].max()} fingers), random wrenches, "
             f"some torque-dominated; method {ERROR_METHOD}. " + _NESTED_NOTE, "",
             title("Random grasps: relative error of the LP optimum over all grasps and "
                    "wrenches"),
             markdown_table(summary, ".3e"), "",
             title("Random grasps: relative error by number of fingers at the finest "
                    "resolution"),
             markdown_table(finest, ".3e")]
    fig = ctx.save(plot_error_vs_J(rand, scenario="random", method=ERROR_METHOD),
                   "random_error_vs_J.png")
    if fig:
        parts += ["", fig]
    return "\n".join(parts)


def section_disagreements(ctx: ReportContext) -> str | None:
    """Force-closure and balance disagreements between the linearization and exact cones."""
    table = closure_disagreements(ctx.results, by=("scenario", "model", "method", "J", "K"))
    if table.empty:
        return None
    table = table[table["method"].isin([ERROR_METHOD, "primal_lp/highs"])]
    parts = ["## Where the linearization says no and the exact cones say yes", "",
             "`fc_no_exact_yes`: grasps whose linearized force-closure test at (J, K) fails "
             "while the exact conic test passes (the polar LP refuses them: every wrench "
             "then counts as unbalanced for it); `unbalanced_exact_yes`: wrenches the "
             "method did not balance while the exact SOCP did. The `flask` and `random` "
             "grasps pass the linearized test at J = 4 by construction (and so at every "
             "nested refinement); `random-exact` grasps were drawn with the exact test "
             "only.", ""]
    study = table[table["scenario"] == "random-exact"].drop(columns="scenario")
    if not study.empty:
        parts += [title("random-exact: disagreements by model, LP method, J and K"),
                  markdown_table(study), ""]
    rest = table[table["scenario"] != "random-exact"]
    if not rest.empty:
        totals = rest.groupby(["scenario", "model", "method"])[
            ["fc_no_exact_yes", "wrenches", "exact_balanced", "unbalanced_exact_yes"]
        ].sum().reset_index()
        parts += [title("flask and random: disagreements summed over the J, K grid"),
                  markdown_table(totals)]
    return "\n".join(parts)


def section_geometry(ctx: ReportContext) -> str:
    """rho and the volume fraction of the linearized sections (grasp-independent)."""
    Js = (4, 8) if ctx.quick else (4, 6, 8, 12, 16, 24, 32)
    Ks = (1, 2) if ctx.quick else (1, 2, 3, 4, 6, 8)
    models = {
        "hard": HardFinger(0.2),
        "soft-linear": SoftFinger(0.2, 0.4, "linear"),
        "soft-elliptical": SoftFinger(0.2, 0.4, "elliptical"),
    }
    geo = geometry_table(models, Js, Ks)
    geo.to_csv(ctx.out / "geometry.csv", index=False)
    parts = ["## Geometry of the linearization (no grasp involved)", "",
             "rho: the largest rho with rho S inside the polytope P of eq. (9) (computed over "
             "the facets of the convex hull: each facet's distance over the support function "
             "of S in its normal); volume: vol(P) / vol(S) (bicone 2 pi mu^2 mu_s / 3, "
             "ellipsoid 4 pi mu^2 mu_s / 3; area for the hard finger). Both depend on J, K "
             "and the model only (not on mu, mu_s). The linear model and the elliptical one "
             "at K = 1 share their vertices. " + _NESTED_NOTE, ""]
    for col, label in (("rho", "inscribed ratio rho"), ("volume_fraction", "volume fraction")):
        table = geo.pivot_table(index=["model", "K"], columns="J", values=col)
        table.columns = [f"J={j}" for j in table.columns]
        parts += [title(f"Linearized section: {label} by model, K and J"),
                  markdown_table(table, ".4f", index=True), ""]
    return "\n".join(parts)


def _timing_rows(summary: pd.DataFrame, picks: list[tuple[int, int]]) -> pd.DataFrame:
    keep = (summary["J"] == 0) | pd.Series(
        [(j, k) in picks for j, k in zip(summary["J"], summary["K"])], index=summary.index
    )
    return summary[keep]


def section_timing(ctx: ReportContext) -> str | None:
    """Solve and build times, shifted geometric means and ratios to the fastest exact path."""
    df = ctx.results
    summary = timing_summary(df)
    if summary.empty:
        return None
    summary.to_csv(ctx.out / "timing_summary.csv", index=False)
    tol = Tolerances()
    parts = ["## Timing", "",
             "All times from the same single-process run, methods interleaved wrench by "
             "wrench. Per-wrench solve time includes gripbench's verification of the forces; "
             f"sgm: shifted geometric mean (shift {SGM_SHIFT_US:g} us, as qpbenchmark); "
             "ratio: sgm over the sgm of the fastest exact (SOCP) path of the same scenario "
             "and model; build: median per-grasp compile time. Success: share of solutions "
             f"found and verified (residual <= {tol.residual:g}, cone violation <= "
             f"{tol.cone:g}, relative). The full table is in "
             "[timing_summary.csv](timing_summary.csv).", ""]
    flask = summary[summary["scenario"] == "flask"]
    if not flask.empty:
        Js = sorted(j for j in flask["J"].unique() if j > 0)
        Ks = sorted(k for k in flask["K"].unique() if k > 0)
        mid_j = 8 if 8 in Js else Js[len(Js) // 2]
        mid_k = 2 if 2 in Ks else Ks[len(Ks) // 2]
        picks = sorted({(mid_j, 1), (mid_j, mid_k), (Js[-1], 1), (Js[-1], Ks[-1])})
        table = _timing_rows(flask, picks).drop(columns="scenario")
        parts += [title("Flask: per-wrench solve time (us) and per-grasp build time (ms) by "
                         "method, at selected resolutions"),
                  markdown_table(table, ".3g"), ""]
        for fig_model in ("elliptical",):
            img = ctx.save(plot_time_vs_edges(df, scenario="flask", model=fig_model),
                           f"flask_time_vs_edges_{fig_model}.png")
            if img:
                parts += [img, ""]
    rand = df[df["scenario"] == "random"]
    if not rand.empty:
        by_m = timing_summary(rand, by=("scenario", "model", "method", "m", "J", "K"))
        J, K = int(rand["J"].max()), int(rand["K"].max())
        keep = (by_m["J"] == 0) | ((by_m["J"] == J) & ((by_m["K"] == K) | (by_m["model"]
                                                                          == "linear")))
        table = by_m[keep & (by_m["model"] == "elliptical")].drop(columns="scenario")
        if table.empty:
            table = by_m[keep].drop(columns="scenario")
        parts += [title(f"Random grasps (soft-elliptical): solve time by number of fingers "
                         f"(LPs at J={J}, K={K})"),
                  markdown_table(table.drop(columns=["ratio_to_exact"], errors="ignore"),
                                 ".3g"), ""]
        img = ctx.save(plot_time_vs_fingers(df, scenario="random", model="elliptical"),
                       "random_time_vs_fingers.png")
        if img:
            parts += [img, ""]
    return "\n".join(parts)


def section_fig3(ctx: ReportContext) -> str:
    """The paper's Fig. 3: flask contact forces over one period."""
    n_points = 60 if ctx.quick else 300
    parts = ["## The flask's contact forces over one period (the paper's Fig. 3)", ""]
    for model in ("linear", "elliptical"):
        paths = reproduce_fig3(ctx.out, model=model, J=10, K=1 if model == "linear" else 4,
                               n_points=n_points)
        png = Path(paths["png"])
        ctx.figures.append(png)
        parts += [f"Soft-{model} model, polar LP (data: [{Path(paths['csv']).name}]"
                  f"({Path(paths['csv']).name}))", "", f"![{png.name}]({png.name})", ""]
    return "\n".join(parts)


def section_comparison(ctx: ReportContext) -> str:
    """Formulations side by side on the flask (:mod:`gripbench.comparison`)."""
    n_points = 12 if ctx.quick else 300
    table = compare_on_flask(n_points=n_points)
    summary = summarize_comparison(table)
    summary.to_csv(ctx.out / "flask_comparison.csv", index=False)
    return "\n".join([
        "## Formulations side by side on the flask", "",
        title(f"Flask, J = 10, K = 1, {n_points} wrenches: optimum range and median "
              "per-wrench time (s) by formulation and backend"),
        markdown_table(summary, ".4g"),
    ])


def section_speed(ctx: ReportContext) -> str:
    """The speed study (:mod:`gripbench.speed`), measured once for its tables and plots."""
    flask, scaling = speed.default_results(ctx.quick)
    text = speed.speed_markdown(flask, scaling)
    for path in speed.speed_plots(ctx.out, flask, scaling):
        ctx.figures.append(Path(path))
        text += f"\n\n![{Path(path).name}]({Path(path).name})"
    return text


SECTIONS: list[Callable[[ReportContext], str | None]] = [
    section_foundation,
    section_flask_error,
    section_random_error,
    section_disagreements,
    section_geometry,
    section_timing,
    section_fig3,
    section_comparison,
    section_speed,
]
"""The report's sections, in order; append a function to add one."""


def _header(ctx: ReportContext, seconds: float) -> str:
    env = environment()
    head = pd.DataFrame({"": list(env), "value": list(env.values())})
    sweeps = []
    for cfg in ctx.sweeps:
        scen = ", ".join(f"{s.name}({', '.join(f'{k}={v}' for k, v in s.params)})"
                         for s in cfg.scenarios)
        sweeps.append(f"- {cfg.label}: {scen}; J = {list(cfg.J)}, K = {list(cfg.K)}, "
                      f"methods: {', '.join(m.label for m in cfg.resolved_methods())}")
    return "\n".join([
        "# gripbench benchmark report" + (" (quick)" if ctx.quick else ""), "",
        title("Environment"), markdown_table(head), "",
        f"Sweep wall time {ctx.sweep_seconds:.1f} s; report wall time {seconds:.1f} s. "
        f"Rows: {len(ctx.results)} in [results.csv](results.csv).", "",
        title("Sweeps"), *sweeps,
    ])


def write_report(
    out: str | Path = "reports",
    *,
    quick: bool = False,
    resume: bool = False,
    progress: bool | None = None,
    sections: list[Callable[[ReportContext], str | None]] | None = None,
) -> Path:
    """Run the default sweeps and write ``<out>/report.md`` with its PNG plots.

    Parameters
    ----------
    out : path
        Output folder (created).
    quick : bool
        Small settings (seconds), for tests and CI.
    resume : bool
        Keep the rows already in ``<out>/results.csv`` and only run missing tasks; by
        default the results are recomputed.
    progress : bool, optional
        Progress bar (by default when stderr is a terminal).
    sections : list, optional
        Sections to write instead of :data:`SECTIONS`.

    Returns
    -------
    Path
        The report file. The headline figures are also printed to stdout.
    """
    start = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    results_path = out / "results.csv"
    if results_path.exists() and not resume:
        results_path.unlink()
    store = ResultStore(results_path)
    sweeps = default_sweeps(quick)
    frames = [run_sweep(cfg, store, progress=progress) for cfg in sweeps]
    sweep_seconds = time.perf_counter() - start
    ctx = ReportContext(out, quick, pd.concat(frames, ignore_index=True), sweeps,
                        sweep_seconds=sweep_seconds)
    body = [text for section in (sections or SECTIONS) if (text := section(ctx))]
    seconds = time.perf_counter() - start
    report = out / "report.md"
    report.write_text(_header(ctx, seconds) + "\n\n" + "\n\n".join(body) + "\n")
    for line in ctx.headline:
        print(line)
    print(f"report: {report} ({len(ctx.figures)} plots, {seconds:.1f} s)")
    sys.stdout.flush()
    return report
