"""An unbalanceable wrench is ``unbalanceable`` on every solver and objective, not a failure.

Several solvers find no solution without saying why (qpsolvers' ``found`` is False for
DAQP, ECOS, HiGHS, PIQP, ProxQP and quadprog; cvxpy's QOCO raises a solver error on an
infeasible problem). The QP backend then asks HiGHS whether its constraints are feasible
and the cvxpy backend asks Clarabel; a solver that fails on a wrench that *can* be balanced
stays a solver failure.

Whether a wrench can be balanced does not depend on the objective. Under ``norm2`` (a conic
QP whose objective grows as the square of the forces) Clarabel stopped
``AlmostPrimalInfeasible`` on wrenches the ``sum_normal`` problem calls infeasible, and
``socp/clarabel`` and ``socp/cvxpy`` reported them ``inaccurate``. The reference is
``sum_normal``'s verdict and, for the frictionless sphere, the mechanics: no normal through
the centre makes a torque about it.
"""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers

import gripbench as gb
from gripbench.programs.socp.cvxpy_backend import installed_socp_solvers

MODELS = [gb.HardFinger(0.5), gb.SoftFinger(0.5, 0.2), gb.SoftFinger(0.5, 0.2, "elliptical")]


def _from_below(model):
    """Three contacts that push the object up: an upward external force cannot be balanced."""
    positions = [(1.0, 0.0, 0.0), (-0.5, 0.866, 0.0), (-0.5, -0.866, 0.0)]
    return gb.Grasp.from_arrays(positions, [(0, 0, 1)] * 3, model, tangents=[(1, 0, 0)] * 3)


UPWARD = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]


@pytest.mark.parametrize("model", MODELS, ids=["hard", "soft-linear", "soft-elliptical"])
@pytest.mark.parametrize("solver", sorted(qpsolvers.available_solvers))
def test_every_qp_solver_reports_an_unbalanceable_wrench(model, solver):
    sol = gb.solve(_from_below(model), UPWARD, "qp", "qpsolvers", solver=solver, J=6, K=2)
    assert sol.status is gb.Status.UNBALANCEABLE, sol.message
    assert not sol.found and sol.forces is None


@pytest.mark.parametrize("model", MODELS, ids=["hard", "soft-linear", "soft-elliptical"])
@pytest.mark.parametrize("solver", installed_socp_solvers())
def test_every_cvxpy_solver_reports_an_unbalanceable_wrench(model, solver):
    sol = gb.solve(_from_below(model), UPWARD, "socp", "cvxpy", solver=solver)
    assert sol.status is gb.Status.UNBALANCEABLE, sol.message
    assert not sol.found and sol.forces is None


@pytest.mark.parametrize(("solver", "options"), [("proxqp", {"max_iter": 1}),
                                                  ("daqp", {"iter_limit": 1})])
def test_a_qp_solver_stopped_early_on_a_balanceable_wrench_is_still_a_failure(solver, options):
    if solver not in qpsolvers.available_solvers:
        pytest.skip(f"{solver} is not installed")
    flask = gb.scenarios.whirling_flask()
    sol = gb.solve(flask.grasp, flask.external_wrench(0.4), "qp", "qpsolvers", solver=solver,
                   solver_options=options)
    assert sol.status is gb.Status.SOLVER_FAILED, sol.message
    assert "linearized cones" not in sol.message


def test_a_cvxpy_solver_stopped_early_on_a_balanceable_wrench_is_still_a_failure():
    if "QOCO" not in installed_socp_solvers():
        pytest.skip("QOCO is not installed")
    flask = gb.scenarios.whirling_flask()
    sol = gb.solve(flask.grasp, flask.external_wrench(0.4), "socp", "cvxpy", solver="QOCO",
                   solver_options={"max_iters": 1})
    assert sol.status is gb.Status.SOLVER_FAILED, sol.message
    assert "Clarabel" not in sol.message


def _interior(models, J, K, seed):
    """Return forces strictly inside each linearized cone (positive sums of all its edges)."""
    rng = np.random.default_rng(seed)
    return np.array([(0.1 + rng.random(len(E))) @ E for E in (m.edges(J, K) for m in models)])


# Found by a hostile tester: HiGHS's presolve called these feasibility LPs infeasible (a
# right-hand side near its tolerance, friction coefficients far apart); the check scales
# the right-hand side and asks again without presolve.
EXTREME = [
    ("three soft fingers, mu = mu_s = 1e8",
     [(1.0, 0.0, 0.0), (-0.5, 0.866, 0.0), (-0.5, -0.866, 0.0)], [(0, 0, 1)] * 3,
     [gb.SoftFinger(1e8, 1e8)] * 3, 6, 2),
    ("a soft finger with mu = 0.0057 and a hard one with mu = 5.4e6",
     [[-0.00540345274502801, -0.0003893046699213165, -0.0034943128205026605],
      [-0.0010493125639994573, -0.0040795137306536096, -0.0004923824214200871]],
     [[-0.0565983175199107, 0.3367321207529968, -0.9398979249403121],
      [-0.7086475749983334, 0.6390952816370307, 0.2989579158314193]],
     [gb.SoftFinger(0.005696661320963431, 140725.48636101247),
      gb.HardFinger(5416872.310363709)], 9, 3),
]


@pytest.mark.parametrize(("name", "positions", "normals", "models", "J", "K"), EXTREME,
                         ids=["mu-1e8", "mu-far-apart"])
def test_a_balanceable_wrench_is_never_called_unbalanceable(name, positions, normals,
                                                            models, J, K):
    grasp = gb.Grasp.from_arrays(positions, normals, models)
    for seed in range(12):
        forces = _interior(models, J, K, seed)
        w = -(grasp.grasp_matrix() @ forces.ravel())
        assert gb.verify_forces(grasp, w, forces).ok
        problem = gb.compile(grasp, "qp", "qpsolvers", solver="highs", J=J, K=K)
        assert not problem.qp.infeasible(w / problem.wrench_scale(w)[0]), (name, seed)


# two hard fingers 2 cm apart and torque-dominated wrenches (a hostile pass's draw)
_PAIR = [
    ((0.013934530487779857, -0.015496304789978847, 0.011235457637393675),
     (-0.6084664633943142, 0.5954089369211523, -0.5246491787459875),
     (-0.3749847079870481, 0.36693763711931693, 0.8513185298354318), 0.7650686540510958),
    ((-0.0002542093307056488, -0.022861645455920687, -0.006150012605224362),
     (-0.07232427754126826, 0.9926701327460778, 0.09682564965967352),
     (0.007035904353632662, -0.09656967682427217, 0.9953013581664512), 0.4132324851602813),
]
_WRENCHES = np.array([
    [-0.3895271360855872, 0.48206395770046312, 5.8334206612523145, 1.9827476087604059,
     -3.9029741430429223, 2.0150553046992212],
    [-49.234388308912997, -103.80735578557639, -186.92282695962299, -5.8452826744074908,
     -13.384903574210764, -89.521938418284691],
    [-2.1743889121753108, -2.6683417259653459, 0.20004211742749584, 0.27853731069973331,
     3.4122703333823226, -0.27925357311939225],
])


def _pair() -> gb.Grasp:
    return gb.Grasp([gb.Contact(p, n, t, model=gb.HardFinger(mu)) for p, n, t, mu in _PAIR])


@pytest.mark.parametrize(("backend", "options"), [
    ("clarabel", {}), ("cvxpy", {}), ("cvxpy", {"solver": "QOCO"}),
])
def test_norm2_calls_unbalanceable_what_sum_normal_does(backend, options):
    grasp = _pair()
    reference = gb.compile(grasp, "socp", "clarabel").solve_many(_WRENCHES)
    assert all(s.status is gb.Status.UNBALANCEABLE for s in reference)
    sols = gb.compile(grasp, "socp", backend, objective="norm2", **options).solve_many(_WRENCHES)
    assert [s.status for s in sols] == [gb.Status.UNBALANCEABLE] * len(sols), \
        [s.message for s in sols]


@pytest.mark.parametrize("objective", ["sum_normal", "max_normal", "norm2"])
@pytest.mark.parametrize("backend", ["clarabel", "cvxpy"])
def test_torques_about_a_point_all_normals_pass_through_are_unbalanceable(backend, objective):
    rng = np.random.default_rng(0)
    normals = rng.normal(size=(6, 3))
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    grasp = gb.Grasp([gb.Contact(p, -p, model=gb.Frictionless()) for p in normals])
    wrenches = rng.normal(size=(12, 6))  # every one has a torque about the centre
    sols = gb.compile(grasp, "socp", backend, objective=objective).solve_many(wrenches)
    assert [s.status for s in sols] == [gb.Status.UNBALANCEABLE] * len(sols), \
        [(s.status, s.total_normal_force) for s in sols]
