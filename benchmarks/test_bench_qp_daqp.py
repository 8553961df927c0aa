"""pytest-benchmark pairs: qp / daqp (a kept DAQP model, hot started) beside qpsolvers' DAQP.

The flask (elliptical, J = 16, K = 4) along its 300-point trajectory, solved by ``qp/daqp``
(one ``daqp.Model`` per grasp: the equality's bounds updated per wrench, the working set
and its factorization carried over) and by ``qp/qpsolvers`` with ``solver="daqp"`` (DAQP
set up afresh on every call), single (``solve`` per wrench) and batch (``solve_many`` over
the trajectory), in one group per mode so that pytest-benchmark prints them side by side.

pytest-benchmark times each row on its own; :func:`daqp_ratios` times the two paths
together (:func:`gripbench.studies.kept_daqp.kept_daqp_comparison`, the report's
``kept_daqp`` table) and gives, per mode, the per-wrench times, their ratio, the largest
relative difference of each path's optima from Clarabel's at tight tolerance and DAQP's
mean iterations per wrench. ``python
benchmarks/test_bench_qp_daqp.py`` prints it at full size, then :func:`qp_matrix`: the QP
rows of the solver matrix (:func:`gripbench.studies.solver_matrix.solver_matrix`), the evidence for
the QP's default backend (``--out DIR`` also writes both tables there as CSV).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pandas as pd
import pytest

import gripbench as gb
from gripbench.harness.timing import MODES
from gripbench.studies.kept_daqp import PATHS, kept_daqp_comparison
from gripbench.studies.solver_matrix import matrix_entries, solver_matrix

J, K = 16, 4


def flask_trajectory(n_points: int) -> tuple[gb.Grasp, np.ndarray]:
    """Return the elliptical flask's grasp and ``n_points`` wrenches of its trajectory."""
    flask = gb.scenarios.whirling_flask("elliptical")
    return flask.grasp, flask.trajectory(n_points)[1]


def daqp_ratios(n_points: int = 300, rounds: int = 5, warmup: int = 20) -> pd.DataFrame:
    """Return the side-by-side table (:func:`~gripbench.studies.kept_daqp.kept_daqp_comparison`)."""
    return kept_daqp_comparison(n_points=n_points, J=J, K=K, rounds=rounds, warmup=warmup)


def qp_matrix(quick: bool = False) -> pd.DataFrame:
    """Run the solver matrix's QP rows (``norm2``: every QP backend and qpsolvers solver).

    After an untimed quick run of the same rows (imports, compiled kernels and first calls
    charged to none of them), the matrix's own protocol: the flask and seeded random grasps
    of mixed contact types, each row's success and shifted geometric means of the
    per-wrench time, single and batch. Sorted by the single-mode mean; ``fastest`` marks
    the fastest row, single and batch, among those that solve every case (success 1).
    """
    entries = [e for e in matrix_entries(("norm2",)) if e.formulation == "qp"]
    solver_matrix(quick=True, entries=entries)  # the warm-up
    table = solver_matrix(quick=quick, entries=entries).sort_values("sgm_single_us")
    complete = table[table.success == 1.0]
    table["fastest"] = ""
    for mode in ("single", "batch"):
        if len(complete):
            best = complete[f"sgm_{mode}_us"].idxmin()
            table.loc[best, "fastest"] = (table.loc[best, "fastest"] + " " + mode).strip()
    return table.reset_index(drop=True)


@pytest.fixture(scope="module")
def trajectory(bench_full: bool) -> tuple[gb.Grasp, np.ndarray]:
    return flask_trajectory(300 if bench_full else 4)


PAIRS = [(label, mode) for mode in MODES for label in PATHS]


@pytest.mark.parametrize(("label", "mode"), PAIRS, ids=[f"{lb}/{m}" for lb, m in PAIRS])
def test_qp_daqp_flask_elliptical_j16_k4(
    trajectory, label: str, mode: str, run_bench: Callable, benchmark: Any
) -> None:
    grasp, wrenches = trajectory
    benchmark.group = f"qp/daqp flask-elliptical J16 K4 {mode}"
    backend, options = PATHS[label]
    problem = gb.compile(grasp, "qp", backend, J=J, K=K, **options)
    if mode == "single":
        sols = run_bench(lambda: [problem.solve(w) for w in wrenches])
    else:
        sols = run_bench(problem.solve_many, wrenches)
    assert all(s.found for s in sols), [s.message for s in sols if not s.found][:1]


def test_qp_daqp_side_by_side(bench_full: bool, benchmark: Any) -> None:
    benchmark.group = "reference qp/daqp flask-elliptical J16 K4"
    table = benchmark.pedantic(
        daqp_ratios, kwargs={"n_points": 300 if bench_full else 4,
                             "rounds": 5 if bench_full else 1,
                             "warmup": 20 if bench_full else 0},
        rounds=1, iterations=1, warmup_rounds=0)
    benchmark.extra_info["side_by_side"] = table.to_dict("records")
    assert list(table["mode"]) == list(MODES) and table["found"].all()
    assert (table.rel_diff_daqp <= 1e-8).all()
    assert (table.daqp_first_iterations >= 1).all()


if __name__ == "__main__":
    import argparse
    from pathlib import Path

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, help="also write the tables there as CSV")
    args = parser.parse_args()
    pd.set_option("display.width", 200)
    ratios = daqp_ratios()
    print(f"flask (elliptical) J = {J}, K = {K}, 300-point trajectory; per-wrench times, "
          "single (solve per wrench) against single, batch (solve_many) against batch:")
    print(ratios.to_string(index=False))
    matrix = qp_matrix()
    print("\nthe solver matrix's QP rows (norm2; flask and random mixed grasps; shifted "
          "geometric means of the per-wrench time, us):")
    print(matrix.to_string(index=False))
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        ratios.to_csv(args.out / "qp_daqp_ratios.csv", index=False)
        matrix.to_csv(args.out / "qp_matrix.csv", index=False)
