"""Bad input to the Python API gets gripbench's errors, raised before any work.

Every case below used to escape as a TypeError, AttributeError or ValueError raised deep
inside numpy, cvxpy or Clarabel; each must now be a :class:`gripbench.InputError` (or
another :class:`gripbench.GripbenchError`) raised before any work, with a message that
names what is wrong. Solver settings the solver rejects fail at compile.
"""

from __future__ import annotations

import numpy as np
import pytest

import gripbench as gb


@pytest.mark.parametrize(("call", "words"), [
    (lambda g: gb.Grasp(None), "iterable"),
    (lambda g: gb.Grasp(5), "iterable"),
    (lambda g: gb.Grasp.from_arrays([["a", "b", "c"]], [[1, 0, 0]], gb.HardFinger(0.5)),
     "numeric"),
    (lambda g: gb.Grasp.from_arrays([[1, 0, 0], [1, 0]], [[1, 0, 0], [0, 1, 0]],
                                  gb.HardFinger(0.5)), "numeric"),
    (lambda g: gb.compile(g, ["socp"]), "formulation must be a name"),
    (lambda g: gb.compile(g, "socp", ["clarabel"]), "backend must be a name"),
    (lambda g: gb.compile(None, "polar_lp"), "gripbench.Grasp"),
    (lambda g: gb.compile(g, "polar_lp", recovry="nnls"), "recovry"),
    (lambda g: gb.compile(g, "socp", tolerances={"residual": 1e-3}), "Tolerances"),
    (lambda g: gb.compile(g, "socp", "clarabel", settings={"max_iter": "many"}), "max_iter"),
    (lambda g: gb.compile(g, "socp", "clarabel", settings=["max_iter"]), "dict"),
    (lambda g: gb.compile(g, "primal_lp", highs_options={"no_such_option": 1}),
     "no_such_option"),
    (lambda g: gb.force_closure(None), "gripbench.Grasp"),
    (lambda g: gb.verify_forces(g, np.zeros(6), np.zeros((2, 4))), "shape"),
    (lambda g: gb.verify_forces(g, np.zeros(5), np.zeros((3, 4))), "shape"),
    (lambda g: gb.verify_forces(g, np.zeros(6), [["a"] * 4] * 3), "numeric"),
    (lambda g: gb.wrench_rank([["a"]]), "numeric"),
    (lambda g: gb.wrench_rank(np.ones((5, 3))), "(6, N)"),
    (lambda g: gb.Tolerances(residual=float("nan")), "residual"),
    (lambda g: gb.Tolerances(cone=-1e-6), "cone"),
    (lambda g: gb.Tolerances(coefficient="small"), "coefficient"),
    (lambda g: gb.SoftFinger(1e300, 0.1), "mu"),
    (lambda g: gb.SoftFinger(0.5, 1e300), "mu_s"),
    (lambda g: gb.HardFinger(1e300), "mu"),
    (lambda g: gb.compile(g, "primal_lp").solve([1j, 0, 0, 0, 0, 1]), "real numbers"),
    (lambda g: gb.compile(g, "primal_lp").solve(["0", "0", "-1", "0", "0", "0"]),
     "real numbers"),
    (lambda g: gb.compile(g, "socp").solve_many(np.ones((2, 6), dtype=complex)),
     "real numbers"),
    (lambda g: gb.compile(g, "polar_lp").solve_many([["1"] * 6]), "real numbers"),
    (lambda g: gb.compile(g, "polar_lp").solve([0, 0, -1, 0, 0, None]), "numeric"),
    (lambda g: gb.Grasp.from_arrays([[1j, 0, 0]], [[1, 0, 0]], gb.HardFinger(0.5)),
     "real numbers"),
    (lambda g: gb.Grasp.from_arrays([["1", "0", "0"]], [[1, 0, 0]], gb.HardFinger(0.5)),
     "real numbers"),
])
def test_bad_api_input_is_an_input_error(flask_grasp, call, words):
    g = flask_grasp(gb.SoftFinger(0.5, 0.3))
    with pytest.raises(gb.InputError) as info:
        call(g)
    assert words in str(info.value)


def test_unknown_option_lists_the_known_ones(flask_grasp):
    g = flask_grasp()
    with pytest.raises(gb.InputError, match=r"known: .*recovery"):
        gb.compile(g, "polar_lp", recovry="nnls")


def test_valid_tolerances_still_work(flask_grasp):
    g = flask_grasp()
    tol = gb.Tolerances(residual=1e-9, cone=0, coefficient=1e-12, active=1e-6)
    assert tol.cone == 0.0
    sol = gb.solve(g, [0.1, 0, -0.98, 0, -0.65, 0], "primal_lp", tolerances=tol)
    assert sol.found, sol.message


@pytest.mark.parametrize(("options", "words"), [
    ({"formulation": "qp", "backend": "osqp", "settings": {"bogus_key": 1}}, "OSQP rejected"),
    ({"formulation": "qp", "backend": "osqp", "settings": {"max_iter": "abc"}},
     "OSQP rejected"),
    ({"formulation": "qp", "backend": "osqp", "settings": {"max_iter": -5}}, "OSQP rejected"),
    ({"formulation": "qp", "backend": "osqp", "settings": {"eps_abs": "x"}}, "eps_abs"),
    ({"formulation": "qp", "backend": "qpsolvers", "solver": "osqp",
      "solver_options": {"eps_abs": "x"}}, "eps_abs"),
    ({"formulation": "socp", "backend": "clarabel", "settings": {"max_iter": -5}},
     "max_iter"),
    ({"formulation": "socp", "backend": "clarabel", "settings": {1: 2}}, "unknown Clarabel"),
    ({"formulation": "socp", "backend": "cvxpy", "solver_options": {"solver": "ECOS"}},
     "solver=..."),
    *[({"formulation": "qp", "backend": "qpsolvers", "solver": solver,
        "solver_options": {"bogus_key": 1}}, f"{solver} rejected the solver_options")
      for solver in ("osqp", "clarabel", "daqp", "ecos", "proxqp", "quadprog", "scs")],
    *[({"formulation": "socp", "backend": "cvxpy", "solver": solver,
        "solver_options": {"bogus_key": 1}}, f"{solver} rejected the solver_options")
      for solver in ("CLARABEL", "ECOS", "SCS")],
])
def test_bad_solver_settings_are_input_errors_at_compile(flask_grasp, options, words):
    """A setting the solver rejects fails compile with gripbench's error, not the solver's."""
    options = dict(options)
    formulation, backend = options.pop("formulation"), options.pop("backend")
    with pytest.raises(gb.InputError, match=words.replace(".", r"\.")):
        gb.compile(flask_grasp(gb.SoftFinger(0.5, 0.3)), formulation, backend, J=6,
                   **options)


@pytest.mark.parametrize(("backend", "solver"), [("qpsolvers", "osqp"), ("qpsolvers", "daqp"),
                                                 ("cvxpy", "ECOS"), ("cvxpy", "SCS")])
def test_known_solver_options_pass_the_check(flask_grasp, backend, solver):
    """Options the solver knows compile and reach it (a tiny iteration limit shows)."""
    formulation = "qp" if backend == "qpsolvers" else "socp"
    limit = {"osqp": {"max_iter": 1}, "daqp": {"iter_limit": 1}, "ECOS": {"max_iters": 0},
             "SCS": {"max_iters": 1}}[solver]
    grasp = flask_grasp(gb.SoftFinger(0.5, 0.3))
    problem = gb.compile(grasp, formulation, backend, J=6, solver=solver, solver_options=limit)
    sol = problem.solve(np.array([0.0, 0.0, -1.0, 0.0, 0.0, 0.0]))
    assert not sol.found, sol.status


@pytest.mark.parametrize(("backend", "option"), [
    ("osqp", "extrapolate"), ("osqp", "repair"), ("daqp", "warm_start"), ("daqp", "fallback"),
    ("qpsolvers", "repair"),
])
@pytest.mark.parametrize("value", [1, "yes", None])
def test_a_qp_flag_that_is_not_true_or_false_is_an_input_error(backend, option, value):
    grasp = gb.scenarios.whirling_flask("linear").grasp
    with pytest.raises(gb.InputError, match=f"{option} must be True or False, got {value!r}"):
        gb.compile(grasp, "qp", backend, J=8, K=1, **{option: value})
    assert gb.compile(grasp, "qp", backend, J=8, K=1, **{option: False}).solve(
        [0.0, 0.0, -9.81, 0.0, 0.0, 0.0]).found
