"""The verdict on given forces does not depend on where the object frame's origin sits.

Equilibrium holds or fails whatever the frame, so gripbench's verdict on given contact
forces must not change under a rigid motion of the grasp (the wrench moved with it). When
torques were taken about the frame's origin, the tolerance on the torque residual grew with
the contacts' distance from it, and far from the origin forces that miss equilibrium in the
grasp's own frame passed: there the references are the verdicts at the original pose.

Ten hard fingers on a 1 cm sphere (mu 1e-4 to 1e3), moved 1e8 away: the verification's
own round-off (torques about the centroid from torques about the origin, contact matrices
shifted from the origin, a wrench divided by a force unit that is no power of two) was
1e-6 of the wrench's scale, the tolerance itself. The three verifier paths gave residuals
of 6e-7 to 9e-7 for forces whose exact residual is 2.2e-7, and ``solve`` found wrenches
that ``solve_many`` rejected. References there: the residual in exact rational arithmetic.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import gripbench as gb
from _frames import rigidly_moved, solved_flask
from _verify_reference import NumpyReference
from gripbench.verify import Verifier
from gripbench.verify.about import torque_about

MUS = (1e-4, 1e-2, 1.0, 1e3)


@pytest.fixture(scope="module")
def flask_case():
    return solved_flask()


def _far_grasp(distance: float) -> tuple[gb.Grasp, np.ndarray]:
    rng = np.random.default_rng(0)
    p = rng.normal(size=(10, 3))
    p /= np.linalg.norm(p, axis=1)[:, None]
    near = gb.Grasp([gb.Contact(0.01 * q, -q, model=gb.HardFinger(MUS[i % 4]))
                     for i, q in enumerate(p)])
    t = np.array([0.6, -0.8, 0.1]) * distance
    far = near.moved(np.eye(3), t)
    rng = np.random.default_rng(7)
    w0 = np.c_[rng.normal(size=(12, 3)), 0.01 * rng.normal(size=(12, 3))]
    return far, np.array([np.r_[w[:3], w[3:] + np.cross(t, w[:3])] for w in w0])


def _cross(a: list[Fraction], b: list[Fraction]) -> list[Fraction]:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _exact_residual(grasp: gb.Grasp, w: np.ndarray, forces: np.ndarray) -> float:
    """Return the verification's residual of ``forces`` in exact rational arithmetic."""
    verifier = Verifier(grasp)  # its centroid and length only: the scale is the wrench's
    c = [Fraction(x) for x in verifier.center]
    F = [Fraction(x) for x in w[:3]]
    T = [Fraction(x) for x in w[3:]]
    T = [a - b for a, b in zip(T, _cross(c, F))]
    s_f = math.sqrt(sum(float(x) ** 2 for x in F))
    s_t = math.sqrt(sum(float(x) ** 2 for x in T))
    scale = max(s_f, s_t / verifier.length)
    for contact, f in zip(grasp.contacts, forces):
        axes = [contact.normal, contact.tangent, contact.binormal]
        force = [sum(Fraction(float(f[j])) * Fraction(float(axes[j][k])) for j in range(3))
                 for k in range(3)]
        arm = [Fraction(float(a)) - b for a, b in zip(contact.position, c)]
        torque = _cross(arm, force)
        F = [a + b for a, b in zip(F, force)]
        T = [a + b + Fraction(float(f[3])) * Fraction(float(n))
             for a, b, n in zip(T, torque, contact.normal)]
    r_f = math.sqrt(sum(float(x) ** 2 for x in F))
    r_t = math.sqrt(sum(float(x) ** 2 for x in T))
    return max(r_f / scale, r_t / (verifier.length * scale))


def test_torques_about_the_centroid_are_exact_to_round_off_far_from_the_origin():
    rng = np.random.default_rng(1)
    c = np.array([6e7, -8e7, 1e7]) + rng.normal(size=3)
    W = np.c_[rng.normal(size=(8, 3)), 0.01 * rng.normal(size=(8, 3))]
    W[:, 3:] += np.cross(c, W[:, :3])
    got = torque_about(W, c)
    C = [Fraction(x) for x in c]
    for w, g in zip(W, got):
        exact = [Fraction(x) for x in w[3:]]
        exact = [a - b for a, b in zip(exact, _cross(C, [Fraction(x) for x in w[:3]]))]
        for k in range(3):
            assert abs(Fraction(g[3 + k]) - exact[k]) <= abs(exact[k]) * Fraction(1, 2**50)
    huge = np.array([[1e300, 2e299, -1e300, 0.0, 0.0, 0.0]])  # the split would overflow
    assert np.all(np.isfinite(torque_about(huge, np.array([1.0, 2.0, 3.0]))))


@pytest.mark.parametrize("distance", [1e6, 1e8])
def test_every_verifier_path_gives_the_exact_residual_far_from_the_origin(distance):
    grasp, wrenches = _far_grasp(distance)
    problem = gb.compile(grasp, "socp", "clarabel")
    verifier = Verifier(grasp)
    checked = 0
    for w in wrenches:
        sol = problem.solve(w)
        if not sol.found:
            continue
        f = np.ascontiguousarray(sol.forces)
        exact = _exact_residual(grasp, w, f)
        reference = NumpyReference(grasp)
        paths = [verifier.check_one(w, f)[2], reference.one_floats(w, f)[2],
                 float(verifier.check_many(w[None], f[None]).residual[0]),
                 float(reference.batch(w[None], f[None]).residual[0])]
        for got in paths:
            assert got == pytest.approx(exact, rel=1e-3, abs=1e-12), (paths, exact)
        checked += 1
    assert checked >= 10


@pytest.mark.parametrize(("formulation", "backend", "objective"), [
    ("socp", "clarabel", "sum_normal"), ("socp", "clarabel", "max_normal"),
    ("socp", "clarabel", "norm2"), ("socp", "cvxpy", "sum_normal"),
    ("socp", "batch", "sum_normal"), ("qp", "osqp", "norm2"), ("qp", "qpsolvers", "norm2"),
    ("qp", "daqp", "norm2")])
def test_solve_and_solve_many_agree_far_from_the_origin(formulation, backend, objective):
    grasp, wrenches = _far_grasp(1e8)
    problem = gb.compile(grasp, formulation, backend, objective=objective, J=8)
    one = [problem.solve(w) for w in wrenches]
    many = problem.solve_many(wrenches)
    for i, (a, b) in enumerate(zip(one, many)):
        assert a.status is b.status, (i, a.status, a.message, b.status, b.message)
        if a.found:
            assert a.objective == pytest.approx(b.objective, rel=1e-7)
            assert _exact_residual(grasp, wrenches[i], a.forces) <= 1e-6
    assert sum(s.found for s in many) >= 10


def _tiny_friction_far() -> tuple[gb.Grasp, np.ndarray]:
    rng = np.random.default_rng(0)
    p = rng.normal(size=(12, 3))
    p /= np.linalg.norm(p, axis=1)[:, None]
    models = [gb.HardFinger(1e-4)] * 8 + [gb.SoftFinger(1e-4, 1e-6, "elliptical")] * 4
    near = gb.Grasp([gb.Contact(0.01 * q, -q, model=mdl) for q, mdl in zip(p, models)])
    t = np.array([0.6, -0.8, 0.1]) * 1e8
    rng = np.random.default_rng(7)
    w0 = np.c_[rng.normal(size=(8, 3)), 0.01 * rng.normal(size=(8, 3))]
    return near.moved(np.eye(3), t), np.array([np.r_[w[:3], w[3:] + np.cross(t, w[:3])]
                                                for w in w0])


def _cvxpy_optimum(grasp: gb.Grasp, w: np.ndarray, objective: str) -> float:
    """Return the exact optimum from an own cvxpy model about the centroid (rational shift)."""
    import cvxpy as cp

    verifier = Verifier(grasp)
    c = verifier.center
    C, F = [Fraction(x) for x in c], [Fraction(x) for x in w[:3]]
    T = np.array([float(Fraction(a) - b) for a, b in zip(w[3:], _cross(C, F))])
    L = verifier.length
    f = cp.Variable((grasp.m, 4))
    cons, force, torque = [], 0, 0
    for i, contact in enumerate(grasp.contacts):
        arm = (np.asarray(contact.position) - c) / L
        axes = [contact.normal, contact.tangent, contact.binormal]
        for j, a in enumerate(axes):
            force = force + f[i, j] * a
            torque = torque + f[i, j] * np.cross(arm, a)
        torque = torque + f[i, 3] * contact.normal / L
        mdl = contact.model
        if isinstance(mdl, gb.HardFinger):
            cons += [cp.norm(f[i, 1:3]) <= mdl.mu * f[i, 0], f[i, 3] == 0]
        else:
            cons += [cp.norm(cp.hstack([f[i, 1] / mdl.mu, f[i, 2] / mdl.mu,
                                        f[i, 3] / mdl.mu_s])) <= f[i, 0]]
    S = max(float(np.linalg.norm(w[:3])), float(np.linalg.norm(T)) / L)  # rows of unit size
    cons += [force / S == -w[:3] / S, torque / S == -T / (L * S)]
    goal = cp.sum(f[:, 0]) if objective == "sum_normal" else cp.max(f[:, 0])
    problem = cp.Problem(cp.Minimize(goal / S), cons)
    problem.solve(solver="CLARABEL", tol_gap_abs=1e-10, tol_gap_rel=1e-10, tol_feas=1e-10)
    assert problem.status == "optimal", problem.status
    return float(problem.value) * S


@pytest.mark.slow
@pytest.mark.parametrize(("backend", "objective"), [
    ("clarabel", "sum_normal"), ("clarabel", "max_normal"), ("cvxpy", "sum_normal"),
    ("batch", "sum_normal")])
def test_tiny_friction_far_from_the_origin_balances_the_callers_wrench(backend, objective):
    # mu 1e-4 and mu_s 1e-6 make forces 1e4-1e5 times the wrench: the solvers' right-hand
    # sides, moved to the centroid by a float matrix product, were off by 1e-6 of the
    # wrench, so the forces balanced another wrench (exact residual up to 8.5e-7)
    grasp, wrenches = _tiny_friction_far()
    problem = gb.compile(grasp, "socp", backend, objective=objective)
    for w in wrenches:
        sol = problem.solve(w)
        assert sol.found, sol.message
        # Clarabel solves to 1e-8 of its unit right-hand side; the batch method's
        # certificate is relative to the forces (1e4 times the wrench): the tolerance
        assert _exact_residual(grasp, w, sol.forces) <= (1e-6 if backend == "batch" else 1e-8)
        assert sol.objective == pytest.approx(_cvxpy_optimum(grasp, w, objective), rel=1e-6)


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
    far, w_far = rigidly_moved(grasp, w, R, t)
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
    far, off_far = rigidly_moved(grasp, off, np.eye(3), np.array([0.0, 0.0, 1e5]))
    assert not gb.verify_forces(far, off_far, f).ok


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

