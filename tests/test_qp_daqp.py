"""qp/daqp: the norm2 QP on a kept DAQP model, against the other QP backends and Clarabel."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import gripbench as gb
from gripbench.programs.qp.model import linearized_norm2_qp
from gripbench.programs.socp.cone_blocks import map_wrenches
from gripbench.testing import cases

TIGHT_CLARABEL = {"solver": "clarabel", "solver_options": {
    "tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12, "tol_feas": 1e-11}}
"""The reference: Clarabel through qpsolvers at tight tolerances."""


@pytest.fixture(scope="module")
def flask_trajectory():
    flask = gb.scenarios.whirling_flask("elliptical")
    _, wrenches = flask.trajectory(40)
    return flask.grasp, wrenches


def _objectives(solutions) -> np.ndarray:
    return np.array([s.objective if s.found else np.nan for s in solutions])


@pytest.mark.slow
def test_qp_backends_agree_on_the_optimum(flask_trajectory):
    grasp, wrenches = flask_trajectory
    ref = _objectives(gb.compile(grasp, "qp", "qpsolvers", J=16, K=4, **TIGHT_CLARABEL)
                      .solve_many(wrenches))
    daqp = gb.compile(grasp, "qp", "daqp", J=16, K=4)
    single = [daqp.solve(w) for w in wrenches]
    batch = gb.compile(grasp, "qp", "daqp", J=16, K=4).solve_many(wrenches)
    kept_osqp = gb.compile(grasp, "qp", "osqp", J=16, K=4).solve_many(wrenches)
    via_qpsolvers = gb.compile(grasp, "qp", "qpsolvers", J=16, K=4, solver="daqp") \
        .solve_many(wrenches)
    assert np.isfinite(ref).all()
    for sols in (single, batch, kept_osqp, via_qpsolvers):
        assert all(s.found for s in sols), [s.message for s in sols if not s.found][:1]
    np.testing.assert_allclose(_objectives(single), ref, rtol=1e-8)
    np.testing.assert_allclose(_objectives(batch), ref, rtol=1e-8)
    np.testing.assert_allclose(_objectives(via_qpsolvers), ref, rtol=1e-8)
    np.testing.assert_allclose(_objectives(kept_osqp), ref, rtol=1e-6)
    for a, b in zip(single, batch):  # the same hot-started sequence, one path or the other
        np.testing.assert_allclose(a.forces, b.forces, rtol=1e-9, atol=1e-12)


def test_hot_start_takes_few_iterations_after_the_first_wrench(flask_trajectory):
    grasp, wrenches = flask_trajectory
    warm = gb.compile(grasp, "qp", "daqp", J=16, K=4).solve_many(wrenches)
    cold = gb.compile(grasp, "qp", "daqp", J=16, K=4, warm_start=False).solve_many(wrenches)
    warm_its = np.array([s.iterations for s in warm])
    cold_its = np.array([s.iterations for s in cold])
    assert warm_its[0] == cold_its[0]  # the first wrench starts from the empty set
    assert warm_its[1:].mean() < cold_its[1:].mean() / 3
    assert not any(s.extras["cold_retry"] for s in warm)
    np.testing.assert_allclose(_objectives(warm), _objectives(cold), rtol=1e-10)


def test_solver_time_is_daqps_own(flask_trajectory):
    grasp, wrenches = flask_trajectory
    problem = gb.compile(grasp, "qp", "daqp", J=16, K=4)
    for sol in [problem.solve(wrenches[0]), *problem.solve_many(wrenches[:3])]:
        assert sol.solver_time == sol.extras["daqp_time"]
        assert 0 < sol.solver_time <= sol.backend_time


@pytest.mark.parametrize("case", cases(), ids=lambda c: c.name)
def test_every_contact_type_and_unbalanceable_wrenches(case):
    # the reference cases: every contact model, a frictionless grasp, unbalanceable wrenches
    daqp = gb.compile(case.grasp, "qp", "daqp", J=case.J, K=case.K)
    ref = gb.compile(case.grasp, "qp", "qpsolvers", J=case.J, K=case.K, **TIGHT_CLARABEL)
    for sols in (daqp.solve_many(case.wrenches), [daqp.solve(w) for w in case.wrenches]):
        expected = ref.solve_many(case.wrenches)
        for w, sol, want, balanceable in zip(case.wrenches, sols, expected, case.balanceable):
            if not balanceable:
                assert sol.status is gb.Status.UNBALANCEABLE, sol.message
                assert sol.forces is None
                continue
            assert sol.found, sol.message
            assert want.found, want.message
            assert sol.objective == pytest.approx(want.objective, rel=1e-8)
            assert gb.verify_forces(case.grasp, w, sol.forces).ok


def test_frictionless_grasp_alternating_with_unbalanceable_wrenches(square_grasp):
    grasp = square_grasp(gb.Frictionless())
    daqp = gb.compile(grasp, "qp", "daqp", J=4)
    # in-plane forces the four normals balance, and an out-of-plane push they cannot
    good = np.array([[1.0, 0.5, 0, 0, 0, 0], [-0.3, 2.0, 0, 0, 0, 0]])
    bad = np.array([0, 0, 1.0, 0, 0, 0])
    for w in (good[0], bad, good[1], bad, good[0]):
        sol = daqp.solve(w)
        if w is bad:
            assert sol.status is gb.Status.UNBALANCEABLE and sol.forces is None
        else:
            assert sol.found, sol.message
            assert np.all(sol.forces[:, 1:] == 0)


def test_infeasible_is_a_status_and_the_next_wrench_is_solved():
    # two hard fingers side by side, both pushing along +x: a wrench along +x needs them
    # to pull (DAQP's own "infeasible", every row reachable), one along -x is balanced
    grasp = gb.Grasp.from_arrays([(0, 0, 0), (0, 1, 0)], [(1, 0, 0)] * 2, gb.HardFinger(0.5))
    bad, good = [1.0, 0, 0, 0, 0, 0], [-1.0, 0, 0.2, 0, 0, 0]
    ref = gb.compile(grasp, "qp", "qpsolvers", J=8, **TIGHT_CLARABEL).solve(good)
    daqp = gb.compile(grasp, "qp", "daqp", J=8)
    for sols in (daqp.solve_many([bad, good, bad, good]),
                 [daqp.solve(w) for w in (bad, good, bad, good)]):
        for sol in sols[::2]:
            assert sol.status is gb.Status.UNBALANCEABLE, sol.message
            assert sol.backend_status == "infeasible" and sol.forces is None
        for sol in sols[1::2]:
            assert sol.found, sol.message
            assert sol.objective == pytest.approx(ref.objective, rel=1e-8)
    assert sols[2].extras["cold_retry"]  # warm after a solved wrench: tried cold once more


def _active_facets(problem, sol) -> frozenset:
    """Return the facets the optimum lies on (unit rows, forces over their largest entry)."""
    qp = problem.qp
    x = sol.forces.ravel()[qp.free] / qp.unit / np.abs(sol.forces).max()
    return frozenset(np.flatnonzero(qp.A_cone @ x > -1e-9).tolist())


@pytest.mark.parametrize("seed", [7, 21, 42])
def test_a_trajectory_whose_active_set_changes_at_every_wrench(random_fc_grasp, seed):
    # mixed contact types; random wrenches kept only when their optimum's active set (of a
    # cold-started DAQP, whose answer does not depend on the order) differs from the last
    # one's, so the working set carried over is never the optimum's
    grasp = random_fc_grasp(seed, m=4)
    rng = np.random.default_rng(seed + 4)
    cold = gb.compile(grasp, "qp", "daqp", J=8, K=2, warm_start=False)
    wrenches, sets = [], []
    for w in rng.normal(size=(200, 6)):
        sol = cold.solve(w)
        assert sol.found, sol.message
        active = _active_facets(cold, sol)
        if not sets or active != sets[-1]:
            wrenches.append(w)
            sets.append(active)
        if len(wrenches) == 30:
            break
    assert len(wrenches) == 30
    daqp = gb.compile(grasp, "qp", "daqp", J=8, K=2)
    sols = [daqp.solve(w) for w in wrenches]
    assert all(s.found for s in sols), [s.message for s in sols if not s.found][:1]
    assert [_active_facets(daqp, s) for s in sols] == sets
    assert all(a != b for a, b in itertools.pairwise(sets))
    ref = gb.compile(grasp, "qp", "qpsolvers", J=8, K=2, **TIGHT_CLARABEL).solve_many(
        np.array(wrenches))
    np.testing.assert_allclose(_objectives(sols), _objectives(ref), rtol=1e-8)


def test_iteration_limit_is_a_failure_not_a_crash(flask_trajectory):
    grasp, wrenches = flask_trajectory
    sol = gb.compile(grasp, "qp", "daqp", J=16, K=4, settings={"iter_limit": 2},
                     fallback=False).solve(wrenches[0])
    assert sol.status is gb.Status.SOLVER_FAILED
    assert sol.backend_status == "iteration limit"
    assert sol.forces is None
    # by default the wrench DAQP did not finish goes to qpsolvers' Clarabel
    kept = gb.compile(grasp, "qp", "daqp", J=16, K=4, settings={"iter_limit": 2})
    sol = kept.solve(wrenches[0])
    assert sol.found and sol.extras["fallback"] and sol.solver == "daqp+clarabel"
    assert "iteration limit" in sol.message
    ref = gb.compile(grasp, "qp", "qpsolvers", J=16, K=4).solve(wrenches[0])
    assert sol.objective == pytest.approx(ref.objective, rel=1e-6)


def test_bad_settings_are_input_errors(flask_trajectory):
    grasp, _ = flask_trajectory
    with pytest.raises(gb.InputError, match="no setting"):
        gb.compile(grasp, "qp", "daqp", settings={"max_iter": 10})
    with pytest.raises(gb.InputError, match="primal_tol"):
        gb.compile(grasp, "qp", "daqp", settings={"primal_tol": "tight"})
    with pytest.raises(gb.InputError, match="rejected"):
        gb.compile(grasp, "qp", "daqp", settings={"zero_tol": "tight"})
    for value in (-5, 1.5, 0, True):
        with pytest.raises(gb.InputError, match="iter_limit"):
            gb.compile(grasp, "qp", "daqp", settings={"iter_limit": value})
    with pytest.raises(gb.InputError, match="warm_start"):
        gb.compile(grasp, "qp", "daqp", warm_start="yes")
    with pytest.raises(gb.InputError, match="fallback"):
        gb.compile(grasp, "qp", "daqp", fallback="clarabel")


def test_single_wrench_torques_about_the_centroid_are_the_batch_ones(random_mixed_grasp):
    # the single path moves the torques with the compiled kernel, the batch with numpy:
    # both error-free, so equal to the last bit, also far from the frame's origin
    rng = np.random.default_rng(3)
    grasp = random_mixed_grasp(rng, 5).moved(np.eye(3), np.array([1e6, -3e5, 2e4]))
    problem = gb.compile(grasp, "qp", "daqp", J=6, K=2)
    wrenches = rng.normal(size=(20, 6)) * np.r_[1, 1, 1, 1e6, 1e6, 1e6]
    expected = map_wrenches(linearized_norm2_qp(grasp, 6, 2).shift, wrenches)
    got = np.array([problem._centered_one(w) for w in wrenches])
    np.testing.assert_array_equal(got, expected)


def test_a_qpsolvers_solver_without_its_backend_names_the_backend(flask_trajectory):
    grasp, _ = flask_trajectory
    with pytest.raises(gb.InputError, match=r"'solver' for qp/daqp.*backend 'qpsolvers' takes"):
        gb.compile(grasp, "qp", solver="osqp")
    with pytest.raises(gb.InputError) as info:
        gb.compile(grasp, "qp", bogus=1)
    assert "takes" not in str(info.value)  # no backend takes it: no hint
