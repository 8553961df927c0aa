"""The repair of a failed OSQP polish: the norm2 QP solved exactly on an active-set guess."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import gripbench as gb
import gripbench.programs.qp.repair as qp_repair
from _qp_draws import hostile_pair
from gripbench.errors import InputError
from gripbench.programs.objectives import objective_value
from gripbench.programs.qp.osqp_backend import accuracy_settings
from gripbench.programs.qp.repair import ActiveSetRepair


@pytest.fixture(scope="module")
def flask_qp():
    flask = gb.scenarios.whirling_flask("elliptical")
    _, wrenches = flask.trajectory(n_points=24)
    reference = gb.compile(flask.grasp, "qp", "qpsolvers", J=8, K=2, solver="clarabel")
    kept = gb.compile(flask.grasp, "qp", "osqp", J=8, K=2)
    return flask, wrenches, reference, kept


def _optimum(kept, w):
    """Return the tight OSQP optimum x of ``w`` over its force unit, and that wrench."""
    w, _ = kept._unit_free(w)  # the wrench the backend solves
    kept.solve(w)  # tight tolerances: the polished exact solution
    return np.array(kept._osqp.solve(raise_error=False).x), w


def _repairer(qp):
    """Return the repair built on the arrays of the LinearizedQP ``qp``."""
    return ActiveSetRepair(qp.P, qp.A_eq, qp.A_cone)


def _check_kkt(qp, w, x, y):
    """Assert that ``(x, y)`` satisfy the QP's optimality conditions in OSQP's convention."""
    r = qp.n_equilibrium
    scale = max(1.0, np.abs(x).max())
    assert np.abs(qp.A_eq @ x - qp.equilibrium_rhs(w)).max() < 1e-9 * scale
    assert (qp.A_cone @ x).max() < 1e-9 * scale
    assert (y[r:] >= 0).all()
    assert np.abs(y[r:] * (qp.A_cone @ x)).max() < 1e-9 * scale * max(1.0, np.abs(y).max())
    gradient = qp.P @ x + qp.A_eq.T @ y[:r] + qp.A_cone.T @ y[r:]
    assert np.abs(gradient).max() < 1e-7 * max(1.0, np.abs(qp.P @ x).max())


def test_from_every_facet_the_repair_is_the_exact_optimum(flask_qp):
    # x = 0 leaves every facet's slack at 0: all facets are in the working set, so the
    # least-distance problem is the whole QP; Clarabel solves the same QP independently.
    _, wrenches, reference, kept = flask_qp
    repair = _repairer(kept.qp)
    for w in wrenches[::6]:
        x, y = repair.solve(kept.qp.equilibrium_rhs(w), np.zeros(kept.qp.n), None)
        forces = kept.qp.forces(x)
        ref = reference.solve(w)
        assert np.abs(forces - ref.forces).max() < 1e-6 * np.abs(ref.forces).max()
        _check_kkt(kept.qp, w, x, y)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), spread=st.floats(1e-3, 10.0))
def test_a_wrong_guess_gives_the_optimum_or_nothing(flask_qp, seed, spread):
    # Whatever iterate and multipliers seed the working set, the repair returns the QP's
    # optimum (a restricted problem whose solution meets every facet) or None.
    _, wrenches, _, kept = flask_qp
    rng = np.random.default_rng(seed)
    best, w = _optimum(kept, wrenches[seed % len(wrenches)])
    x = best + spread * rng.standard_normal(best.shape)
    duals = np.abs(rng.standard_normal(kept.qp.n_cone)) * (rng.random(kept.qp.n_cone) < 0.1)
    out = _repairer(kept.qp).solve(kept.qp.equilibrium_rhs(w), x, duals)
    if out is not None:
        assert np.abs(out[0] - best).max() < 1e-6 * np.abs(best).max()
        _check_kkt(kept.qp, w, *out)


@pytest.mark.slow
@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), m=st.integers(3, 6),
       model=st.sampled_from(["linear", "elliptical", "hard", "mixed"]))
def test_on_random_grasps_the_repair_matches_clarabel(seed, m, model):
    # Every contact type, frictionless ones among the mixed: from x = 0 (every facet in the
    # working set) the repair is the optimum Clarabel finds for the same QP, or None; and
    # None where Clarabel finds the QP infeasible.
    rng = np.random.default_rng(seed)
    grasp = gb.scenarios.random_grasp(m, rng, model=model)
    w = rng.standard_normal(6)
    kept = gb.compile(grasp, "qp", "osqp", J=6, K=2)
    ref = gb.compile(grasp, "qp", "qpsolvers", J=6, K=2, solver="clarabel").solve(w)
    wn, unit = kept._unit_free(w)
    out = _repairer(kept.qp).solve(kept.qp.equilibrium_rhs(wn), np.zeros(kept.qp.n), None)
    if ref.status is gb.Status.UNBALANCEABLE:
        assert out is None
    if ref.found and out is not None:
        _check_kkt(kept.qp, wn, *out)
        value = objective_value(kept.qp.forces(out[0]) * unit, "norm2")
        assert value == pytest.approx(ref.objective, rel=1e-6)


def test_a_force_the_equality_fixes_is_no_constraint_of_the_repair():
    # Four frictionless contacts, two opposed along x (a hostile review's case): the facet
    # rows of two contacts lie in the equality's span up to round-off, and read as
    # constraints they made the repair return forces 234 times the optimum's norm2.
    n2 = np.array([-0.16972644637305145, 0.25044803771767266, 0.9531362514378219])
    n3 = np.array([-0.7134698277222231, -0.6533864554112861, 0.25307497864288503])
    contacts = [gb.Contact([0.05, 0, 0], [-1, 0, 0], model=gb.Frictionless()),
                gb.Contact([-0.05, 0, 0], [1, 0, 0], model=gb.Frictionless()),
                gb.Contact(-0.05 * n2, n2, model=gb.Frictionless()),
                gb.Contact(-0.05 * n3, n3, model=gb.Frictionless())]
    grasp = gb.Grasp(contacts)
    w = np.array([0.22622176852523201, 0.0, 0.0, 0.0, 0.0, 0.0])
    ref = gb.compile(grasp, "qp", "qpsolvers", solver="clarabel").solve(w)
    kept = gb.compile(grasp, "qp", "osqp", settings=accuracy_settings())
    wn, _ = kept._unit_free(w)
    x, y = _repairer(kept.qp).solve(kept.qp.equilibrium_rhs(wn), np.zeros(kept.qp.n), None)
    _check_kkt(kept.qp, wn, x, y)
    for backend, options in (("osqp", {"settings": accuracy_settings()}),
                             ("qpsolvers", {"solver": "osqp",
                                            "solver_options": accuracy_settings()})):
        sol = gb.compile(grasp, "qp", backend, **options).solve(w)
        assert sol.found
        assert sol.objective == pytest.approx(ref.objective, rel=1e-6)


def test_a_wrench_no_forces_balance_is_not_repaired():
    # One soft finger pushing up (+z) cannot hold an object pushed up: HiGHS finds the QP
    # infeasible, the repair gives up instead of returning forces, and the backend at
    # OSQP's accuracy reports the wrench unbalanceable.
    grasp = gb.Grasp([gb.Contact([0, 0, 0], [0, 0, 1],
                                  model=gb.SoftFinger(0.5, 0.1, "elliptical"))])
    kept = gb.compile(grasp, "qp", "osqp", J=8, K=2, settings=accuracy_settings())
    w = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    assert kept.qp.infeasible(w)
    assert _repairer(kept.qp).solve(kept.qp.equilibrium_rhs(w), np.zeros(kept.qp.n), None) is None
    assert kept.solve(w).status is gb.Status.UNBALANCEABLE


def test_a_working_set_too_large_is_not_repaired(flask_qp, monkeypatch):
    _, wrenches, _, kept = flask_qp
    monkeypatch.setattr(qp_repair, "MAX_ENTRIES", kept.qp.n * 5)
    w, _ = kept._unit_free(wrenches[0])
    assert _repairer(kept.qp).solve(kept.qp.equilibrium_rhs(w), np.zeros(kept.qp.n), None) is None


@pytest.mark.parametrize("backend", ["osqp", "qpsolvers"])
def test_when_nnls_fails_the_wrench_is_solved_again(backend, monkeypatch):
    # NNLS raises at its iteration limit: the repair gives up, the wrench is solved again
    # at tighter tolerances, and still found.
    def failing(*args, **kwargs):
        raise RuntimeError("Maximum number of iterations reached.")

    monkeypatch.setattr(qp_repair, "nnls", failing)
    flask = gb.scenarios.whirling_flask("elliptical")
    _, wrenches = flask.trajectory(n_points=60)
    options = {"settings": accuracy_settings()} if backend == "osqp" else {
        "solver": "osqp", "solver_options": accuracy_settings()}
    sols = gb.compile(flask.grasp, "qp", backend, J=16, K=4, **options).solve_many(wrenches)
    assert all(s.found for s in sols)
    assert not any(s.extras["repaired"] for s in sols)
    assert any(s.extras["resolves"] for s in sols)


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["osqp", "qpsolvers"])
def test_at_osqp_accuracy_failed_polishes_are_repaired_to_the_optimum(backend):
    # Along the flask at eps 1e-3 OSQP's polish fails on some wrenches (a degenerate vertex):
    # those are repaired, not solved again, and every answer equals Clarabel's up to
    # round-off where repaired, within OSQP's accuracy where polished.
    flask = gb.scenarios.whirling_flask("elliptical")
    _, wrenches = flask.trajectory(n_points=60)
    options = {"settings": accuracy_settings()} if backend == "osqp" else {
        "solver": "osqp", "solver_options": accuracy_settings()}
    sols = gb.compile(flask.grasp, "qp", backend, J=16, K=4, **options).solve_many(wrenches)
    ref = gb.compile(flask.grasp, "qp", "qpsolvers", J=16, K=4,
                     solver="clarabel").solve_many(wrenches)
    repaired = [s.extras["repaired"] for s in sols]
    assert any(repaired), repaired
    for a, b in zip(ref, sols):
        assert a.found and b.found, b.message
        rel = 1e-7 if b.extras["repaired"] else 1e-3
        assert b.objective == pytest.approx(a.objective, rel=rel)
        assert not b.extras["resolves"]


@pytest.mark.parametrize("backend", ["osqp", "qpsolvers"])
def test_repair_must_be_a_bool(backend):
    flask = gb.scenarios.whirling_flask("elliptical")
    options = {} if backend == "osqp" else {"solver": "osqp"}
    with pytest.raises(InputError, match="repair must be True or False"):
        gb.compile(flask.grasp, "qp", backend, repair="yes", **options)


@pytest.mark.parametrize("model", ["linear", "elliptical"])
def test_a_tiny_spin_coefficient_is_repaired_exactly(model):
    # mu_s = 1e-4 makes the spin column of A_cone / d 1e4 times the others: a facet's excess
    # is measured in force units (rows of unit norm), not in the scaled variables, where
    # round-off looked like a violation and every repair gave up (a hostile tester's case).
    flask = gb.scenarios.whirling_flask(model, mu=0.2, mu_s=1e-4)
    _, wrenches = flask.trajectory(n_points=12)
    loose = {**accuracy_settings(), "eps_abs": 0.1, "eps_rel": 0.1}
    sols = gb.compile(flask.grasp, "qp", "osqp", J=16, K=4, settings=loose).solve_many(wrenches)
    ref = gb.compile(flask.grasp, "qp", "qpsolvers", J=16, K=4,
                     solver="clarabel").solve_many(wrenches)
    assert sum(s.extras["repaired"] for s in sols) >= len(sols) // 2
    for a, b in zip(ref, sols):
        assert b.found and not b.extras["resolves"]
        assert b.objective == pytest.approx(a.objective, rel=1e-8)


def test_an_nnls_answer_short_of_its_optimum_is_not_taken(flask_qp, monkeypatch):
    # scipy's nnls can stop short of the optimum without saying so (a hostile tester's
    # case, 16 contacts): the least-distance answer must carry a duality gap at round-off,
    # else bounded least squares tries again; a short answer is never returned.
    _, wrenches, _, kept = flask_qp
    best, w = _optimum(kept, wrenches[3])
    real = qp_repair.nnls

    def short(E, f):
        x, _ = real(E, f)
        return 0.5 * x, 0.0  # feasible for NNLS (>= 0), but not its optimum

    monkeypatch.setattr(qp_repair, "nnls", short)
    calls = []
    bounded = qp_repair.lsq_linear

    def counted(*args, **kwargs):
        calls.append(1)
        return bounded(*args, **kwargs)

    monkeypatch.setattr(qp_repair, "lsq_linear", counted)
    out = _repairer(kept.qp).solve(kept.qp.equilibrium_rhs(w), best, None)
    assert calls  # the short answer was refused
    assert out is not None and np.abs(out[0] - best).max() < 1e-6 * np.abs(best).max()


def test_an_infeasible_that_highs_does_not_confirm_is_a_solver_failure():
    # Two elliptical soft fingers of mu 7 to 10 (a hostile tester's draw): OSQP calls every
    # wrench primal infeasible, HiGHS finds the linearized cones' constraints feasible and
    # Clarabel solves some: not 'unbalanceable', a solver failure that says why.
    grasp, wrenches, J, K, m, model = hostile_pair()
    assert (m, model, J, K) == (2, "elliptical", 4, 8)
    kept = gb.compile(grasp, "qp", "osqp", J=J, K=K)
    sols = kept.solve_many(wrenches[:5])
    ref = gb.compile(grasp, "qp", "qpsolvers", J=J, K=K, solver="clarabel").solve_many(
        wrenches[:5])
    assert any(r.found for r in ref)
    assert any(s.backend_status == "primal infeasible" for s in sols)
    for w, s in zip(wrenches[:5], sols):
        assert s.status is not gb.Status.UNBALANCEABLE
        if s.backend_status == "primal infeasible":
            assert not kept.qp.infeasible(kept._unit_free(w)[0])
            assert s.status is gb.Status.SOLVER_FAILED and "HiGHS does not confirm" in s.message


@pytest.mark.parametrize("backend", ["osqp", "qpsolvers"])
def test_a_run_stopped_at_its_iteration_limit_is_repaired(backend):
    # OSQP stopped at max_iter names the active set well enough from its last iterate: at
    # a loose tolerance that iterate is repaired to the exact optimum, not a failure; without
    # the repair those wrenches fail.
    flask = gb.scenarios.whirling_flask("elliptical")
    _, wrenches = flask.trajectory(n_points=10)
    short = {**accuracy_settings(), "max_iter": 60}
    ref = gb.compile(flask.grasp, "qp", "qpsolvers", J=16, K=4,
                     solver="clarabel").solve_many(wrenches)
    runs = {}
    for repair in (True, False):
        options = {"settings": short} if backend == "osqp" else {"solver": "osqp",
                                                                 "solver_options": short}
        runs[repair] = gb.compile(flask.grasp, "qp", backend, J=16, K=4, repair=repair,
                                  **options).solve_many(wrenches)
    stopped = [s.backend_status == "maximum iterations reached" for s in runs[False]]
    assert any(stopped)
    assert not any(s.found for s, cut in zip(runs[False], stopped) if cut)
    rescued = [s for s, cut in zip(runs[True], stopped) if cut and s.extras["repaired"]]
    assert rescued
    for s, r in zip(runs[True], ref):
        if s.extras["repaired"]:
            assert s.found and s.status is gb.Status.OPTIMAL
            assert s.objective == pytest.approx(r.objective, rel=1e-7)
