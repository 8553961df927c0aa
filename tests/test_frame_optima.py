"""The verification does not depend on where the object frame's origin sits.

Equilibrium holds or fails whatever the frame, so gripbench's verdict on given contact
forces must not change under a rigid motion of the grasp (the wrench moved with it). When
torques were taken about the frame's origin, the tolerance on the torque residual grew with
the contacts' distance from it, and far from the origin forces that miss equilibrium in the
grasp's own frame passed. The references here are the verdicts at the original pose.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import gripbench as gb


def _moved(grasp, w, R, t):
    """Return the grasp moved by ``x -> R x + t`` and the wrench ``w`` moved with it."""
    force, torque = R @ w[:3], R @ w[3:]
    return grasp.moved(R, t), np.r_[force, torque + np.cross(t, force)]


@pytest.fixture(scope="module")
def flask_case():
    flask = gb.scenarios.whirling_flask("elliptical")
    grasp = flask.grasp
    _, wrenches = flask.trajectory(12)
    sols = gb.compile(grasp, "socp", "clarabel").solve_many(wrenches)
    assert all(s.found for s in sols)
    return grasp, wrenches, np.array([s.forces for s in sols])


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 2**31 - 1), exponent=st.floats(0.0, 7.0),
       idx=st.integers(0, 11), kick=st.sampled_from([0.0, 1e-7, 1e-6, 1e-5, 1e-3]))
def test_the_verdict_is_invariant_under_a_rigid_motion(flask_case, seed, exponent, idx, kick):
    grasp, wrenches, forces = flask_case
    rng = np.random.default_rng(seed)
    w = wrenches[idx] + kick * np.linalg.norm(wrenches[idx]) * rng.normal(size=6)
    R = Rotation.random(random_state=seed).as_matrix()
    t = rng.normal(size=3) * 10.0**exponent
    far, w_far = _moved(grasp, w, R, t)
    here = gb.verify_forces(grasp, w, forces[idx])
    there = gb.verify_forces(far, w_far, forces[idx])
    # moving the wrench rounds its torque by about eps |t| |F|: the only frame dependence,
    # beside the round-off of the sums (the residual is relative to the wrench, whose scale
    # the round-off allowance is given on)
    noise = 1e-15 * (1.0 + np.linalg.norm(t)) + here.allowance
    assert abs(there.residual - here.residual) <= 1e-3 * here.residual + noise
    tol = gb.Tolerances().residual
    if abs(here.residual - tol) > 1e-3 * tol + noise:  # not on the edge of the tolerance
        assert there.ok == here.ok, (here.residual, there.residual)
    assert there.cone_violation == pytest.approx(here.cone_violation, rel=1e-6, abs=1e-15)


def test_a_torque_error_far_from_the_origin_is_an_error():
    """The review's case: forces of w, checked against w plus a torque, 1e5 away."""
    grasp = gb.scenarios.whirling_flask("elliptical").grasp
    w = np.array([0.1, 0.0, -0.98, 0.0, -0.65, 0.0])
    f = gb.solve(grasp, w, "socp").forces
    off = w + np.r_[0, 0, 0, 0.5, 0, 0]
    assert not gb.verify_forces(grasp, off, f).ok
    far, off_far = _moved(grasp, off, np.eye(3), np.array([0.0, 0.0, 1e5]))
    assert not gb.verify_forces(far, off_far, f).ok


@pytest.mark.parametrize("formulation, backend", [("socp", "clarabel"), ("socp", "cvxpy"),
                                                  ("socp", "batch"), ("primal_lp", "highs"),
                                                  ("polar_lp", "fast"), ("qp", "osqp"),
                                                  ("qp", "daqp")])
@pytest.mark.parametrize("distance", [1e3, 1e6, 1e8])
def test_far_from_the_origin_an_answer_is_right_or_not_found(formulation, backend, distance):
    """Found answers far away are the answers at the original pose; others say so."""
    flask = gb.scenarios.whirling_flask("elliptical")
    grasp, w = flask.grasp, flask.external_wrench(0.0)
    here = gb.compile(grasp, formulation, backend).solve(w)
    assert here.found
    far, w_far = _moved(grasp, w, np.eye(3), distance * np.array([1.0, -0.7, 0.3]))
    try:
        sol = gb.compile(far, formulation, backend).solve(w_far)
    except gb.NotForceClosureError:  # Qhull on the far primitive wrenches
        assert backend == "fast" and distance >= 1e8
        return
    if sol.found:
        assert sol.objective == pytest.approx(here.objective, rel=1e-6)
        assert gb.verify_forces(grasp, w, sol.forces).ok  # also right at the original pose
    else:
        assert sol.status in (gb.Status.VERIFICATION_FAILED, gb.Status.INACCURATE,
                              gb.Status.SOLVER_FAILED) and sol.message


@pytest.mark.parametrize("backend", ["clarabel", "cvxpy"])
@pytest.mark.parametrize("distance", [1e5, 1e6, 1e8])
def test_the_exact_socp_solves_far_from_the_origin(flask_case, backend, distance):
    # About a far origin the torque rows are nearly c x the force rows; the SOCP solvers
    # get torques about the contacts' centroid there (socp_model.solver_equilibrium) and
    # find the original pose's optimum; the forces (in the contacts' own frames, which move
    # with the grasp) balance the wrench at the original pose too.
    grasp, wrenches, _ = flask_case
    here = gb.compile(grasp, "socp", backend).solve_many(wrenches)
    R = Rotation.from_rotvec([0.3, -0.2, 0.5]).as_matrix()
    t = distance * np.array([1.0, -0.7, 0.3])
    far = grasp.moved(R, t)
    moved = np.array([_moved(grasp, w, R, t)[1] for w in wrenches])
    sols = gb.compile(far, "socp", backend).solve_many(moved)
    assert all(s.found for s in sols), [s.message for s in sols if not s.found]
    for sol, ref, w in zip(sols, here, wrenches):
        assert sol.objective == pytest.approx(ref.objective, rel=1e-6)
        assert gb.verify_forces(grasp, w, sol.forces).ok


def test_the_exact_socp_keeps_the_origin_near_the_contacts(flask_case):
    # Nearer than FAR_ORIGIN spreads the equilibrium is taken about the frame's origin as
    # given (the flask's own pose: its origin 6.6 spreads from the centroid).
    from gripbench.programs.socp.cone_blocks import FAR_ORIGIN, build_socp_model, solver_equilibrium

    grasp = flask_case[0]
    assert solver_equilibrium(build_socp_model(grasp), grasp)[1] is None
    far = grasp.moved(np.eye(3), np.array([0.0, 0.0, 20 * FAR_ORIGIN]) * 16.0)
    assert solver_equilibrium(build_socp_model(far), far)[1] is not None


@pytest.mark.parametrize("backend", ["clarabel", "cvxpy"])
@pytest.mark.parametrize("count", [1, 2, 4])
def test_contacts_at_one_point_away_from_the_origin_balance_what_they_can(backend, count):
    # A hostile tester's case: about one point no contact force makes a torque, so the
    # torque rows about the centroid are zero and the shifted wrench's torque round-off;
    # Clarabel called the wrench infeasible. Such grasps keep the origin as given.
    point, normal = [0.3, -0.7, 0.1], [0.0, 0.6, 0.8]
    grasp = gb.Grasp.from_arrays([point] * count, [normal] * count, gb.HardFinger(0.5))
    forces = np.tile([1.0, 0.1, 0.2, 0.0], (count, 1))
    w = -(grasp.grasp_matrix() @ forces.ravel())
    sols = gb.compile(grasp, "socp", backend).solve_many(np.array([w, 2 * w]))
    assert all(s.found for s in sols), [s.message for s in sols]
    assert sols[1].objective == pytest.approx(2 * sols[0].objective, rel=1e-6)


def test_contacts_at_one_point_are_judged_like_one_contact():
    # The centroid of three equal positions is exact only up to round-off (radii 1.1e-16,
    # not 0), which skipped the one-point torque scale: exactly balanced forces failed with
    # a residual of 0.287 (a hostile tester's case).
    def unit(v):
        return np.asarray(v, dtype=float) / np.linalg.norm(v)

    point = [0.31, -0.72, 0.13]
    normals = [unit([0, 0.6, 0.8]), unit([0.5, -0.6, 0.3]), unit([-0.7, 0.1, 0.4])]
    grasp = gb.Grasp.from_arrays([point] * 3, normals, gb.HardFinger(0.5))
    assert np.any(grasp.centroid != np.array(point))  # the round-off this is about
    forces = np.array([[1.0, 0.1, 0.0, 0.0], [1.0, 0.0, 0.1, 0.0], [1.0, 0.1, 0.1, 0.0]])
    w = -(grasp.grasp_matrix() @ forces.ravel())
    assert gb.verify_forces(grasp, w, forces).ok
    for k in (2, 4):  # a force and a torque off equilibrium
        assert not gb.verify_forces(grasp, w + 0.01 * np.eye(6)[k], forces).ok
