"""Optima do not depend on where the object frame's origin sits.

A grasp's optimum is the grasp's, not its frame's: moved by a rigid motion (the wrench moved
with it), every formulation finds the optimum of the original pose, or says it found none.
Far from the origin the base class divided each wrench by its largest torque over the
origin's distance, so about the contacts' centroid the right-hand side held torques orders of
magnitude above its forces: Clarabel (and cvxpy on it) stopped 0.3-8 % above the optimum,
called balanceable wrenches infeasible under ``norm2``, and ``qp/qpsolvers`` failed. The
minimum-norm QP is feasible exactly when the linearized LP is (same cones, same equality), so
it must balance what the primal LP balances. The references are the same grasp and wrenches
at the original pose, and ``primal_lp``'s inscribed optimum (never below the exact).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import gripbench as gb
from _frames import rigidly_moved, solved_flask


@pytest.fixture(scope="module")
def flask_case():
    return solved_flask()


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
    far, w_far = rigidly_moved(grasp, w, np.eye(3), distance * np.array([1.0, -0.7, 0.3]))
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
    moved = np.array([rigidly_moved(grasp, w, R, t)[1] for w in wrenches])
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


# -- many hard fingers of mu 1e-4 to 1e3, translated far away ------------------------------
MUS = (1e-4, 0.3, 1.0, 1e3)


def _hard_fingers_on_a_sphere(m: int, radius: float, seed: int) -> gb.Grasp:
    """``m`` hard fingers on a sphere of ``radius``, normals to its centre, mu cycling MUS."""
    rng = np.random.default_rng(seed)
    pos = rng.normal(size=(m, 3))
    pos /= np.linalg.norm(pos, axis=1)[:, None]
    return gb.Grasp([gb.Contact(radius * p, -p, model=gb.HardFinger(MUS[i % 4]))
                     for i, p in enumerate(pos)])


def _shifted(grasp: gb.Grasp, wrenches: np.ndarray, t: np.ndarray):
    far = grasp.moved(np.eye(3), t)
    moved = wrenches.copy()
    moved[:, 3:] += np.cross(t, wrenches[:, :3])
    return far, moved


def _torque_dominated(rng: np.random.Generator, n: int) -> np.ndarray:
    return np.hstack([1e-4 * rng.normal(size=(n, 3)), rng.normal(size=(n, 3))])


@pytest.mark.parametrize(("formulation", "backend", "objective"), [
    ("socp", "clarabel", "sum_normal"), ("socp", "cvxpy", "sum_normal"),
    ("socp", "clarabel", "max_normal"), ("socp", "cvxpy", "max_normal"),
    ("socp", "clarabel", "norm2"), ("socp", "cvxpy", "norm2"), ("qp", "qpsolvers", "norm2"),
])
def test_forty_hard_fingers_a_million_away_keep_their_optima(formulation, backend, objective):
    grasp = _hard_fingers_on_a_sphere(40, 0.01, seed=0)
    rng = np.random.default_rng(1)
    wrenches = _torque_dominated(rng, 4)
    far, moved = _shifted(grasp, wrenches, 1e6 * np.array([0.8, -0.56, 0.24]))
    here = gb.compile(grasp, formulation, backend, objective=objective).solve_many(wrenches)
    there = gb.compile(far, formulation, backend, objective=objective).solve_many(moved)
    for a, b in zip(here, there):
        assert a.found, a.message
        assert b.found, (b.status, b.message)
        # Clarabel at its default accuracy on mu from 1e-4 to 1e3: 2e-5 apart (was 0.3-8 %)
        assert b.objective == pytest.approx(a.objective, rel=1e-4)


@pytest.mark.slow
@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**20), exponent=st.floats(0.0, 8.0),
       radius=st.sampled_from([0.01, 1.0, 50.0]),
       objective=st.sampled_from(["sum_normal", "max_normal", "norm2"]))
def test_exact_optima_are_never_above_the_inscribed_lp_far_away(seed, exponent, radius,
                                                                objective):
    rng = np.random.default_rng(seed)
    grasp = _hard_fingers_on_a_sphere(20, radius, seed)
    force = 10.0 ** rng.uniform(-4, 0)  # down to torque-dominated wrenches
    wrenches = np.hstack([force * rng.normal(size=(3, 3)), radius * rng.normal(size=(3, 3))])
    direction = rng.normal(size=3)
    far, moved = _shifted(grasp, wrenches, 10.0**exponent * direction / np.linalg.norm(direction))
    exact_here = gb.compile(grasp, "socp", "clarabel", objective=objective).solve_many(wrenches)
    exact = gb.compile(far, "socp", "clarabel", objective=objective).solve_many(moved)
    lp = (gb.compile(far, "primal_lp", J=16, objective=objective).solve_many(moved)
          if objective != "norm2" else [None] * len(moved))  # no LP has norm2
    for a, e, inscribed in zip(exact_here, exact, lp):
        assert e.found == a.found, (a.status, e.status, e.message)
        if not a.found:
            continue
        assert e.objective == pytest.approx(a.objective, rel=1e-4)
        if inscribed is not None and inscribed.found:
            assert e.objective <= inscribed.objective * (1 + 1e-6)


# -- the minimum-norm QP far away ---------------------------------------------------------
def test_three_soft_fingers_a_thousand_away_are_balanced_by_the_qp():
    c0 = np.array([1042.5133694426777, -128.53466294403427, 1366.4634705496858])
    dirs = np.array([[-0.5657796848527125, 0.2989760210155769, 0.768444329190904],
                     [0.07913876866317118, -0.625871471044291, -0.7759007391589031],
                     [-0.40499928034712485, 0.19483031443833962, -0.8933178222190402]])
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    g = gb.Grasp([gb.Contact(c0 + d, -d, model=gb.SoftFinger(0.5, 0.05)) for d in dirs])
    w = [-0.20917557487171307, -0.15922500991447772, 0.5408455846858077,
         214.6591225063409, 355.3727090399214, -653.8286094183394]
    lp = gb.solve(g, w, "primal_lp", J=8)
    qp = gb.solve(g, w, "qp", J=8)
    assert lp.found
    assert qp.found, (qp.status, qp.message)
    # same cones: the QP's total normal force is never below the LP optimum
    assert qp.total_normal_force >= lp.total_normal_force * (1 - 1e-6)
    assert gb.verify_forces(g, w, qp.forces).ok


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31), distance=st.sampled_from([1e2, 1e3, 1e4]),
       rotvec=st.tuples(*[st.floats(-3, 3)] * 3))
def test_qp_is_invariant_when_the_grasp_moves_far_from_the_origin(
    random_sphere_grasp, random_wrenches, seed, distance, rotvec
):
    rng = np.random.default_rng(seed)
    grasp = random_sphere_grasp(rng, 3, gb.SoftFinger(0.5, 0.05), J=8)
    wrenches = random_wrenches(rng, 3)
    R = Rotation.from_rotvec(rotvec).as_matrix()
    p = distance * rng.normal(size=3) / np.sqrt(3)
    moved = grasp.moved(R, p)
    force = wrenches[:, :3] @ R.T
    torque = wrenches[:, 3:] @ R.T + np.cross(p, force)
    near = gb.compile(grasp, "qp", J=8).solve_many(wrenches)
    far = gb.compile(moved, "qp", J=8).solve_many(np.hstack([force, torque]))
    for a, b in zip(near, far):
        assert a.found == b.found, (a.status, b.status, b.message)
        if a.found:
            assert b.total_normal_force == pytest.approx(a.total_normal_force, rel=1e-5)
