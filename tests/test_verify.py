"""The verification: equilibrium against the wrench's own scale, round-off and what it sees.

Every answer gripbench returns as found passes :class:`gripbench.verify.Verifier`. The
equilibrium residual is judged against the wrench's own scale plus a round-off allowance of
the given forces (``docs/verification.md``), so forces that squeeze hard cannot hide an
imbalance, and forces too large for float64 to verify fail. References: closed forms
(opposed contacts whose squeeze cancels exactly), ``|G f + w| / |w|`` computed here, a
second solver, and the criteria written out on numpy arrays, on floats and contact by
contact (``tests/_verify_reference.py``), against which the one compiled implementation
is checked: for one wrench and for many, each contact model's cone, the packed layout.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import gripbench as gb
from _plugin_registry import isolated  # noqa: F401
from _verify_reference import NumpyReference, cone_violation_floats, contact_by_contact
from gripbench.model.contact_models import model_from_dict
from gripbench.model.contact_models.compiled_cone import FAMILIES
from gripbench.programs.lp.primal_lp import PrimalLP
from gripbench.verify import ROUND_OFF_ULPS, Verifier, compiled_kernel, layout, verify_batch
from gripbench.verify.verifier import OwnConeVerifier

TOL = gb.Tolerances().residual
F = gb.Frictionless()


def _pinch() -> gb.Grasp:
    return gb.Grasp([gb.Contact((1, 0, 0), (-1, 0, 0), model=F),
                     gb.Contact((-1, 0, 0), (1, 0, 0), model=F)])


def _true_residual(grasp: gb.Grasp, w: np.ndarray, forces: np.ndarray) -> float:
    """``|G f + w| / |w|``, computed here from the grasp matrix."""
    w = np.asarray(w, dtype=float)
    return float(np.linalg.norm(grasp.grasp_matrix() @ np.ravel(forces) + w)
                 / np.linalg.norm(w))


def _every_path(grasp: gb.Grasp, w, forces) -> list[bool]:
    """Return the verdicts of every entry point and of the numpy and float references."""
    verifier, reference = Verifier(grasp), NumpyReference(grasp)
    w = np.asarray(w, dtype=float)
    f = np.asarray(forces, dtype=float)
    return [gb.verify_forces(grasp, w, f).ok,
            bool(verifier.check_many(w[None], f[None]).ok[0]),
            verifier.check_one(w, f)[0],
            bool(reference.batch(w[None], f[None]).ok[0]),
            reference.one_floats(w, f)[0]]


def test_squeezing_forces_do_not_hide_an_imbalance():
    # the case: forces 1e12 squeeze along x, the wrench pushes along y, nothing
    # balances it (|G f + w| / |w| = 1); the old scale ||F_ext|| + sum ||F_i|| said 5e-13
    g, w = _pinch(), [0, 1, 0, 0, 0, 0]
    forces = [[1e12, 0, 0, 0], [1e12, 0, 0, 0]]
    check = gb.verify_forces(g, w, forces)
    assert _true_residual(g, w, forces) == pytest.approx(1.0)
    assert not check.ok
    assert check.residual == pytest.approx(1.0)  # relative to the wrench
    assert check.allowance > TOL  # the round-off of forces 1e12 times the wrench
    assert "equilibrium residual" in check.reasons[0]
    assert not any(_every_path(g, w, forces))


def test_forces_of_1e17_balancing_nothing_fail_on_every_path():
    g, w = _pinch(), np.array([0.0, 0.0, 0.3, 0.0, 0.0, 0.0])
    for size in (1.0, 1e6, 1e12, 1e17):
        forces = [[size, 0, 0, 0], [size, 0, 0, 0]]
        assert not any(_every_path(g, w, forces)), size


def _pinches(offsets: np.ndarray) -> gb.Grasp:
    """Opposed frictionless pairs along x, y and z through the given points (dyadic).

    Each pair's squeeze (equal normal forces) cancels exactly in float64: the normals are
    axis vectors and the positions dyadic, so the cross products are exact.
    """
    positions, normals = [], []
    for k, p in enumerate(offsets):
        axis = np.eye(3)[k % 3]
        positions += [p + axis, p - axis]
        normals += [-axis, axis]
    return gb.Grasp.from_arrays(positions, normals, F)


_OFFSETS = st.lists(st.tuples(*[st.integers(-8, 8)] * 3), min_size=3, max_size=6)


@pytest.mark.slow
@settings(max_examples=120, deadline=None)
@given(offsets=_OFFSETS, seed=st.integers(0, 2**31 - 1),
       log_squeeze=st.floats(0.0, 17.0), log_imbalance=st.floats(-5.0, 0.0))
def test_squeezing_harder_never_hides_an_unchanged_imbalance(offsets, seed, log_squeeze,
                                                             log_imbalance):
    """Balanced forces, plus a squeeze of any size, against the wrench plus an imbalance.

    The imbalance is at least 10 times the tolerance of the wrench's scale: whatever the
    squeeze (1 to 1e17 times the forces), no implementation accepts the forces.
    """
    rng = np.random.default_rng(seed)
    grasp = _pinches(np.array(offsets, dtype=float) / 4.0)
    base = np.zeros((grasp.m, 4))
    base[:, 0] = rng.uniform(0.0, 1.0, size=grasp.m)
    w = -(grasp.grasp_matrix() @ base.ravel())  # balanced by base
    imbalance = rng.normal(size=6)
    imbalance *= 10.0**log_imbalance * np.linalg.norm(w) / np.linalg.norm(imbalance)
    forces = base.copy()
    forces[:, 0] += 10.0**log_squeeze  # each pair's squeeze cancels
    assert not any(_every_path(grasp, w + imbalance, forces))


@pytest.mark.slow
@settings(max_examples=120, deadline=None)
@given(offsets=_OFFSETS, seed=st.integers(0, 2**31 - 1), log_squeeze=st.floats(-3.0, 17.0))
def test_a_squeeze_passes_while_its_round_off_allows_and_only_then(offsets, seed,
                                                                  log_squeeze):
    """Balanced forces plus a squeeze in the null space of G: round-off decides the verdict.

    While the round-off allowance of the squeezed forces is well below the tolerance the
    forces pass (they balance up to round-off); once it exceeds the tolerance they cannot
    be verified and fail, on every path alike.
    """
    rng = np.random.default_rng(seed)
    grasp = _pinches(np.array(offsets, dtype=float) / 4.0)
    base = np.zeros((grasp.m, 4))
    base[:, 0] = rng.uniform(0.1, 1.0, size=grasp.m)
    w = -(grasp.grasp_matrix() @ base.ravel())
    forces = base.copy()
    forces[:, 0] += 10.0**log_squeeze
    check = gb.verify_forces(grasp, w, forces)
    verdicts = _every_path(grasp, w, forces)
    assert len(set(verdicts)) == 1, verdicts
    assert check.allowance > 0.0
    if check.allowance <= 0.25 * TOL:
        assert check.ok, check.reasons
    elif check.allowance > TOL:
        assert not check.ok
        assert "cannot be verified" in check.reasons[0]


def test_the_allowance_is_a_few_ulps_of_the_summed_terms():
    g, w = _pinch(), np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.0])
    forces = np.array([[0.3 + 5.0, 0, 0, 0], [5.0, 0, 0, 0]])
    check = gb.verify_forces(g, w, forces)
    # force terms: |F_ext| + |F_1| + |F_2| = 0.3 + 5.3 + 5 over the wrench's scale 0.3
    eps = np.finfo(float).eps
    assert check.allowance == pytest.approx(ROUND_OFF_ULPS * eps * 10.6 / 0.3, rel=1e-12)
    assert check.ok and check.residual <= 1e-15


@pytest.mark.parametrize("backend", ["qpsolvers", "osqp"])
def test_a_contact_at_the_frame_origin_is_judged_by_its_spin_length(backend):
    # the case: every lever arm is zero, and the torque scale was the round-off
    # spin moment itself ("equilibrium residual 1")
    finger = gb.SoftFinger(0.5, 0.2, "elliptical")
    g = gb.Grasp([gb.Contact((0, 0, 0), (0, 0, 1), model=finger)])
    w = -np.array([0.25, 0, 1, 0, 0, 0])
    sol = gb.solve(g, w, "qp", backend, J=4, K=1)
    assert sol.found, sol.message
    assert _true_residual(g, w, sol.forces) <= 1e-12
    exact = gb.solve(g, w, "socp")
    assert exact.found and exact.total_normal_force == pytest.approx(1.0, rel=1e-6)
    # ... and a spin moment it does not balance is still an error
    off = w + np.array([0, 0, 0, 0, 0, 1e-3])
    assert not any(_every_path(g, off, sol.forces))
    assert Verifier(g).length == pytest.approx(0.2)  # the spin length mu_s


def test_forces_at_one_point_are_judged_by_the_spin_length_in_any_length_unit():
    finger = gb.SoftFinger(0.5, 0.2, "elliptical")
    forces = np.array([[1.0, 0.1, 0.0, 0.05], [1.0, 0.0, 0.1, -0.02]])
    for unit in (1.0, 1e-3, 1e3):  # positions and mu_s in another length unit
        model = gb.SoftFinger(0.5, 0.2 * unit, "elliptical")
        g = gb.Grasp.from_arrays([[0.0, 0.0, 0.0]] * 2, [[0, 0, 1.0], [0, 0, 1.0]], model)
        f = forces * np.array([1.0, 1.0, 1.0, unit])
        w = -(g.grasp_matrix() @ f.ravel())
        assert all(_every_path(g, w, f)), unit
        assert not any(_every_path(g, w + 1e-4 * unit * np.eye(6)[5], f)), unit
    assert finger.mu_s == 0.2


class _Halving(PrimalLP):
    """A plugin backend that scribbles on its wrench: it solves for half of it."""

    backend = "halving"

    def _solve(self, w_ext):
        w_ext *= 0.5
        return super()._solve(w_ext)

    def _solve_batch(self, wrenches):
        wrenches *= 0.5
        return super()._solve_batch(wrenches)


@pytest.mark.usefixtures("isolated")
def test_a_backend_that_changes_its_wrench_is_verified_against_the_callers():
    halving = "halving"
    gb.register_backend("primal_lp", halving)(_Halving)
    flask = gb.scenarios.whirling_flask("linear")
    w = flask.external_wrench(0.4)
    given_w = w.copy()
    ref = gb.solve(flask.grasp, w, "primal_lp", J=8)
    assert ref.found
    sol = gb.solve(flask.grasp, w, "primal_lp", halving, J=8)
    assert not sol.found and sol.status is gb.Status.VERIFICATION_FAILED, sol
    assert "equilibrium residual" in sol.message
    np.testing.assert_array_equal(w, given_w)  # the caller's wrench is untouched
    problem = gb.compile(flask.grasp, "primal_lp", halving, J=8)
    wrenches = np.array([w, 2 * w])
    sols = problem.solve_many(wrenches)
    assert not any(s.found for s in sols)
    np.testing.assert_array_equal(wrenches, [given_w, 2 * given_w])


@pytest.mark.parametrize("tol", [-1, -1e-12, float("nan"), float("inf"), 1.0, 2.5, "x", None,
                                 True])
def test_force_closure_tol_must_be_a_number_in_0_1(tol):
    one = gb.Grasp([gb.Contact((1, 0, 0), (-1, 0, 0), model=gb.HardFinger(0.5))])
    with pytest.raises(gb.InputError, match="tol"):
        gb.force_closure(one, tol=tol)
    with pytest.raises(gb.InputError, match="tol"):
        gb.force_closure(one, exact=True, tol=tol)


def test_force_closure_tol_in_range_keeps_its_meaning(tilted_tripod):
    one = gb.Grasp([gb.Contact((1, 0, 0), (-1, 0, 0), model=gb.HardFinger(0.5))])
    assert not gb.force_closure(one, tol=0.0)  # margin 0: no rank, never force-closure
    grasp = tilted_tripod(gb.SoftFinger(0.5, 0.2), 0.2)
    margin = gb.force_closure_margin(grasp)
    assert 0.0 < margin < 1.0
    assert gb.force_closure(grasp, tol=0.5 * margin)
    assert not gb.force_closure(grasp, tol=margin)


# ------------------------------------------------------------------ the exact SOCP backends
def _inward_sphere(m: int, seed: int) -> gb.Grasp:
    """``m`` frictionless contacts on the unit sphere, normals through its centre.

    No contact force makes a torque about the centre, so a wrench with such a torque cannot
    be balanced.
    """
    rng = np.random.default_rng(seed)
    p = rng.normal(size=(m, 3))
    p /= np.linalg.norm(p, axis=1)[:, None]
    return gb.Grasp.from_arrays(p, -p, F)


def _sphere_wrenches(seed: int) -> np.ndarray:
    return np.random.default_rng(1000 + seed).normal(size=(20, 6))


@pytest.mark.parametrize("options", [{}, {"engine": "numpy"}, {"tol": 1e-12}],
                         ids=["compiled", "numpy", "tol-1e-12"])
def test_socp_batch_finds_nothing_for_unbalanceable_wrenches(options):
    # the hostile pass's case: these came back optimal with forces 1e16-1e17 and a true
    # residual of about 1e6 |w| (seed 4 of this draw: 4 of its 20 wrenches)
    grasp, wrenches = _inward_sphere(5, 4), _sphere_wrenches(4)
    sols = gb.compile(grasp, "socp", "batch", **options).solve_many(wrenches)
    for sol, w in zip(sols, wrenches):
        assert not sol.found, (sol.total_normal_force, _true_residual(grasp, w, sol.forces))
        assert sol.status is gb.Status.UNBALANCEABLE, (sol.status, sol.message)


@pytest.mark.parametrize("backend", ["clarabel", "cvxpy"])
def test_clarabel_divergence_is_not_found_but_unbalanceable(backend):
    # Clarabel reports some of these "Solved" with forces up to 4e17 (|G f + w| / |w| about
    # 11), and fails on others ("solver_failed"): every one is unbalanceable
    grasp, wrenches = _inward_sphere(6, 8), _sphere_wrenches(8)
    problem = gb.compile(grasp, "socp", backend)
    sols = problem.solve_many(wrenches)
    for sol, w in zip(sols, wrenches):
        assert not sol.found, (sol.total_normal_force, _true_residual(grasp, w, sol.forces))
        assert sol.status is gb.Status.UNBALANCEABLE, (sol.status, sol.message)
    single = problem.solve(wrenches[0])
    # the relaxed solve certifies it, or Clarabel's own infeasibility certificate does (the
    # torque rows that are round-off about the sphere's centre are zero: socp_model)
    assert single.status is gb.Status.UNBALANCEABLE
    assert "Clarabel certifies" in single.message or "Infeasible" in single.message


def _out_of_plane() -> tuple[gb.Grasp, np.ndarray]:
    """Return the kit's unbalanceable square and wrench 1 moved 1e-9 along ten directions."""
    from gripbench.testing import case

    ref = case("unbalanceable-square")
    w = np.array(ref.wrenches[1], dtype=float)
    rng = np.random.default_rng(0)
    dirs = [*np.eye(6), *rng.normal(size=(4, 6))]
    return ref.grasp, np.array([w + 1e-9 * d / np.linalg.norm(d) for d in dirs])


@pytest.mark.parametrize("backend", ["clarabel", "cvxpy"])
def test_a_wrench_just_outside_the_balanceable_set_is_found_within_the_tolerance(backend):
    # an inscribed LP balances these to its own tolerance at 1.5; the exact backends said
    # "unbalanceable" for some and "optimal" for others, and an exact optimum must never
    # be above the LP's: they are balanced to within the equilibrium tolerance, at <= 1.5
    grasp, wrenches = _out_of_plane()
    lp = gb.compile(grasp, "primal_lp", J=4).solve_many(wrenches)
    exact = gb.compile(grasp, "socp", backend).solve_many(wrenches)
    for a, b, w in zip(exact, lp, wrenches):
        assert b.found and b.total_normal_force == pytest.approx(1.5, rel=1e-9)
        assert a.found, (a.status, a.message)
        assert a.total_normal_force <= b.total_normal_force * (1 + 1e-6)
        assert a.total_normal_force == pytest.approx(1.5, rel=1e-6)
        assert _true_residual(grasp, w, a.forces) <= TOL


def test_socp_batch_never_beaten_by_the_lp_just_outside_the_balanceable_set():
    grasp, wrenches = _out_of_plane()
    lp = gb.compile(grasp, "primal_lp", J=4).solve_many(wrenches)
    for sol, ref in zip(gb.compile(grasp, "socp", "batch").solve_many(wrenches), lp):
        assert sol.found or sol.status is gb.Status.UNBALANCEABLE, sol.message
        if sol.found:
            assert sol.total_normal_force <= ref.total_normal_force * (1 + 1e-6)


def test_the_relaxed_solve_is_asked_only_without_verified_forces(flask_grasp):
    grasp = flask_grasp("elliptical")
    problem = gb.compile(grasp, "socp", "clarabel")
    sol = problem.solve(np.array([0.1, 0.0, -0.98, 0.0, -0.65, 0.0]))
    assert sol.found and "within_tolerance" not in sol.extras
    assert problem._within is None  # never built: the exact solve was verified
    grasp, wrenches = _out_of_plane()
    rescued = gb.compile(grasp, "socp", "clarabel").solve_many(wrenches)
    assert any(s.extras.get("within_tolerance") for s in rescued)
    for s in rescued:
        if s.extras.get("within_tolerance"):
            assert s.solver == "clarabel" and "within the equilibrium tolerance" in s.message


@pytest.mark.slow
@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), log_distance=st.floats(0.0, 8.0))
def test_exact_optima_are_never_above_an_inscribed_lps_far_from_the_origin(
        random_mixed_grasp, seed, log_distance):
    # random_mixed_grasp is conftest's session fixture (a plain `from conftest import` finds
    # benchmarks/conftest.py when the whole suite runs)
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(seed)
    grasp = random_mixed_grasp(rng, int(rng.integers(3, 8)))
    t = rng.normal(size=3)
    t *= 10.0**log_distance / np.linalg.norm(t)
    R = Rotation.random(random_state=seed % 2**32).as_matrix()
    far = grasp.moved(R, t)
    wrenches = []
    for w in rng.normal(size=(4, 6)):
        force = R @ w[:3]
        wrenches.append(np.r_[force, R @ w[3:] + np.cross(t, force)])
    lp = gb.compile(far, "primal_lp", J=8, K=2).solve_many(np.array(wrenches))
    for backend in ("clarabel", "cvxpy", "batch"):
        exact = gb.compile(far, "socp", backend).solve_many(np.array(wrenches))
        for a, b in zip(exact, lp):
            if b.found:
                assert a.found, (backend, a.status, a.message)
                assert a.objective <= b.objective * (1 + 1e-6), backend


@pytest.mark.parametrize("objective", ["sum_normal", "max_normal", "norm2"])
@pytest.mark.parametrize(("backend", "options"), [("clarabel", {}), ("cvxpy", {}),
                                                 ("cvxpy", {"solver": "QOCO"})],
                         ids=["clarabel", "cvxpy", "cvxpy-qoco"])
def test_unbalanceable_wrenches_are_unbalanceable_whatever_the_objective(backend, options,
                                                                         objective):
    # without the relaxed check some came back "solver_failed", "inaccurate" or (QOCO,
    # max_normal) "verification_failed"
    rng = np.random.default_rng(3)
    p = rng.normal(size=(6, 3))
    p /= np.linalg.norm(p, axis=1)[:, None]
    grasp = gb.Grasp.from_arrays(p, -p, F)
    wrenches = rng.normal(size=(10, 6))
    sols = gb.compile(grasp, "socp", backend, objective=objective, **options).solve_many(
        wrenches)
    assert all(s.status is gb.Status.UNBALANCEABLE for s in sols), \
        [(s.status.value, s.message) for s in sols if s.status is not gb.Status.UNBALANCEABLE]


def test_a_certificate_with_room_to_spare_skips_the_relaxed_solve_and_only_then():
    # Clarabel's Farkas certificate of the exact problem also rules out the relaxed one
    # when the relaxation cannot move it; near the edge (1e-9 out) it never can
    rng = np.random.default_rng(3)
    p = rng.normal(size=(6, 3))
    p /= np.linalg.norm(p, axis=1)[:, None]
    far = gb.Grasp.from_arrays(p, -p, F)
    edge, near = _out_of_plane()
    skipped = 0
    for grasp, wrenches, may_skip in [(far, rng.normal(size=(20, 6)), True),
                                      (edge, near, False)]:
        problem = gb.compile(grasp, "socp", "clarabel")
        units, _ = problem.unit_wrenches(wrenches)
        for w in units:
            raw = problem._solve_exact(w)
            if problem._far_from_balanced(w, raw):
                assert may_skip
                skipped += 1
                assert problem.within_tolerance().solve(w).status is gb.Status.UNBALANCEABLE
    assert skipped


# ------------------------------------------------------------------ the one implementation
SOFT = gb.SoftFinger(0.5, 0.2)
_MIXED = [SOFT, gb.HardFinger(0.6), gb.SoftFinger(0.3, 0.1, "elliptical"), gb.Frictionless()]
NO_SPIN = [gb.SoftFinger(0.4, 0.0), gb.SoftFinger(0.4, 0.0, "elliptical")]


def _forces_cases(random_sphere_grasp, random_wrenches, rng, m=4):
    grasp = random_sphere_grasp(rng, m, [_MIXED[i % 4] for i in range(m)], J=6)
    primal = gb.compile(grasp, "primal_lp", J=6, K=1)
    wrenches = random_wrenches(rng, 30)
    sols = primal.solve_many(wrenches)
    forces = np.array([s.forces for s in sols])
    lam = np.array([s.coefficients for s in sols])
    # perturb a third of them so that some fail each criterion
    forces[::3] += rng.normal(scale=1e-3, size=forces[::3].shape)
    forces[1::9, :, 1] += 5.0  # tangential force far outside the cone
    lam[2::6, 0] = -1.0  # a negative coefficient
    forces[4] = np.nan
    return grasp, wrenches, forces, lam


@pytest.mark.parametrize("m", [4, 10, 18])  # the reference: one map; one map; einsum
def test_batch_and_single_verification_agree_with_a_contact_by_contact_reference(
    random_sphere_grasp, random_wrenches, m,
):
    grasp, wrenches, forces, lam = _forces_cases(
        random_sphere_grasp, random_wrenches, np.random.default_rng(m), m
    )
    batch = verify_batch(grasp, wrenches, forces, lam)
    tol = gb.Tolerances()
    verifier, reference = Verifier(grasp, tol), NumpyReference(grasp, tol)
    with np.errstate(invalid="ignore"):  # the nan row: the reference's nan products
        numpy_batch = reference.batch(wrenches, forces, lam)
    verdicts = []
    for i, w in enumerate(wrenches):
        ok, residual, cone, balanced, sizes = contact_by_contact(grasp, w, forces[i], lam[i],
                                                                 tol)
        verdicts.append(ok)
        assert batch.ok[i] == ok and numpy_batch.ok[i] == ok
        one = verifier.check_many(w[None, :], forces[i][None], lam[i][None])  # a batch of one
        single_ok, total, single_res, single_cone = verifier.check_one(w, forces[i], lam[i])
        assert one.ok[0] == ok and single_ok == ok and verifier.accepts(w, forces[i], lam[i]) == ok
        assert reference.one_floats(w, forces[i], lam[i])[0] == ok
        assert gb.verify_forces(grasp, w, forces[i], lam[i]).ok == ok
        assert verifier.check_one(w, forces[i])[0] == (balanced and cone <= tol.cone)
        for got in (batch.residual[i], one.residual[0], single_res):  # round-off: 1e-15 of
            assert got == pytest.approx(residual, rel=1e-9, abs=1e-15 * sizes)  # the terms
        for got in (batch.cone_violation[i], one.cone_violation[0], single_cone):
            assert got == pytest.approx(cone, rel=1e-9, abs=1e-15)
        if np.isfinite(residual):
            allowance = 8 * np.finfo(float).eps * sizes
            assert batch.allowance[i] == pytest.approx(allowance, rel=1e-9)
            assert batch.total_normal_force[i] == pytest.approx(forces[i][:, 0].sum())
            assert total == pytest.approx(forces[i][:, 0].sum())
    assert any(verdicts) and not all(verdicts)  # both verdicts were exercised


def _hostile_forces(rng, grasp, n):
    """Draw forces (n, m, 4) around the cones' boundaries and tolerances, some non-finite."""
    m = grasp.m
    forces = rng.normal(size=(n, m, 4))
    forces[..., 0] = np.abs(forces[..., 0]) * rng.uniform(0.5, 3.0, size=(n, m))
    # scale each contact to sit just inside / on / just outside its exact cone
    for k in range(n):
        for i, model in enumerate(grasp.models):
            f = forces[k, i]
            over = float(model.cone_violation(f))
            if over > 0 and k % 3:
                f[1:] *= (1.0 - rng.choice([1e-3, 1e-7, 0.0, -1e-7])) * \
                    max(f[0] - 1e-12, 0.0) / max(f[0] + over, 1e-300)
    forces[n - 1, 0, 2] = np.nan
    forces[n - 2, m - 1, 0] = np.inf
    forces[n - 3] = 0.0
    return forces


@pytest.mark.parametrize("kinds", [("frictionless",), ("hard",), ("linear",), ("elliptical",),
                                   ("frictionless", "hard", "linear", "elliptical")],
                         ids=lambda k: "-".join(k))
@pytest.mark.parametrize("m", [3, 7, 20])
def test_compiled_verification_equals_the_numpy_reference(kinds, m):
    """The kernel for one wrench, a flat answer and a batch, against the numpy reference.

    The batch's numbers are those of one wrench to the last bit (the same compiled code).
    """
    rng = np.random.default_rng(m + 10 * len(kinds))
    positions = rng.normal(size=(m, 3)) * 40.0
    normals = rng.normal(size=(m, 3))
    models = [model_from_dict(
        {"type": k if k in ("frictionless", "hard") else f"soft-{k}",
         "mu": float(rng.uniform(0.2, 0.9)), "mu_s": float(rng.uniform(0.0, 5.0)) * (j % 3 > 0)})
        for j, k in enumerate(rng.choice(kinds, size=m))]
    grasp = gb.Grasp.from_arrays(positions, normals / np.linalg.norm(normals, axis=1)[:, None],
                                 models)
    n = 60
    forces = _hostile_forces(rng, grasp, n)
    wrenches = -np.einsum("mij,nmj->ni", grasp.contact_matrix_stack, forces)
    wrenches[~np.isfinite(wrenches)] = 1.0
    wrenches[::4] += rng.normal(scale=10.0 ** rng.uniform(-9, -5), size=(15, 6))  # near tol
    N = 5 * m
    lam = np.abs(rng.normal(size=(n, N)))
    lam[::5, 0] = -1e-8 * lam[::5].sum(axis=1) * rng.uniform(0.5, 2.0, size=12)
    lam[7, 3] = np.nan
    verifier, reference = Verifier(grasp), NumpyReference(grasp)
    assert not verifier.own_cones  # every built-in model has its compiled cone
    verdicts = []
    for coefficients in (lam, None):
        many = verifier.check_many(wrenches, forces, coefficients)
        for i in range(n):
            lam_i = None if coefficients is None else coefficients[i]
            with np.errstate(invalid="ignore"):  # inf forces: the reference's nan products
                ref = reference.batch(wrenches[i][None], forces[i][None],
                                      None if lam_i is None else lam_i[None])
            ok, total, residual, cone = verifier.check_one(wrenches[i], forces[i], lam_i)
            assert ok == bool(ref.ok[0])
            verdicts.append(ok)
            np.testing.assert_equal((bool(many.ok[i]), many.total_normal_force[i],
                                     many.residual[i], many.cone_violation[i]),
                                    (ok, total, residual, cone))
            flat = np.concatenate(([] if lam_i is None else lam_i, forces[i].ravel()))
            before, unit = flat.copy(), 10.0 ** rng.uniform(-200, 200)
            nc = 0 if lam_i is None else N
            np.testing.assert_equal(verifier.check_and_scale(wrenches[i], flat, nc, unit),
                                    (ok, total, residual, cone))
            np.testing.assert_array_equal(flat, before * unit if ok else before)
            if np.isfinite(ref.residual[0]):
                assert residual == pytest.approx(ref.residual[0], rel=1e-9, abs=1e-15)
                assert cone == pytest.approx(ref.cone_violation[0], rel=1e-9, abs=1e-15)
                assert total == pytest.approx(ref.total_normal_force[0], rel=1e-12, abs=1e-300)
                assert many.allowance[i] == pytest.approx(ref.allowance[0], rel=1e-9)
            else:
                assert residual == cone == many.allowance[i] == np.inf
            if lam_i is not None and not np.isnan(lam_i).any():
                assert many.min_coefficient[i] == pytest.approx(ref.min_coefficient[0],
                                                                rel=1e-12)
            else:
                assert np.isnan(many.min_coefficient[i])
    assert any(verdicts) and not all(verdicts)


class _Stricter(gb.SoftFinger):
    """A plugin's model: a soft finger whose own cone is one force unit stricter."""

    def cone_violation(self, forces):
        return super().cone_violation(forces) + 1.0


class _NanCone(gb.SoftFinger):
    """A plugin's model whose own cone answers NaN."""

    def cone_violation(self, forces):
        return np.full(np.shape(forces)[:-1], np.nan)


class _Renamed(gb.SoftFinger):
    """A subclass that keeps the soft finger's cone (and so its compiled cone)."""


def _flask_with(model_type) -> tuple[gb.Grasp, gb.Grasp, np.ndarray, gb.Solution]:
    flask = gb.scenarios.whirling_flask("linear")
    grasp, w = flask.grasp, flask.trajectory(3)[1][1]
    other = gb.Grasp.from_arrays([c.position for c in grasp.contacts],
                                 [c.normal for c in grasp.contacts],
                                 [model_type(0.5, 0.2)] * grasp.m)
    return grasp, other, w, gb.compile(grasp, "polar_lp", "fast", J=6, K=1).solve(w)


@pytest.mark.parametrize("model_type", [_Stricter, _NanCone])
def test_a_plugin_contact_model_is_verified_by_its_own_cone(model_type):
    grasp, strict, w, sol = _flask_with(model_type)
    assert model_type(0.5, 0.2).compiled_cone() is None  # its cone_violation is its own
    verifier = Verifier(strict)
    assert isinstance(verifier, OwnConeVerifier) and type(Verifier(grasp)) is Verifier
    assert verifier.own_cones and not Verifier(grasp).own_cones
    assert Verifier(grasp).accepts(w, sol.forces)
    ok, _, _, cone = verifier.check_one(w, sol.forces)
    assert not ok and cone > gb.Tolerances().cone  # NaN counts as an infinite violation
    many = verifier.check_many(np.array([w, w]), np.array([sol.forces, sol.forces]))
    assert not many.ok.any() and "exact-cone violation" in verifier.reasons(many, 0)[0]
    check = gb.verify_forces(strict, w, sol.forces)
    assert not check.ok and "exact-cone violation" in check.reasons[0]
    flat = np.concatenate((sol.coefficients, sol.forces.ravel()))
    before = flat.copy()
    assert not verifier.check_and_scale(w, flat, len(sol.coefficients), 4.0)[0]
    np.testing.assert_array_equal(flat, before)  # rejected: left in the backend's units
    assert Verifier(grasp).check_and_scale(w, flat, len(sol.coefficients), 4.0)[0]
    np.testing.assert_array_equal(flat, 4.0 * before)


def test_a_subclass_that_keeps_the_cone_keeps_the_compiled_cone():
    grasp, renamed, w, sol = _flask_with(_Renamed)
    assert _Renamed(0.5, 0.2).compiled_cone() == SOFT.compiled_cone()
    assert not Verifier(renamed).own_cones
    assert Verifier(renamed).check_one(w, sol.forces) == Verifier(grasp).check_one(w, sol.forces)


@pytest.mark.parametrize("model", [*_MIXED, *NO_SPIN], ids=lambda m: m.label)
def test_the_compiled_cone_is_the_models_own(model):
    rng = np.random.default_rng(7)
    forces = rng.normal(size=(200, 4)) * rng.uniform(0.0, 3.0, size=(200, 1))
    forces[::5, 3] = 0.0  # no spin: the mu_s = 0 models accept these
    want = model.cone_violation(forces)
    kernel = compiled_kernel()
    family, mu, mu_s = model.compiled_cone()
    got = [kernel.cone_violation(family, mu, mu_s, *f) for f in forces.tolist()]
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)
    floats = [cone_violation_floats(model, *f) for f in forces.tolist()]
    np.testing.assert_array_equal(got, floats)  # the same formula on floats, to the bit


def test_a_cone_family_the_kernel_does_not_know_is_never_accepted():
    kernel = compiled_kernel()
    unknown = max(FAMILIES) + 1.0
    assert kernel.cone_violation(unknown, 0.5, 0.2, 1.0, 0.0, 0.0, 0.0) == np.inf
    assert kernel.cone_violation(layout.OWN_CONE, 0.5, 0.2, -1.0, 9.0, 0.0, 0.0) == 0.0


def test_the_kernel_reads_the_grasp_where_the_packing_side_writes_it():
    kernel = compiled_kernel()
    assert kernel.compiled_fingerprint() == layout.FINGERPRINT  # its cache is of this layout
    finger = gb.SoftFinger(0.4, 0.3, "elliptical")
    grasp = gb.Grasp.from_arrays([[1.0, 0, 0], [-1.0, 0, 0], [0, 2.0, 0]],
                                 [[-1.0, 0, 0], [1.0, 0, 0], [0, -1.0, 0]],
                                 [gb.Frictionless(), _Stricter(0.5, 0.2), finger])
    tol = gb.Tolerances(residual=1e-5, cone=2e-6, coefficient=3e-8)
    verifier = Verifier(grasp, tol)
    packed = verifier.packed
    assert packed.size == layout.HEADER + layout.CONTACT_WIDTH * 3
    assert (packed[layout.TOL_RESIDUAL], packed[layout.TOL_CONE],
            packed[layout.TOL_COEFFICIENT]) == (1e-5, 2e-6, 3e-8)
    assert packed[layout.COUNT] == 3 and packed[layout.LENGTH] == verifier.length
    np.testing.assert_array_equal(packed[layout.CENTER : layout.CENTER + 3], verifier.center)
    assert packed[layout.ROUND_OFF] == ROUND_OFF_ULPS * np.finfo(float).eps
    rows = packed[layout.HEADER :].reshape(3, layout.CONTACT_WIDTH)
    assert rows[1, layout.CONE_FAMILY] == layout.OWN_CONE  # the plugin's: its own cone
    assert tuple(rows[2, [layout.CONE_FAMILY, layout.CONE_MU, layout.CONE_MU_S]]) \
        == finger.compiled_cone()
    np.testing.assert_array_equal(rows[:, layout.RADIUS], verifier.radius)
    np.testing.assert_array_equal(rows[:, layout.CONTACT_MATRIX :].reshape(3, 6, 4),
                                  verifier.stack)


@pytest.mark.parametrize(("formulation", "backend"), [("polar_lp", "fast"),
                                                      ("primal_lp", "highs")])
@pytest.mark.parametrize("model_type", [_Stricter, _NanCone])
def test_solve_and_solve_many_reject_what_a_plugin_models_own_cone_rejects(
        model_type, formulation, backend):
    # the single path used the parent's float cone for a subclass that redefined only
    # cone_violation (and took a NaN cone for 0): solve found what solve_many rejected
    _, strict, w, _ = _flask_with(model_type)
    problem = gb.compile(strict, formulation, backend, J=6, K=1)
    for sol in (problem.solve(w), problem.solve_many(np.array([w, 2 * w]))[1]):
        assert not sol.found and sol.status is gb.Status.VERIFICATION_FAILED, sol.status
        assert "exact-cone violation" in sol.message


@pytest.mark.parametrize("model_type", [gb.SoftFinger, _Stricter])
def test_a_verifier_copies_and_pickles_with_its_verdicts(model_type):
    import copy
    import pickle

    _, grasp, w, sol = _flask_with(model_type)
    verifier = Verifier(grasp)
    want = verifier.check_one(w, sol.forces)
    for other in (copy.deepcopy(verifier), pickle.loads(pickle.dumps(verifier))):
        assert type(other) is type(verifier)
        assert other.check_one(w, sol.forces) == want
    assert want[0] is (model_type is gb.SoftFinger)
