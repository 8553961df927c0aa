"""Solvers by name: cvxpy conic solvers on every objective, the `gripbench solvers` listing."""

from __future__ import annotations

import pytest

import gripbench as gb
from gripbench.cli import main
from gripbench.programs.objectives import OBJECTIVES
from gripbench.programs.socp.cvxpy_backend import installed_socp_solvers
from gripbench.programs.solvers import solver_table

# each solver's own accuracy at gripbench's settings (SCS is first order)
ACCURACY = {"CLARABEL": 1e-6, "ECOS": 1e-6, "QOCO": 1e-5, "SCS": 1e-4}
CONIC = installed_socp_solvers()


@pytest.fixture(scope="module")
def mixed_case(random_fc_grasp, random_wrenches):
    return random_fc_grasp(11, m=4), random_wrenches(11, 2, torque_scale=50.0)


@pytest.mark.parametrize("solver", CONIC)
@pytest.mark.parametrize("objective", OBJECTIVES)
def test_cvxpy_solvers_agree_with_direct_clarabel(mixed_case, solver, objective):
    grasp, wrenches = mixed_case
    ref = gb.compile(grasp, "socp", "clarabel", objective=objective).solve_many(wrenches)
    got = gb.compile(grasp, "socp", "cvxpy", solver=solver, objective=objective)
    assert got.solver == solver.lower()
    rel = ACCURACY.get(solver, 1e-4)
    for a, b in zip(ref, got.solve_many(wrenches)):
        assert a.found and b.found, b.message
        assert b.objective == pytest.approx(a.objective, rel=rel)


def test_several_solvers_per_formulation():
    # the [solvers] extra is part of the dev install: the tests compare solvers
    table = solver_table().set_index(["formulation", "backend"])
    assert len(table.loc[("socp", "cvxpy"), "solvers"].split(", ")) >= 2
    assert len(table.loc[("qp", "qpsolvers"), "solvers"].split(", ")) >= 2


def test_unknown_cvxpy_solver_lists_installed(mixed_case):
    grasp, _ = mixed_case
    with pytest.raises(gb.SolverNotFoundError) as info:
        gb.compile(grasp, "socp", "cvxpy", solver="NO_SUCH")
    for name in CONIC:
        assert name in str(info.value)


def test_cli_lists_every_backend_with_its_solvers(capsys):
    assert main(["solvers"]) == 0
    out = capsys.readouterr().out
    lines = {tuple(line.split()[:2]): line for line in out.splitlines()[1:]}
    for form in gb.formulations():
        for backend in gb.backends(form):
            assert (form, backend) in lines
    assert all(name in lines[("socp", "cvxpy")] for name in CONIC)
    assert "max_normal" in lines[("primal_lp", "highs")]


@pytest.mark.parametrize("form,backend,key", [("socp", "cvxpy", "solver_options"),
                                              ("qp", "qpsolvers", "solver_options"),
                                              ("qp", "osqp", "settings")])
def test_solver_options_that_are_not_a_dict_are_an_input_error(mixed_case, form, backend, key):
    with pytest.raises(gb.InputError, match=f"{key} must be a dict"):
        gb.compile(mixed_case[0], form, backend, **{key: 5})
