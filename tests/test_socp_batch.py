"""The vectorized interior-point SOCP backend (socp/batch) against Clarabel and closed forms."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import gripbench as gb
from gripbench.programs.socp.cone_blocks import build_socp_model
from gripbench.programs.socp_batch.batch_ipm import (
    IPM_FAILED,
    IPM_OPTIMAL,
    IPM_UNBALANCEABLE,
    conic_data,
    solve_conic_batch,
)
from gripbench.scenarios import whirling_flask

KINDS = ("frictionless", "hard", "linear", "elliptical")

TIGHT = {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10}
"""Clarabel settings for a reference tighter than the 1e-7 the comparison asks."""


def clarabel_reference(grasp: gb.Grasp, wrenches: np.ndarray) -> list[gb.Solution]:
    """Clarabel at tight tolerances; at its default ones where the tight run stops short."""
    tight = gb.compile(grasp, "socp", "clarabel", settings=TIGHT).solve_many(wrenches)
    default = gb.compile(grasp, "socp", "clarabel")
    return [s if s.status is not gb.Status.INACCURATE else default.solve(w)
            for s, w in zip(tight, wrenches)]


def assert_agree(batch: list[gb.Solution], ref: list[gb.Solution], rel: float = 1e-7) -> None:
    """Assert the same verdicts and optima.

    A wrench Clarabel left undecided at both its tolerances (INACCURATE) is not compared,
    and such wrenches must stay rare.
    """
    decided = [i for i, s in enumerate(ref) if s.status is not gb.Status.INACCURATE]
    assert len(decided) >= 0.75 * len(ref)
    batch, ref = [batch[i] for i in decided], [ref[i] for i in decided]
    assert [s.status for s in batch] == [s.status for s in ref]
    for got, want in zip(batch, ref):
        if want.found:
            assert got.total_normal_force == pytest.approx(want.total_normal_force, rel=rel,
                                                           abs=1e-12)


@pytest.mark.parametrize("model", ["linear", "elliptical"])
def test_flask_matches_clarabel(model):
    flask = whirling_flask(model)
    _, wrenches = flask.trajectory(120)
    sols = gb.compile(flask.grasp, "socp", "batch").solve_many(wrenches)
    assert all(s.found for s in sols)
    assert_agree(sols, clarabel_reference(flask.grasp, wrenches))
    native = [s for s in sols if not s.extras["fallback"]]
    assert native, "every wrench fell back"
    for s in native:  # the certificate of each answer
        assert max(s.extras["primal_residual"], s.extras["dual_residual"],
                   s.extras["gap"]) <= 1e-9
        assert s.extras["batch_size"] == len(wrenches)
    fell = sum(s.extras["fallback"] for s in sols)
    assert all(s.extras["fallbacks"] == fell for s in sols)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000), m=st.integers(2, 7),
       kinds=st.sampled_from([KINDS, ("frictionless", "hard"), ("linear",), ("elliptical",),
                              ("hard", "linear", "elliptical")]))
def test_random_grasps_of_every_contact_type_match_clarabel(random_mixed_grasp, random_wrenches,
                                                           seed, m, kinds):
    # seeded random grasps, force closure or not: optimal and unbalanceable wrenches alike
    grasp = random_mixed_grasp(np.random.default_rng(seed), m, kinds)
    wrenches = random_wrenches(seed + 1, 12, torque_scale=50.0)
    assert_agree(gb.compile(grasp, "socp", "batch").solve_many(wrenches),
                 clarabel_reference(grasp, wrenches))


def test_twist_about_the_axis_of_two_hard_fingers_is_unbalanceable(antipodal):
    # hard fingers transmit no moment about their common normal: a Farkas certificate
    problem = gb.compile(antipodal(gb.HardFinger(0.5)), "socp", "batch")
    wrenches = np.array([[0, 0, 0, 1.0, 0, 0], [0, 0.3, 0.2, 2.0, 0, 0], [0, 1.0, 0, 0, 0, 0]])
    sols = problem.solve_many(wrenches)
    assert [s.status for s in sols] == [gb.Status.UNBALANCEABLE] * 2 + [gb.Status.OPTIMAL]
    assert sols[2].total_normal_force == pytest.approx(2.0, rel=1e-8)  # F / mu
    assert not sols[0].extras["fallback"] and not sols[1].extras["fallback"]
    assert sols[0].extras["gap"] <= 1e-9  # the certificate's relative residual
    assert problem.solve(wrenches[0]).status is gb.Status.UNBALANCEABLE


def test_wrench_outside_the_span_of_frictionless_contacts_is_unbalanceable(antipodal):
    # two frictionless antipodal contacts span one wrench direction only (rank-deficient)
    problem = gb.compile(antipodal(gb.Frictionless()), "socp", "batch")
    assert problem.data.rank == 1
    sols = problem.solve_many(np.array([[0, 1.0, 0, 0, 0, 0], [1.0, 0, 0, 0, 0, 0]]))
    assert [s.status for s in sols] == [gb.Status.UNBALANCEABLE, gb.Status.OPTIMAL]
    assert sols[1].total_normal_force == pytest.approx(1.0, rel=1e-9)  # the far finger pushes
    assert not any(s.extras["fallback"] for s in sols)


def test_magnitudes_from_1e_minus_12_to_1e12_in_one_batch(flask_grasp, random_wrenches):
    grasp = flask_grasp("elliptical")
    base = random_wrenches(7, 5, torque_scale=20.0)
    scales = 10.0 ** np.arange(-12, 13, 4)
    wrenches = np.concatenate([s * base for s in scales])
    sols = gb.compile(grasp, "socp", "batch").solve_many(wrenches)
    assert all(s.found and not s.extras["fallback"] for s in sols)
    ref = clarabel_reference(grasp, base)
    for k, scale in enumerate(scales):
        for i, want in enumerate(ref):
            got = sols[k * len(base) + i]
            assert got.total_normal_force == pytest.approx(scale * want.total_normal_force,
                                                           rel=1e-7)
            # forces agree to ~sqrt(gap) where the optimum is flat (both solvers stop at a
            # relative gap; the optima agree to 1e-7 above)
            np.testing.assert_allclose(got.forces / scale, want.forces, atol=1e-4 * np.abs(
                want.forces).max())


def test_one_wrench_solve_and_solve_many_agree(flask_grasp, random_wrenches):
    grasp = flask_grasp("linear")
    w = random_wrenches(3, 1, torque_scale=20.0)
    problem = gb.compile(grasp, "socp", "batch")
    many = problem.solve_many(w)
    one = problem.solve(w[0])
    assert len(many) == 1 and many[0].found and one.found
    assert one.total_normal_force == pytest.approx(many[0].total_normal_force, rel=1e-12)
    assert one.extras["batch_size"] == 1
    assert_agree(many, clarabel_reference(grasp, w))


def test_zero_wrench_needs_no_force(flask_grasp):
    sol = gb.compile(flask_grasp("linear"), "socp", "batch").solve(np.zeros(6))
    assert sol.found and sol.total_normal_force == 0.0
    np.testing.assert_array_equal(sol.forces, 0.0)


def test_one_iteration_forces_every_wrench_onto_the_clarabel_fallback(flask_grasp,
                                                                     random_wrenches):
    grasp = flask_grasp("elliptical")
    wrenches = random_wrenches(11, 6, torque_scale=20.0)
    problem = gb.compile(grasp, "socp", "batch", max_iter=1)
    sols = problem.solve_many(wrenches)
    assert all(s.found and s.extras["fallback"] for s in sols)
    assert all(s.extras["fallbacks"] == len(wrenches) for s in sols)
    assert problem.fallbacks == len(wrenches)
    assert all(s.solver == "compiled-ipm+clarabel" for s in sols)
    assert_agree(sols, clarabel_reference(grasp, wrenches), rel=1e-6)


@pytest.mark.parametrize("bad", [{"max_iter": 0}, {"max_iter": 2.5}, {"max_iter": 10**20},
                                 {"tol": -1.0},
                                 {"tol": float("nan")}, {"engine": "fortran"}])
def test_bad_options_are_input_errors(flask_grasp, bad):
    with pytest.raises(gb.InputError):
        gb.compile(flask_grasp(), "socp", "batch", **bad)


def test_core_certificate_and_equilibrium_on_its_own(random_mixed_grasp, random_wrenches):
    # the solver core without the backend: residuals, equilibrium and cone membership
    grasp = random_mixed_grasp(np.random.default_rng(5), 6, KINDS)
    data = conic_data(build_socp_model(grasp))
    wrenches = random_wrenches(6, 40, torque_scale=50.0)
    res = solve_conic_batch(data, wrenches)
    assert set(res.code.tolist()) <= {IPM_OPTIMAL, IPM_UNBALANCEABLE, IPM_FAILED}
    opt = res.code == IPM_OPTIMAL
    assert opt.any()
    G = grasp.grasp_matrix()
    for w, f in zip(wrenches[opt], res.forces[opt]):
        np.testing.assert_allclose(G @ f.ravel(), -w, atol=1e-7 * (1 + np.abs(w).max()))
        for model, force in zip(grasp.models, f):
            assert model.cone_violation(force) <= 1e-7 * f[:, 0].sum()
    np.testing.assert_allclose(res.objective[opt], res.forces[opt, :, 0].sum(axis=1),
                               rtol=1e-9)
    assert np.all(res.primal_residual[opt] <= 1e-9)
    assert np.all(np.isnan(res.forces[~opt]))


def test_iterations_cap_leaves_wrenches_not_converged_in_the_core(flask_grasp, random_wrenches):
    data = conic_data(build_socp_model(flask_grasp("linear")))
    res = solve_conic_batch(data, random_wrenches(2, 4, torque_scale=20.0), max_iter=2)
    assert np.all(res.code == IPM_FAILED)
    assert np.all(res.iterations == 2)


def test_batched_spd_inverse_against_numpy_and_non_definite_matrices_give_nan():
    from gripbench.programs.socp_batch.cone_algebra import inverse_spd, spd_solve

    rng = np.random.default_rng(5)
    B = rng.normal(size=(40, 6, 9)) * np.logspace(-4, 4, 40)[:, None, None]
    M = B @ B.transpose(0, 2, 1)  # SPD, condition numbers up to ~1e3 each, scales 1e-8..1e8
    M[-1] = -np.eye(6)  # not positive definite
    got = inverse_spd(np.ascontiguousarray(M.transpose(1, 2, 0))).transpose(2, 0, 1)
    want = np.linalg.inv(M[:-1])
    np.testing.assert_allclose(got[:-1], want, rtol=1e-8, atol=1e-12 * np.abs(want).max())
    assert np.isnan(got[-1]).all()
    rhs = rng.normal(size=(6, 40))
    x = spd_solve(np.ascontiguousarray(got.transpose(1, 2, 0)), rhs)
    np.testing.assert_allclose(np.einsum("nij,jn->in", M[:-1], x[:, :-1]), rhs[:, :-1],
                               rtol=1e-7, atol=1e-9)


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), m=st.integers(2, 12))
@example(seed=27089, m=5)
def test_compiled_and_numpy_engines_run_the_same_method(random_mixed_grasp, random_wrenches,
                                                         seed, m):
    # every contact type, wrenches from 1e-6 to 1e6 in one batch: the compiled loop and
    # the numpy array version take the same steps up to rounding
    rng = np.random.default_rng(seed)
    grasp = random_mixed_grasp(rng, m, KINDS)
    data = conic_data(build_socp_model(grasp))
    wrenches = random_wrenches(seed % 1000, 30, torque_scale=10.0)
    wrenches *= np.logspace(-6, 6, len(wrenches))[:, None]
    got = solve_conic_batch(data, wrenches, engine="compiled")
    want = solve_conic_batch(data, wrenches, engine="numpy")
    both = (got.code == IPM_OPTIMAL) & (want.code == IPM_OPTIMAL)
    # a wrench may stop one step apart, or break down in one of them (rounding: the numpy
    # engine lost 4 of 30 wrenches of four frictionless contacts and one soft finger,
    # seed 27089, that the compiled one solved); the backend sends a broken-down wrench to
    # Clarabel. Where both finish they agree.
    finished = (got.code != IPM_FAILED) & (want.code != IPM_FAILED)
    assert np.all(got.code[finished] == want.code[finished])
    assert np.mean(got.code == IPM_FAILED) <= 0.2 and np.mean(want.code == IPM_FAILED) <= 0.2
    assert np.all((got.code == IPM_UNBALANCEABLE) == (want.code == IPM_UNBALANCEABLE))
    np.testing.assert_allclose(got.objective[both], want.objective[both], rtol=1e-7)
    # the same steps: iteration counts equal but where rounding near a degenerate optimum
    # lets the two drift apart (one such wrench allowed however few are comparable)
    same = got.iterations[both] == want.iterations[both]
    assert np.sum(~same) <= max(1, 0.2 * same.size)
    opt = got.code == IPM_OPTIMAL
    assert np.all(np.maximum(got.primal_residual[opt], got.gap[opt]) <= 1e-9)
    G = grasp.grasp_matrix()
    for w, f in zip(wrenches[opt], got.forces[opt]):
        np.testing.assert_allclose(G @ f.ravel(), -w, atol=1e-7 * np.abs(w).max())


def test_numpy_engine_backend_matches_the_compiled_one(flask_grasp, random_wrenches):
    grasp = flask_grasp("linear")
    wrenches = random_wrenches(3, 25, torque_scale=20.0)
    fast = gb.compile(grasp, "socp", "batch").solve_many(wrenches)
    ref = gb.compile(grasp, "socp", "batch", engine="numpy").solve_many(wrenches)
    assert {s.solver for s in ref} <= {"numpy-ipm", "numpy-ipm+clarabel"}
    assert_agree(fast, ref, rel=1e-7)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000), m=st.integers(2, 7),
       kinds=st.sampled_from([KINDS, ("frictionless", "hard"), ("linear",), ("elliptical",),
                              ("hard", "linear", "elliptical")]))
@example(seed=3, m=2, kinds=("frictionless", "hard"))  # rank 2: every wrench off its span
def test_single_solve_matches_clarabel_on_random_grasps(random_mixed_grasp, random_wrenches,
                                                        seed, m, kinds):
    # the lane-free path of `solve`, one wrench per call: optimal and unbalanceable alike
    grasp = random_mixed_grasp(np.random.default_rng(seed), m, kinds)
    wrenches = random_wrenches(seed + 1, 10, torque_scale=50.0)
    problem = gb.compile(grasp, "socp", "batch")
    sols = [problem.solve(w) for w in wrenches]
    assert_agree(sols, clarabel_reference(grasp, wrenches))
    for s in sols:
        assert s.extras["batch_size"] == 1
        if s.found and not s.extras["fallback"]:  # its own certificate
            assert max(s.extras["primal_residual"], s.extras["dual_residual"],
                       s.extras["gap"]) <= 1e-9
        if s.status is gb.Status.UNBALANCEABLE and not s.extras["fallback"]:
            assert s.extras["confirmed_by"] == "clarabel" and s.extras["gap"] <= 1e-9


def test_single_solve_of_unbalanceable_wrenches_carries_the_farkas_certificate(
        tilted_tripod, antipodal):
    # hard fingers whose normals tilt up by more than their friction angle push the object
    # up only: lifting it is unbalanceable (a Farkas certificate after iterating, confirmed
    # by Clarabel); frictionless antipodal contacts: a wrench outside their span (no
    # iterations at all)
    tripod = gb.compile(tilted_tripod(gb.HardFinger(0.3), 0.5), "socp", "batch")
    lift = tripod.solve(np.array([0, 0, 1.0, 0, 0, 0]))
    assert lift.status is gb.Status.UNBALANCEABLE and not lift.found
    assert not lift.extras["fallback"] and lift.extras["confirmed_by"] == "clarabel"
    assert lift.extras["gap"] <= 1e-9 and lift.iterations > 0
    assert tripod.solve_many(np.array([[0, 0, 1.0, 0, 0, 0]]))[0].status \
        is gb.Status.UNBALANCEABLE
    hold = tripod.solve(np.array([0, 0, -1.0, 0, 0, 0]))
    assert hold.found and not hold.extras["fallback"]
    span = gb.compile(antipodal(gb.Frictionless()), "socp", "batch")
    off = span.solve(np.array([0, 1.0, 0, 0, 0, 0]))
    assert off.status is gb.Status.UNBALANCEABLE and off.iterations == 0
    assert span.solve(np.array([1.0, 0, 0, 0, 0, 0])).total_normal_force == pytest.approx(1.0)


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), m=st.integers(2, 12))
def test_single_kernel_and_lane_kernel_run_the_same_method(random_mixed_grasp,
                                                           random_wrenches, seed, m):
    # every contact type, magnitudes 1e-6 to 1e6: the lane-free kernel of `solve` and the
    # lanes of `solve_many` take the same steps up to rounding
    from gripbench.programs.socp_batch.batch_ipm import solve_conic_one

    grasp = random_mixed_grasp(np.random.default_rng(seed), m, KINDS)
    data = conic_data(build_socp_model(grasp), grasp)
    wrenches = random_wrenches(seed % 1000, 20, torque_scale=10.0)
    wrenches *= np.logspace(-6, 6, len(wrenches))[:, None]
    lanes = solve_conic_batch(data, wrenches)
    ones = [solve_conic_one(data, w) for w in wrenches]
    code = np.array([r.code[0] for r in ones])
    finished = (code != IPM_FAILED) & (lanes.code != IPM_FAILED)
    assert np.all(code[finished] == lanes.code[finished])
    assert np.mean(code == IPM_FAILED) <= 0.2
    both = (code == IPM_OPTIMAL) & (lanes.code == IPM_OPTIMAL)
    objective = np.array([r.objective[0] for r in ones])
    np.testing.assert_allclose(objective[both], lanes.objective[both], rtol=1e-7)
    steps = np.array([r.iterations[0] for r in ones])
    assert np.sum(steps[both] != lanes.iterations[both]) <= max(1, 0.2 * both.sum())
    G = grasp.grasp_matrix()
    for w, r in zip(wrenches, ones):
        if r.code[0] == IPM_OPTIMAL:
            assert max(r.primal_residual[0], r.dual_residual[0], r.gap[0]) <= 1e-9
            f = r.forces[0]
            np.testing.assert_allclose(G @ f.ravel(), -w, atol=1e-7 * np.abs(w).max())
            assert r.objective[0] == pytest.approx(f[:, 0].sum(), rel=1e-9)
        else:
            assert np.isnan(r.forces).all()


def test_single_solve_falls_back_to_clarabel_when_the_kernel_stops_short(flask_grasp,
                                                                          random_wrenches):
    grasp = flask_grasp("linear")
    wrenches = random_wrenches(12, 4, torque_scale=20.0)
    problem = gb.compile(grasp, "socp", "batch", max_iter=1)
    sols = [problem.solve(w) for w in wrenches]
    assert all(s.found and s.extras["fallback"] for s in sols)
    assert all(s.solver == "compiled-ipm+clarabel" for s in sols)
    assert problem.fallbacks == len(wrenches)
    assert_agree(sols, clarabel_reference(grasp, wrenches), rel=1e-6)
