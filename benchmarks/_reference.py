"""Side-by-side reference runs of the benchmark suites, with gripbench's one timing method.

pytest-benchmark times every benchmark on its own (its calibration, its rounds, one after
the other): right for tracking a path's regressions in CI (``make bench-compare``), not for
the ratio of two paths, which a drift of a shared machine between two benchmarks would bias.
The reference runs time the paths that a suite compares *together* with
:func:`gripbench.harness.timing.measure` (warm-up, paths taking turns in a rotating order,
collector paused inside each timed block, a fresh compile for every round) and give
per-wrench medians with ratios like against like (single against single, batch against
batch):

* :data:`SUITES` on every case of :mod:`_bench_cases`, mode ``batch`` (``solve_many``, what
  the suites' ``test_solve`` benchmarks time);
* :data:`FLASK_J10`: the fast backend's routes and one-by-one solve on the flask at the
  paper's J = 10, K = 1, against the exact SOCP in both modes.

``test_bench_reference.py`` runs them (short mode in ``make test``; in ``make bench`` the
table goes into the benchmark JSON's ``extra_info``); ``python benchmarks/_reference.py``
prints them at full size.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

import gripbench as gb
from gripbench.harness.timing import TimedPath, iter_path_blocks, measure

Path_ = tuple[str, str, str, dict[str, Any]]
"""(label, mode, formulation/backend, compile options)."""

SUITES: tuple[Path_, ...] = (
    ("polar_lp/highs", "batch", "polar_lp/highs", {}),
    ("polar_lp/fast", "batch", "polar_lp/fast", {}),
    ("primal_lp/highs", "batch", "primal_lp/highs", {}),
    ("qp/qpsolvers/osqp", "batch", "qp/qpsolvers", {"solver": "osqp"}),
    ("socp/clarabel", "batch", "socp/clarabel", {}),
    ("socp/cvxpy", "batch", "socp/cvxpy", {}),
    ("socp/batch", "batch", "socp/batch", {}),
)
"""The paths of the per-backend suites (``test_bench_<formulation>_<backend>.py``)."""

FLASK_J10: tuple[Path_, ...] = (
    ("polar_lp/fast auto", "batch", "polar_lp/fast", {}),
    ("polar_lp/fast facets", "batch", "polar_lp/fast", {"method": "facets"}),
    ("polar_lp/fast active_set", "batch", "polar_lp/fast", {"method": "active_set"}),
    ("polar_lp/fast auto", "single", "polar_lp/fast", {}),
    ("socp/clarabel", "batch", "socp/clarabel", {}),
    ("socp/clarabel", "single", "socp/clarabel", {}),
    ("socp/batch", "batch", "socp/batch", {}),
)
"""The group ``flask J=10 K=1, 300 wrenches`` of ``test_bench_fast_polar.py``, with the
exact SOCP beside it in both modes."""

EXACT = "socp/"
_FAMILY = {"polar_lp": "lp", "primal_lp": "lp", "socp": "socp"}


def _compile(grasp: gb.Grasp, target: str, options: dict[str, Any], J: int, K: int) -> Any:
    formulation, backend = target.split("/")
    return gb.compile(grasp, formulation, backend, J=J, K=K, **options)


def side_by_side(
    grasp: gb.Grasp,
    wrenches: np.ndarray,
    paths: Sequence[Path_],
    *,
    J: int,
    K: int,
    rounds: int = 3,
    warmup: int = 5,
) -> pd.DataFrame:
    """Per-wrench medians of ``paths`` timed together, and their like-for-like ratios.

    Returns
    -------
    DataFrame
        One row per path: ``path``, ``mode``, ``median_us``, ``n_samples``,
        ``all_found``, ``max_rel_diff`` (largest relative difference of the path's optima
        from those of the first path of its family in ``paths``: the LPs, polar and
        primal, agree with each other, the exact SOCP backends with each other, the QP
        with itself) and ``exact_over_path`` (the fastest exact path of the same mode over
        this one).
    """
    timed = [TimedPath(f"{label} {mode}", mode,
                       lambda t=target, o=options: _compile(grasp, t, o, J, K))
             for label, mode, target, options in paths]
    blocks = measure(timed, wrenches, rounds=rounds, warmup=min(warmup, len(wrenches)),
                     fresh=True)
    rows, first = [], {}
    for (label, mode, target, _), path in zip(paths, timed):
        mine = list(iter_path_blocks(blocks, path.name))
        times = np.concatenate([b.times for b in mine]) * 1e6
        optima = np.concatenate([[s.total_normal_force for s in b.solutions]
                                 for b in mine if b.round == 0])
        ref = first.setdefault(_FAMILY.get(target.split("/")[0], target), optima)
        rows.append({"path": label, "mode": mode, "median_us": float(np.median(times)),
                     "n_samples": int(times.size),
                     "all_found": all(s.found for b in mine for s in b.solutions),
                     "max_rel_diff": float(np.max(np.abs(optima - ref) / np.abs(ref)))})
    table = pd.DataFrame(rows)
    best = table[table.path.str.startswith(EXACT)].groupby("mode").median_us.min()
    table["exact_over_path"] = table["mode"].map(best) / table.median_us
    return table


if __name__ == "__main__":
    from _bench_cases import CASES, J, K, make_case

    pd.set_option("display.width", 160)
    for name in CASES:
        case = make_case(name, full=True)
        print(f"\n{name} ({len(case.wrenches)} wrenches, J = {J}, K = {K}), solve_many:")
        print(side_by_side(case.grasp, case.wrenches, SUITES, J=J, K=K).to_string())
    flask = gb.scenarios.whirling_flask("linear")
    _, wrenches = flask.trajectory(300)
    print("\nflask J = 10, K = 1, 300 wrenches:")
    print(side_by_side(flask.grasp, wrenches, FLASK_J10, J=10, K=1).to_string())
