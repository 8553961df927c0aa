"""A backend that breaks the contract: a SolverError from solve(), a failing row in check_backend.

Also check_backend's references follow the objective it compiles with, and it refuses to
pass on no cases.
"""

from __future__ import annotations

import numpy as np
import pytest

import gripbench as gb
from _plugin_registry import isolated  # noqa: F401
from gripbench.programs import RawBatch
from gripbench.programs.lp.primal_lp import PrimalLP
from gripbench.scenarios import whirling_flask
from gripbench.testing import case, check_backend


def _raises(self, w):
    raise RuntimeError("the solver library blew up")


def _wrong_shape(self, w):
    raw = PrimalLP._solve(self, w)
    raw.forces = np.zeros(5)
    return raw


def _string_status(self, w):
    raw = PrimalLP._solve(self, w)
    raw.status = "optimal"
    return raw


def _none(self, w):
    return None


FAULTS = {
    "raises": (_raises, r"raised in _solve(_batch)?: RuntimeError: the solver library blew up"),
    "wrong_shape": (_wrong_shape, r"returned forces of shape \(5,\), expected \(3, 4\)"),
    "string_status": (_string_status, r"returned the status 'optimal', not a gripbench.Status"),
    "none": (_none, r"returned NoneType from _solve, not a gripbench.programs.RawResult"),
}


def _faulty(name: str) -> type:
    """Return a primal-LP backend whose _solve breaks the contract as FAULTS[name] says."""
    return type(f"Faulty_{name}", (PrimalLP,), {"backend": name, "_solve": FAULTS[name][0]})


@pytest.fixture(scope="module")
def flask():
    return whirling_flask(model="linear").grasp


@pytest.mark.parametrize("fault", sorted(FAULTS))
def test_a_backend_breaking_the_contract_is_a_solver_error_naming_it(flask, fault):
    problem = _faulty(fault)(flask, J=6, K=1)
    w = np.array([0.1, 0.0, -0.98, 0.0, -0.65, 0.0])
    for call in (lambda: problem.solve(w), lambda: problem.solve_many(np.stack([w, 2 * w]))):
        with pytest.raises(gb.SolverError, match=FAULTS[fault][1]) as info:
            call()
        assert f"primal_lp/{fault}" in str(info.value)
    assert problem.solve(np.zeros(6)).found  # the zero wrench never reaches the backend


def test_a_backend_raising_has_its_exception_chained(flask):
    with pytest.raises(gb.SolverError) as info:
        _faulty("raises")(flask, J=6, K=1).solve(np.ones(6))
    assert isinstance(info.value.__cause__, RuntimeError)


def test_gripbench_errors_of_a_backend_pass_unchanged(flask):
    def refuse(self, w):
        raise gb.InputError("this backend takes no torques")

    cls = type("Refusing", (PrimalLP,), {"backend": "refusing", "_solve": refuse})
    with pytest.raises(gb.InputError, match="takes no torques"):
        cls(flask, J=6, K=1).solve(np.ones(6))


def test_a_batch_hook_returning_too_few_rows_is_a_solver_error(flask):
    def short(self, wrenches):
        return RawBatch.from_results([PrimalLP._solve(self, wrenches[0])], self.grasp.m)

    cls = type("Short", (PrimalLP,), {"backend": "short", "_solve_batch": short})
    with pytest.raises(gb.SolverError, match="returned 1 statuses for 3 wrenches"):
        cls(flask, J=6, K=1).solve_many(np.ones((3, 6)))


@pytest.mark.usefixtures("isolated")
@pytest.mark.parametrize("fault", sorted(FAULTS))
def test_check_backend_reports_a_broken_backend_in_its_table(fault):
    gb.register_backend("primal_lp", fault)(_faulty(fault))
    with pytest.raises(AssertionError) as info:
        check_backend("primal_lp", fault, cases=[case("flask-linear")])
    text = str(info.value)
    assert f"primal_lp/{fault} (lp, rtol=1e-06) FAILS 1 of 1 checks" in text
    assert "flask-linear  solve  FAIL" in text and "SolverError" in text


@pytest.mark.slow
@pytest.mark.parametrize(("formulation", "backend", "objective"), [
    ("socp", "clarabel", "max_normal"), ("socp", "clarabel", "norm2"),
    ("socp", "cvxpy", "max_normal"), ("primal_lp", "highs", "max_normal"),
    ("qp", "osqp", "norm2"),
])
def test_check_backend_judges_the_objective_it_compiles_with(formulation, backend, objective):
    picked = [case("flask-linear"), case("random-mixed"), case("unbalanceable-square")]
    report = check_backend(formulation, backend, objective=objective, cases=picked)
    assert report.passed
    assert {c.rule for c in report.checks if c.ok} >= {"verified", "optimum", "force_unit"}


def test_the_objective_references_are_those_of_the_objective():
    c = case("flask-linear")
    sums, maxima = c.exact_optima_of("sum_normal"), c.exact_optima_of("max_normal")
    np.testing.assert_array_equal(sums, c.exact_optima)
    assert np.all(maxima < sums) and np.all(maxima > sums / c.grasp.m * (1 - 1e-9))
    lp_max = c.lp_optima(objective="max_normal")
    assert np.all(lp_max >= maxima * (1 - 1e-9))
    squares = c.exact_optima_of("norm2", spin_scale=2.0)
    assert np.all(c.lp_optima(objective="norm2", spin_scale=2.0) >= squares * (1 - 1e-6))
    assert not np.array_equal(squares, c.exact_optima_of("norm2"))  # spin_scale counts


def test_an_lp_posing_as_exact_for_max_normal_is_caught():
    with pytest.raises(AssertionError, match="differs from exact"):
        check_backend("primal_lp", "highs", kind="exact", objective="max_normal",
                      cases=[case("flask-linear")])


@pytest.mark.parametrize("picked", [[], (), ["flask-linear"]])
def test_check_backend_refuses_to_pass_on_no_cases(picked):
    with pytest.raises(gb.InputError, match="at least one ReferenceCase"):
        check_backend("polar_lp", "highs", cases=picked)
