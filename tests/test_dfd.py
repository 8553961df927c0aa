"""The paper's DFD (polar LP) against the primal LP, its recoveries, failures and properties."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import gripbench as gb

MODELS = {
    "soft-linear": gb.SoftFinger(0.2, 0.4, "linear"),
    "soft-elliptical": gb.SoftFinger(0.2, 0.4, "elliptical"),
}


def optima(problem, wrenches):
    sols = problem.solve_many(wrenches)
    assert all(s.found for s in sols), [s.message for s in sols if not s.found][:3]
    return np.array([s.total_normal_force for s in sols]), sols


@pytest.mark.parametrize("model,K", [("linear", 1), ("elliptical", 3)])
def test_polar_and_primal_lp_agree_on_the_flask_trajectory(model, K):
    flask = gb.scenarios.whirling_flask(model=model)
    _, wrenches = flask.trajectory(n_points=300)
    polar, sols = optima(gb.compile(flask.grasp, "polar_lp", J=10, K=K), wrenches)
    primal, _ = optima(gb.compile(flask.grasp, "primal_lp", J=10, K=K), wrenches)
    np.testing.assert_allclose(polar, primal, rtol=1e-9)
    assert all(s.forces.shape == (3, 4) for s in sols)
    # the polar LP's own value p(-w_ext) is the same optimum (Theorem 1)
    np.testing.assert_allclose([s.extras["polar_value"] for s in sols], primal, rtol=1e-9)


@pytest.mark.parametrize("seed", range(6))
def test_polar_and_primal_lp_agree_on_random_mixed_grasps(
    random_sphere_grasp, random_wrenches, seed,
):
    rng = np.random.default_rng(seed)
    m = int(rng.integers(3, 9))
    pool = [gb.HardFinger(0.6), gb.SoftFinger(0.4, 0.05), gb.SoftFinger(0.5, 0.1, "elliptical"),
            gb.Frictionless()]
    models = [pool[i] for i in rng.integers(0, len(pool), m)]
    models[:2] = [gb.SoftFinger(0.5, 0.1), gb.HardFinger(0.7)]  # keep force closure likely
    grasp = random_sphere_grasp(rng, m, models, J=6, K=2)
    wrenches = random_wrenches(rng, 20, torque_scale=float(rng.choice([0.1, 1.0, 5.0])))
    polar, _ = optima(gb.compile(grasp, "polar_lp", J=6, K=2), wrenches)
    primal, _ = optima(gb.compile(grasp, "primal_lp", J=6, K=2), wrenches)
    np.testing.assert_allclose(polar, primal, rtol=1e-9)


def test_pinv_step_fails_on_a_symmetric_face_while_the_default_recovers(square_grasp):
    grasp = square_grasp(gb.SoftFinger(0.5, 0.2))
    w_ext = np.array([-1.0, -1.0, 0.0, 0.0, 0.0, -1.0])
    paper = gb.solve(grasp, w_ext, "polar_lp", J=8, K=1, recovery="pinv")
    assert paper.extras["face_size"] > 6  # non-simplicial supporting face
    assert not paper.found and paper.status is gb.Status.VERIFICATION_FAILED
    assert paper.forces is None
    assert paper.extras["rejected_forces"][:, 0].min() < -0.05  # a negative normal force
    robust = gb.solve(grasp, w_ext, "polar_lp", J=8, K=1)
    primal = gb.solve(grasp, w_ext, "primal_lp", J=8, K=1)
    assert robust.found and robust.total_normal_force == pytest.approx(
        primal.total_normal_force, rel=1e-9
    )
    assert robust.forces[:, 0].min() >= 0
    nnls = gb.solve(grasp, w_ext, "polar_lp", J=8, K=1, recovery="nnls")
    assert nnls.found and nnls.total_normal_force == pytest.approx(primal.total_normal_force)


def test_dfd_refuses_a_grasp_that_is_not_force_closure(square_grasp):
    grasp = square_grasp(gb.Frictionless())
    with pytest.raises(gb.NotForceClosureError, match="not force-closure"):
        gb.compile(grasp, "polar_lp", J=4, K=1)


def test_unresistible_wrench_is_unbalanceable_in_both_lps(square_grasp):
    grasp = square_grasp(gb.Frictionless())
    w_ext = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])  # frictionless planar contacts: no f_z
    for problem in (gb.compile(grasp, "polar_lp", J=4, require_force_closure=False),
                    gb.compile(grasp, "primal_lp", J=4)):
        sol = problem.solve(w_ext)
        assert not sol.found and sol.status is gb.Status.UNBALANCEABLE
        assert sol.forces is None and np.isnan(sol.total_normal_force)
    # a wrench it can resist on the same grasp is still solved
    ok = gb.compile(grasp, "primal_lp", J=4).solve([1.0, 0, 0, 0, 0, 0])
    assert ok.found and ok.total_normal_force == pytest.approx(1.0)


def test_solver_failure_is_reported_distinctly(square_grasp):
    grasp = square_grasp(gb.SoftFinger(0.5, 0.2))
    w_ext = np.array([0.3, -1.0, 0.2, 0.1, 0.0, -0.4])
    for form in ("polar_lp", "primal_lp"):
        sol = gb.solve(grasp, w_ext, form, J=8, highs_options={"simplex_iteration_limit": 0})
        assert not sol.found and sol.status is gb.Status.SOLVER_FAILED
        assert sol.forces is None and "limit" in sol.backend_status.lower()


@pytest.mark.parametrize(
    "w_ext, match",
    [(np.ones(5), "shape"), (np.full(6, np.nan), "finite"), ([1, 2, 3, 4, 5, np.inf], "finite"),
     ("up", "numeric")],
)
def test_bad_wrenches_raise_input_error(square_grasp, w_ext, match):
    problem = gb.compile(square_grasp(gb.SoftFinger(0.5, 0.2)), "polar_lp", J=4)
    with pytest.raises(gb.InputError, match=match):
        problem.solve(w_ext)
    with pytest.raises(gb.InputError):
        problem.solve_many(np.ones((3, 7)))


def test_unknown_names_raise(square_grasp):
    grasp = square_grasp(gb.SoftFinger(0.5, 0.2))
    with pytest.raises(gb.UnknownNameError, match="unknown formulation"):
        gb.compile(grasp, "simplex")
    with pytest.raises(gb.UnknownNameError, match="unknown backend"):
        gb.compile(grasp, "polar_lp", backend="gurobi")
    with pytest.raises(gb.InputError, match="recovery"):
        gb.compile(grasp, "polar_lp", recovery="magic")


# ---------------------------------------------------------------- properties (hypothesis)

PROPERTY = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _random_case(builders, seed: int, model_name: str, J: int = 4, K: int = 2):
    """Draw a random grasp that is force-closure at (J, K), hence at every nested refinement."""
    random_sphere_grasp, random_wrenches = builders
    rng = np.random.default_rng(seed)
    grasp = random_sphere_grasp(rng, int(rng.integers(3, 6)), MODELS[model_name], J=J, K=K)
    return rng, grasp, random_wrenches(rng, 4)


@pytest.mark.slow
@PROPERTY
@given(seed=st.integers(0, 2**31), model=st.sampled_from(sorted(MODELS)),
       rotvec=st.tuples(*[st.floats(-3, 3)] * 3), shift=st.tuples(*[st.floats(-5, 5)] * 3))
def test_optimum_is_invariant_under_a_rigid_motion(
    random_sphere_grasp, random_wrenches, seed, model, rotvec, shift,
):
    _, grasp, wrenches = _random_case((random_sphere_grasp, random_wrenches), seed, model)
    R, p = Rotation.from_rotvec(rotvec).as_matrix(), np.array(shift)
    moved = grasp.moved(R, p)
    force = wrenches[:, :3] @ R.T
    torque = wrenches[:, 3:] @ R.T + np.cross(p, force)
    before, _ = optima(gb.compile(grasp, "polar_lp", J=8, K=2), wrenches)
    after, _ = optima(gb.compile(moved, "polar_lp", J=8, K=2), np.hstack([force, torque]))
    np.testing.assert_allclose(after, before, rtol=1e-7)


@pytest.mark.slow
@PROPERTY
@given(seed=st.integers(0, 2**31), model=st.sampled_from(sorted(MODELS)),
       J=st.sampled_from([3, 4, 5, 6]), K=st.sampled_from([1, 2, 3]))
def test_optimum_never_rises_when_J_or_K_doubles(
    random_sphere_grasp, random_wrenches, seed, model, J, K,
):
    _, grasp, wrenches = _random_case((random_sphere_grasp, random_wrenches), seed, model, J, K)
    coarse, _ = optima(gb.compile(grasp, "primal_lp", J=J, K=K), wrenches)
    finer_j, _ = optima(gb.compile(grasp, "primal_lp", J=2 * J, K=K), wrenches)
    finer_k, _ = optima(gb.compile(grasp, "primal_lp", J=J, K=2 * K), wrenches)
    assert np.all(finer_j <= coarse * (1 + 1e-9))
    assert np.all(finer_k <= coarse * (1 + 1e-9))


@pytest.mark.slow
@PROPERTY
@given(seed=st.integers(0, 2**31), model=st.sampled_from(sorted(MODELS)),
       recovery=st.sampled_from(["auto", "duals", "nnls"]))
def test_forces_always_lie_in_the_exact_cones(
    random_sphere_grasp, random_wrenches, seed, model, recovery,
):
    _, grasp, wrenches = _random_case((random_sphere_grasp, random_wrenches), seed, model, J=5, K=2)
    _, sols = optima(gb.compile(grasp, "polar_lp", J=5, K=2, recovery=recovery), wrenches)
    for sol, w_ext in zip(sols, wrenches):
        scale = sol.total_normal_force
        assert np.all(grasp.cone_violations(sol.forces) <= 1e-9 * scale)
        assert np.all(sol.coefficients >= -1e-12 * scale)
        np.testing.assert_allclose(grasp.wrench(sol.forces), -w_ext,
                                   atol=1e-8 * max(1.0, scale))
