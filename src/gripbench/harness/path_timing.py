"""Several methods timed side by side on one grasp, each in a mode: the speed studies' tool.

A *path* is a ``(Method, mode)`` pair: what to compile (:class:`gripbench.harness.tasks.Method`,
the one value type for what to run) and how it is timed, ``single`` (one ``solve`` call per
wrench) or ``batch`` (one ``solve_many`` call, its wall time over ``n``). Every path is
timed through gripbench's own API with the one timing method of
:mod:`gripbench.harness.timing` (warm-up, rotating order, collector paused inside each
timed block, ``perf_counter``), so each per-wrench time includes the same input
validation, verification (exact cones, equilibrium) and :class:`Solution` construction.

:func:`measure_paths` returns the long table (one row per path, round and wrench; each row
carries the method's ``formulation``, ``backend`` and whether it is ``exact``, asked of its
class), :func:`summarize` the per-(path, mode) medians and like-for-like ratios.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np
import pandas as pd

from gripbench.harness.solver_split import solver_seconds, split_means, verification_seconds
from gripbench.harness.tasks import Method
from gripbench.harness.timing import Block, TimedPath, measure
from gripbench.model.grasp import Grasp
from gripbench.programs import (
    BUILTIN_BACKENDS,
    CompiledProblem,
    exact_backends,
    is_exact,
    objective_table,
)

__all__ = [
    "BATCH",
    "CLARABEL",
    "CLARABEL_CALL",
    "FAST",
    "PRIMAL",
    "SINGLE",
    "WARMUP_WRENCHES",
    "MethodPath",
    "measure_paths",
    "path_key",
    "plugin_paths",
    "settle_routes",
    "socp_batch_paths",
    "summarize",
    "vectorized",
]

FAST = "polar_lp/fast"
CLARABEL = "socp/clarabel"
CLARABEL_CALL = "socp/clarabel (solver call)"
PRIMAL = "primal_lp/highs"
SINGLE, BATCH = "single", "batch"


MethodPath = tuple[Method, str]
"""A path: what to compile and its mode (``single`` or ``batch``)."""


def path_key(path: MethodPath) -> str:
    """``label mode``: unique within a study."""
    method, mode = path
    return f"{method.label} {mode}"


def vectorized(problem: Any) -> bool:
    """Whether a compiled problem's ``solve_many`` is a batch path of its own.

    False when it is the base class's loop over ``solve`` (then a ``batch`` time of that
    path measures the loop, and the tables say so).
    """
    base = CompiledProblem
    cls = type(problem)
    return any(getattr(cls, name, None) is not getattr(base, name, None)
               for name in ("solve_many", "_solve_batch") if hasattr(base, name))


def socp_batch_paths() -> tuple[MethodPath, ...]:
    """Exact backends besides Clarabel and cvxpy (the vectorized ``socp/batch``)."""
    out: list[MethodPath] = []
    for form, b in exact_backends():
        if (form, b) not in (("socp", "clarabel"), ("socp", "cvxpy")):
            out += [(Method(form, b), BATCH), (Method(form, b), SINGLE)]
    return tuple(out)


def plugin_paths(formulations: Sequence[str] | None = None,
                 modes: Sequence[str] = (BATCH, SINGLE)) -> tuple[MethodPath, ...]:
    """Paths of the backends registered beyond gripbench's own (plugins), in ``modes``.

    An exact plugin backend (its class says so) is already one of :func:`socp_batch_paths`; the
    others are listed here, of ``formulations`` only if given. A plugin without a batch
    path of its own has its ``batch`` time measure the loop over ``solve`` (the table's
    ``vectorized`` column says so).
    """
    out: list[MethodPath] = []
    for form, backend, _ in objective_table():
        if (form, backend) in BUILTIN_BACKENDS or is_exact(form, backend):
            continue
        if formulations is None or form in formulations:
            out += [(Method(form, backend), mode) for mode in modes]
    return tuple(out)


def _timed(path: MethodPath, grasp: Grasp, J: int, K: int) -> TimedPath:
    method, mode = path
    return TimedPath(path_key(path), mode, lambda: method.compile(grasp, J, K))


def _frames(spec: dict[str, MethodPath], blocks: list[Block], every: int = 1
            ) -> list[pd.DataFrame]:
    frames = []
    for block in blocks:
        method, mode = spec[block.path.name]
        sols = block.solutions
        n = len(sols)
        base = {
            "path": method.label, "mode": mode, "formulation": method.formulation,
            "backend": method.backend, "exact": method.exact, "round": block.round,
            "wrench": (block.start + np.arange(n)) * every,
            "objective": [s.total_normal_force for s in sols],
            "found": [s.found for s in sols], "build_s": block.build_time,
            "route": getattr(block.problem, "route", ""),
            "vectorized": vectorized(block.problem),
        }
        frames.append(pd.DataFrame({**base, "time_s": block.times,
                                    "solver_s": solver_seconds(sols),
                                    "verification_s": verification_seconds(sols)}))
        if (method.formulation, method.backend, mode) == ("socp", "clarabel", SINGLE):
            call = [s.extras.get("backend_solve_time", np.nan) for s in sols]
            frames.append(pd.DataFrame({**base, "path": CLARABEL_CALL, "vectorized": False,
                                        "time_s": np.asarray(call, dtype=float),
                                        "solver_s": np.nan, "verification_s": np.nan}))
    return frames


WARMUP_WRENCHES = 10
"""Wrenches of the untimed warm-up of every path (imports, caches, first-call costs)."""


def settle_routes(paths: Sequence[MethodPath], grasp: Grasp, wrenches: np.ndarray,
                  J: int, K: int) -> list[MethodPath]:
    """Fix the fast backend's batch route to the one its ``auto`` probe picks, untimed.

    ``method="auto"`` probes both routes on the first large ``solve_many`` of each compiled
    problem. The timed rounds compile every path afresh, so without this the probe (both
    routes' kernels loaded, both run on the head of the batch) would be timed in every
    round. Each such batch path is compiled once here and given the whole batch, as a
    round would; the timed paths then compile with ``method=`` the route it chose, and the
    tables' ``route`` column names it.
    """
    out: list[MethodPath] = []
    for method, mode in paths:
        options = dict(method.options)
        if (method.formulation, method.backend, mode) == ("polar_lp", "fast", BATCH) and \
                options.get("method", "auto") == "auto":
            probe = method.compile(grasp, J, K)
            probe.solve_many(wrenches)
            options["method"] = probe.route
            method = replace(method, options=tuple(sorted(options.items())))
        out.append((method, mode))
    return out


def measure_paths(
    grasp: Grasp,
    wrenches: np.ndarray,
    *,
    J: int = 10,
    K: int = 1,
    repeats: int = 5,
    paths: Sequence[MethodPath],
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
    paths : sequence of MethodPath
        What to time: ``(method, mode)`` pairs.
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
        Long format, one row per (path, mode, round, wrench): ``path`` (the method's
        label), ``mode``, ``formulation``, ``backend``, ``exact``, ``round``, ``wrench``
        (index in ``wrenches``), ``time_s``, ``objective``,
        ``found``, ``build_s``, ``route``, ``vectorized``, ``solver_s`` (the solution's
        ``solver_time``, NaN where it has none) and ``verification_s``; the Clarabel
        single path adds a ``... (solver call)`` row set with the backend's own solve time.
    """
    paths = list(paths)
    if warmup:
        paths = settle_routes(paths, grasp, np.asarray(wrenches, dtype=float), J, K)
    spec = {path_key(p): p for p in paths}
    every = max(1, int(single_every))
    groups = [(paths, wrenches, 1)] if every == 1 else [
        ([p for p in paths if p[1] == BATCH], wrenches, 1),
        ([p for p in paths if p[1] == SINGLE], wrenches[::every], every)]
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
    that mode; exact: the ``exact`` column, which the method's class decided).
    ``wall_us``, ``solver_us``, ``overhead_us`` and ``verification_us`` are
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
        exact = bool(grp["exact"].iloc[0])
        rel = (np.abs(obj - ref_obj) / np.maximum(np.abs(ref_obj), 1e-300)).max() \
            if not exact and len(ref_obj) else np.nan
        split = split_means(grp.time_s.to_numpy(),
                            grp["solver_s"].to_numpy() if "solver_s" in grp else [],
                            grp["verification_s"].to_numpy() if "verification_s" in grp
                            else None)
        rows.append({
            "path": name,
            "mode": mode,
            "formulation": str(grp["formulation"].iloc[0]),
            "backend": str(grp["backend"].iloc[0]),
            "exact": exact,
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
    best = table[table["exact"] & (table.path != CLARABEL_CALL)].groupby("mode").median_us.min()
    table["exact_over_path"] = table["mode"].map(best) / table.median_us
    return table


