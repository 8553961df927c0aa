"""The speed study: whether the linearized DFD earns its place against the exact SOCP.

Every path is timed through gripbench's own API with the one timing method of
:mod:`gripbench.harness.timing` (warm-up, rotating order, collector paused inside each
timed block, ``perf_counter``), so each per-wrench time includes the same input
validation, verification (exact cones, equilibrium) and :class:`Solution` construction.
Each path has a **mode**: ``single`` (one ``solve`` call per wrench) or ``batch`` (one
``solve_many`` call, its wall time over ``n``). Ratios compare like with like: single
against single, batch against batch; ``vectorized`` says whether a backend's
``solve_many`` is a batch path of its own or a loop over ``solve``.

* ``polar_lp/fast``: :mod:`gripbench.programs.fast_polar.backend`, batch and single;
* ``polar_lp/highs``, ``primal_lp/highs``: kept HiGHS models, single;
* ``socp/clarabel``: the exact SOCP on a kept Clarabel solver, single and batch;
  ``socp/clarabel (solver call)`` is the same run's bare ``update`` + ``solve`` time;
* every other registered ``socp`` backend with a batch path of its own (``socp/batch``),
  batch and single.

:func:`flask_speed_ratio` times them on the flask (each round compiles every path afresh;
build times are recorded apart); optima of the linearized paths are checked against the
primal LP's of the same run. :func:`scaling_study` repeats the measurement over the
number of fingers ``m`` and over the resolution ``(J, K)`` of the elliptical flask, fits
log-log growth exponents against ``m`` and against the number of primitive wrenches
``N = sum_i l_i`` (the paper's ``O(m l)``), and compares the fast backend's two routes.

Rendering (Markdown, plots, the command line) is in :mod:`gripbench.report.sections.speed`; run
``gripbench speed`` (or ``python -m gripbench.report.sections.speed``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import pandas as pd

from gripbench.harness.solver_split import solver_seconds, split_means, verification_seconds
from gripbench.harness.timing import Block, TimedPath, measure
from gripbench.model.grasp import Grasp
from gripbench.programs import BUILTIN_BACKENDS, CompiledProblem, backends, objective_table
from gripbench.programs import compile as compile_problem
from gripbench.scenarios.flask import whirling_flask

__all__ = [
    "BATCH",
    "CLARABEL",
    "CLARABEL_CALL",
    "FAST",
    "PRIMAL",
    "SINGLE",
    "SpeedPath",
    "flask_paths",
    "flask_speed_ratio",
    "measure_paths",
    "socp_batch_paths",
    "summarize",
    "vectorized",
]

FAST = "polar_lp/fast"
CLARABEL = "socp/clarabel"
CLARABEL_CALL = "socp/clarabel (solver call)"
PRIMAL = "primal_lp/highs"
SINGLE, BATCH = "single", "batch"


@dataclass(frozen=True)
class SpeedPath:
    """One path of the study: a formulation and backend, compile options, and a mode."""

    name: str
    formulation: str
    backend: str
    mode: str  # "single": one solve call per wrench; "batch": one solve_many call
    options: tuple[tuple[str, Any], ...] = ()

    @property
    def key(self) -> str:
        """``name mode``: unique within a study."""
        return f"{self.name} {self.mode}"


def vectorized(problem: Any) -> bool:
    """Whether a compiled problem's ``solve_many`` is a batch path of its own.

    False when it is the base class's loop over ``solve`` (then a ``batch`` time of that
    path measures the loop, and the tables say so).
    """
    base = CompiledProblem
    cls = type(problem)
    return any(getattr(cls, name, None) is not getattr(base, name, None)
               for name in ("solve_many", "_solve_batch") if hasattr(base, name))


def socp_batch_paths() -> tuple[SpeedPath, ...]:
    """Exact backends besides Clarabel and cvxpy (the vectorized ``socp/batch``)."""
    out: list[SpeedPath] = []
    for b in backends("socp"):
        if b not in ("clarabel", "cvxpy"):
            out += [SpeedPath(f"socp/{b}", "socp", b, BATCH),
                    SpeedPath(f"socp/{b}", "socp", b, SINGLE)]
    return tuple(out)


def plugin_paths(formulations: Sequence[str] | None = None,
                 modes: Sequence[str] = (BATCH, SINGLE)) -> tuple[SpeedPath, ...]:
    """Paths of the backends registered beyond gripbench's own (plugins), in ``modes``.

    An exact (``socp``) plugin backend is already one of :func:`socp_batch_paths`; the
    others are listed here, of ``formulations`` only if given. A plugin without a batch
    path of its own has its ``batch`` time measure the loop over ``solve`` (the table's
    ``vectorized`` column says so).
    """
    out: list[SpeedPath] = []
    for form, backend, _ in objective_table():
        if (form, backend) in BUILTIN_BACKENDS or form == "socp":
            continue
        if formulations is None or form in formulations:
            out += [SpeedPath(f"{form}/{backend}", form, backend, mode) for mode in modes]
    return tuple(out)


def flask_paths() -> tuple[SpeedPath, ...]:
    """Return the paths of the flask comparison (exact batch backends and plugins included)."""
    return (
        SpeedPath(FAST, "polar_lp", "fast", BATCH),
        SpeedPath(FAST, "polar_lp", "fast", SINGLE),
        SpeedPath("polar_lp/highs", "polar_lp", "highs", SINGLE),
        SpeedPath(PRIMAL, "primal_lp", "highs", SINGLE),
        SpeedPath(CLARABEL, "socp", "clarabel", SINGLE),
        SpeedPath(CLARABEL, "socp", "clarabel", BATCH),
        *socp_batch_paths(),
        *plugin_paths(),
    )


def _timed(path: SpeedPath, grasp: Grasp, J: int, K: int) -> TimedPath:
    options = dict(path.options)
    return TimedPath(path.key, path.mode, lambda: compile_problem(
        grasp, path.formulation, path.backend, J=J, K=K, **options))


def _frames(spec: dict[str, SpeedPath], blocks: list[Block], every: int = 1
            ) -> list[pd.DataFrame]:
    frames = []
    for block in blocks:
        path = spec[block.path.name]
        sols = block.solutions
        n = len(sols)
        base = {
            "path": path.name, "mode": path.mode, "round": block.round,
            "wrench": (block.start + np.arange(n)) * every,
            "objective": [s.total_normal_force for s in sols],
            "found": [s.found for s in sols], "build_s": block.build_time,
            "route": getattr(block.problem, "route", ""),
            "vectorized": vectorized(block.problem),
        }
        frames.append(pd.DataFrame({**base, "time_s": block.times,
                                    "solver_s": solver_seconds(sols),
                                    "verification_s": verification_seconds(sols)}))
        if path.formulation == "socp" and path.mode == SINGLE and path.backend == "clarabel":
            call = [s.extras.get("backend_solve_time", np.nan) for s in sols]
            frames.append(pd.DataFrame({**base, "path": CLARABEL_CALL, "vectorized": False,
                                        "time_s": np.asarray(call, dtype=float),
                                        "solver_s": np.nan, "verification_s": np.nan}))
    return frames


WARMUP_WRENCHES = 10
"""Wrenches of the untimed warm-up of every path (imports, caches, first-call costs)."""


def settle_routes(paths: Sequence[SpeedPath], grasp: Grasp, wrenches: np.ndarray,
                  J: int, K: int) -> list[SpeedPath]:
    """Fix the fast backend's batch route to the one its ``auto`` probe picks, untimed.

    ``method="auto"`` probes both routes on the first large ``solve_many`` of each compiled
    problem. The timed rounds compile every path afresh, so without this the probe (both
    routes' kernels loaded, both run on the head of the batch) would be timed in every
    round. Each such batch path is compiled once here and given the whole batch, as a
    round would; the timed paths then compile with ``method=`` the route it chose, and the
    tables' ``route`` column names it.
    """
    out: list[SpeedPath] = []
    for path in paths:
        options = dict(path.options)
        if (path.formulation, path.backend, path.mode) == ("polar_lp", "fast", BATCH) and \
                options.get("method", "auto") == "auto":
            probe = compile_problem(grasp, "polar_lp", "fast", J=J, K=K, **options)
            probe.solve_many(wrenches)
            options["method"] = probe.route  # type: ignore[attr-defined]
            path = replace(path, options=tuple(sorted(options.items())))
        out.append(path)
    return out


def measure_paths(
    grasp: Grasp,
    wrenches: np.ndarray,
    *,
    J: int = 10,
    K: int = 1,
    repeats: int = 5,
    paths: Sequence[SpeedPath] | None = None,
    warmup: bool = True,
    single_every: int = 1,
) -> pd.DataFrame:
    """Per-wrench times of several paths, timed by :func:`gripbench.harness.timing.measure`.

    Parameters
    ----------
    grasp : Grasp
    wrenches : ndarray, shape (n, 6)
    J, K : int
        Linearization resolution for the linearized paths.
    repeats : int
        Timed rounds; each compiles every path afresh and solves all wrenches, the paths
        taking turns in a rotating order.
    paths : sequence of SpeedPath, optional
        :func:`flask_paths` by default.
    warmup : bool
        An untimed pass over the first :data:`WARMUP_WRENCHES` wrenches first (a batch
        path's over one whole batch), and the fast backend's batch route settled before
        the timed rounds (:func:`settle_routes`).
    single_every : int
        Mode ``single`` paths solve every ``single_every``-th wrench only (a single call's
        time does not depend on how many calls follow; a batch path's per-wrench time
        does, so batch paths always solve the whole trajectory). The single paths take
        turns among themselves and the batch paths among themselves: every ratio of
        like against like comes from one rotation.

    Returns
    -------
    pandas.DataFrame
        Long format, one row per (path, mode, round, wrench): ``path``, ``mode``,
        ``round``, ``wrench`` (index in ``wrenches``), ``time_s``, ``objective``,
        ``found``, ``build_s``, ``route``, ``vectorized``, ``solver_s`` (the solution's
        ``solver_time``, NaN where it has none) and ``verification_s``; the Clarabel
        single path adds a ``... (solver call)`` row set with the backend's own solve time.
    """
    paths = list(flask_paths() if paths is None else paths)
    if warmup:
        paths = settle_routes(paths, grasp, np.asarray(wrenches, dtype=float), J, K)
    spec = {p.key: p for p in paths}
    every = max(1, int(single_every))
    groups = [(paths, wrenches, 1)] if every == 1 else [
        ([p for p in paths if p.mode == BATCH], wrenches, 1),
        ([p for p in paths if p.mode == SINGLE], wrenches[::every], every)]
    frames: list[pd.DataFrame] = []
    for group, part, step in groups:
        if not group:
            continue
        blocks = measure([_timed(p, grasp, J, K) for p in group], part, rounds=int(repeats),
                         warmup=WARMUP_WRENCHES if warmup else 0, fresh=True)
        frames += _frames(spec, blocks, step)
    return pd.concat(frames, ignore_index=True)


def summarize(samples: pd.DataFrame, reference: str = PRIMAL) -> pd.DataFrame:
    """Per-(path, mode) medians (microseconds), optimum agreement and like-for-like ratios.

    ``max_rel_diff`` compares each linearized path's optima with ``reference``'s (the
    primal LP) wrench by wrench. ``exact_over_path`` is the median of the fastest exact
    (SOCP) path *of the same mode* over this path's median (NaN when no exact path has
    that mode). ``wall_us``, ``solver_us``, ``overhead_us`` and ``verification_us`` are
    per-wrench means (:func:`~gripbench.harness.solver_split.split_means`: solver plus
    overhead is the wall time; NaN solver and overhead where not measured).
    """
    first = samples["round"] == samples["round"].min()
    ref = samples[(samples.path == reference) & first].drop_duplicates("wrench")
    ref_obj = ref.set_index("wrench")["objective"]
    rows = []
    for (name, mode), grp in samples.groupby(["path", "mode"], sort=False):
        t = grp.time_s.to_numpy() * 1e6
        obj = grp[grp["round"] == grp["round"].min()].set_index("wrench")["objective"]
        linear = not name.startswith("socp")
        rel = (np.abs(obj - ref_obj) / np.maximum(np.abs(ref_obj), 1e-300)).max() \
            if linear and len(ref_obj) else np.nan
        split = split_means(grp.time_s.to_numpy(),
                            grp["solver_s"].to_numpy() if "solver_s" in grp else [],
                            grp["verification_s"].to_numpy() if "verification_s" in grp
                            else None)
        rows.append({
            "path": name,
            "mode": mode,
            "vectorized": bool(grp.vectorized.iloc[0]),
            "median_us": float(np.median(t)),
            "q25_us": float(np.percentile(t, 25)),
            "q75_us": float(np.percentile(t, 75)),
            "n_samples": int(t.size),
            "all_found": bool(grp.found.all()),
            "max_rel_diff": float(rel),
            "build_ms": float(grp.build_s.median() * 1e3),
            "route": str(grp.route.iloc[0]),
            **split,
        })
    table = pd.DataFrame(rows)
    exact = table[table.path.str.startswith("socp") & ~table.path.str.endswith("(solver call)")]
    best = exact.groupby("mode").median_us.min()
    table["exact_over_path"] = table["mode"].map(best) / table.median_us
    return table


def flask_speed_ratio(
    n_points: int = 300,
    J: int = 10,
    K: int = 1,
    repeats: int = 5,
    model: str = "linear",
    single_every: int = 1,
) -> pd.DataFrame:
    """Run the flask comparison: per-(path, mode) medians of every path.

    Parameters
    ----------
    n_points : int
        Wrenches over one period of the whirling flask.
    J, K : int
    repeats : int
        Timed rounds (see :func:`measure_paths`).
    model : {"linear", "elliptical"}
        Soft-finger model of the flask.
    single_every : int
        Mode ``single`` paths solve every ``single_every``-th wrench (see
        :func:`measure_paths`).

    Returns
    -------
    pandas.DataFrame
        :func:`summarize`'s table with the set-up columns ``model``, ``J``, ``K``,
        ``n_points``, ``rounds``, ``single_every`` and the fast backend's facet counts (``n_faces``,
        ``n_simplices``, ``max_face_size``, ``n_primitives``).
    """
    flask = whirling_flask(model)
    _, wrenches = flask.trajectory(n_points=n_points)
    samples = measure_paths(flask.grasp, wrenches, J=J, K=K, repeats=repeats,
                            single_every=single_every)
    table = summarize(samples)
    fc = compile_problem(flask.grasp, "polar_lp", "fast", J=J, K=K).facet_counts  # type: ignore[attr-defined]
    setup = {"model": model, "J": J, "K": K, "n_points": n_points, "rounds": repeats,
             "single_every": max(1, int(single_every))}
    for key in ("n_faces", "n_simplices", "max_face_size", "n_primitives"):
        setup[key] = fc.get(key)
    for k, (name, value) in enumerate(setup.items()):
        table.insert(k, name, value)
    return table
