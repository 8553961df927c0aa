"""pytest-benchmark: the linprog polar LP plugin beside polar_lp/fast and socp/clarabel.

Run it from the repository root (the ``gripbench_case`` argument comes from gripbench's
pytest plugin, installed with gripbench)::

    pytest examples/bench_linprog.py --benchmark-group-by=param:gripbench_case

Each benchmark is one ``solve_many`` over the case's wrenches (batch), so the three methods
are compared like with like; the solutions are checked against the case's references: none
found where the reference cannot balance the wrench, the reference optimum where found.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import gripbench as gb

gb.load_plugin(Path(__file__).with_name("linprog_backend.py"))

METHODS = ["polar_lp/linprog", "polar_lp/fast", "socp/clarabel"]


@pytest.mark.parametrize("method", METHODS)
def test_solve_many(benchmark, gripbench_case, method):
    """Time ``solve_many`` of each method on a case and check its optima."""
    formulation, backend = method.split("/")
    try:
        problem = gb.compile(gripbench_case.grasp, formulation, backend,
                             J=gripbench_case.J, K=gripbench_case.K)
    except gb.NotForceClosureError:
        pytest.skip("the paper's DFD needs a force-closure grasp")
    sols = benchmark(problem.solve_many, gripbench_case.wrenches)
    reference = gripbench_case.exact_optima if formulation == "socp" else (
        gripbench_case.lp_optima())
    found = np.array([s.found for s in sols])
    assert not found[~np.isfinite(reference)].any()
    optima = np.array([s.total_normal_force for s in sols])
    np.testing.assert_allclose(optima[found], reference[found], rtol=1e-6)
