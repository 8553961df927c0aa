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
    # moving the wrench rounds its torque by about eps |t| |F|: the only frame dependence
    noise = 1e-15 * (1.0 + np.linalg.norm(t))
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
                                                  ("polar_lp", "fast"), ("qp", "osqp")])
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
