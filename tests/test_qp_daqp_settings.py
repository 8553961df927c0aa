"""qp/daqp at the edges of its settings and of the problem's conditioning, against Clarabel.

Hostile cases: DAQP settings that change what its answer means, and contact models whose
spin moments span many orders of magnitude more than the forces. Each compares the kept
DAQP model with qp/qpsolvers on Clarabel at tight tolerances (the reference).
"""

from __future__ import annotations

import numpy as np
import pytest

import gripbench as gb

TIGHT_CLARABEL = {"solver": "clarabel", "solver_options": {
    "tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12, "tol_feas": 1e-11}}
SQRT3 = float(np.sqrt(3.0))


@pytest.fixture(scope="module")
def flask_trajectory():
    flask = gb.scenarios.whirling_flask("elliptical")
    _, wrenches = flask.trajectory(n_points=6)
    return flask.grasp, wrenches


def test_a_dual_tolerance_that_accepts_any_multiplier_gives_no_wrong_optimum(
        flask_trajectory):
    grasp, wrenches = flask_trajectory
    ref = gb.compile(grasp, "qp", "qpsolvers", **TIGHT_CLARABEL).solve_many(wrenches)
    # a dual tolerance so loose that DAQP never drops a constraint kept the hot-started
    # working set: feasible forces 27 % off the optimum, reported optimal; now refused
    for key, value in (("dual_tol", 1e300), ("primal_tol", 1.0), ("dual_tol", -1e-9)):
        with pytest.raises(gb.InputError, match=f"{key}.*not optimal"):
            gb.compile(grasp, "qp", "daqp", settings={key: value})
    daqp = gb.compile(grasp, "qp", "daqp", settings={"dual_tol": 1e-3})  # the loosest
    for sol, want in zip([daqp.solve(w) for w in wrenches], ref):
        assert want.found
        if sol.found:  # a failure is honest; a found answer must be the optimum
            np.testing.assert_allclose(sol.forces, want.forces, rtol=0,
                                       atol=1e-6 * np.abs(want.forces).max())


@pytest.mark.slow
def test_a_spin_friction_far_above_the_grasp_size_is_still_solved():
    grasp = gb.Grasp.from_arrays(
        [(1, 0, 0), (-0.5, SQRT3 / 2, 0), (-0.5, -SQRT3 / 2, 0)],
        [(-1, 0, 0), (0.5, -SQRT3 / 2, 0), (0.5, SQRT3 / 2, 0)],
        gb.SoftFinger(0.5, 1e6, model="elliptical"))
    wrenches = np.random.default_rng(3).normal(size=(8, 6))
    ref = gb.compile(grasp, "qp", "qpsolvers", **TIGHT_CLARABEL).solve_many(wrenches)
    assert all(s.found for s in ref)
    # mu_s 1e6 times the grasp's size: the Hessian spans 12 orders of magnitude and DAQP
    # stops at its iteration limit on every wrench; the Clarabel fallback solves them
    sols = gb.compile(grasp, "qp", "daqp").solve_many(wrenches)
    assert all(s.found for s in sols), sols[0].message
    for sol, want in zip(sols, ref):
        assert sol.objective == pytest.approx(want.objective, rel=1e-7)
    assert all(s.extras["fallback"] and s.solver == "daqp+clarabel" for s in sols)
    assert all(0 < s.solver_time <= s.solve_time for s in sols)
    bare = gb.compile(grasp, "qp", "daqp", fallback=False).solve_many(wrenches)
    assert not any(s.found for s in bare)  # DAQP alone: honest failures
    assert {s.status for s in bare} == {gb.Status.SOLVER_FAILED}


def test_a_spin_friction_1e5_times_the_grasp_size_is_solved():
    # the neighbour of the case above that holds: DAQP solves it, as Clarabel does
    grasp = gb.Grasp.from_arrays(
        [(1, 0, 0), (-0.5, SQRT3 / 2, 0), (-0.5, -SQRT3 / 2, 0)],
        [(-1, 0, 0), (0.5, -SQRT3 / 2, 0), (0.5, SQRT3 / 2, 0)],
        gb.SoftFinger(0.5, 1e5, model="elliptical"))
    wrenches = np.random.default_rng(3).normal(size=(8, 6))
    ref = gb.compile(grasp, "qp", "qpsolvers", **TIGHT_CLARABEL).solve_many(wrenches)
    sols = gb.compile(grasp, "qp", "daqp").solve_many(wrenches)
    assert all(s.found for s in sols) and all(s.found for s in ref)
    for sol, want in zip(sols, ref):
        assert sol.objective == pytest.approx(want.objective, rel=1e-7)


def _shrunk(grasp: gb.Grasp, factor: float) -> gb.Grasp:
    """Return ``grasp`` with its positions and its spin coefficients ``mu_s`` times ``factor``."""
    models = [gb.SoftFinger(c.model.mu, c.model.mu_s * factor, model=c.model.friction)
              for c in grasp.contacts]
    return gb.Grasp.from_arrays([np.asarray(c.position) * factor for c in grasp.contacts],
                                [c.normal for c in grasp.contacts], models,
                                tangents=[c.tangent for c in grasp.contacts])


@pytest.mark.parametrize(("factor", "spin_scale"), [(1.0, 1e5), (1e-5, 1.0), (1e-5, 2.0)])
def test_a_spin_weight_near_1e_minus_6_is_solved(flask_trajectory, factor, spin_scale):
    """The spin moment's weight ``mu_s / spin_scale`` near 1e-6 (DAQP's singularity band).

    With DAQP's own singularity tolerance (3.7e-11) the kept model called most of these
    wrenches infeasible, or cycled, on the flask at ``spin_scale=1e5`` and on the flask
    shrunk to 1e-5 of its size (at ``spin_scale=1``); Clarabel solves them all.
    """
    grasp, _ = flask_trajectory
    grasp = _shrunk(grasp, factor)
    wrenches = np.random.default_rng(3).normal(size=(30, 6))
    wrenches[:, 3:] *= 30.0 * factor  # torques of a grasp of the flask's size (mm) shrunk
    ref = gb.compile(grasp, "qp", "qpsolvers", spin_scale=spin_scale,
                     **TIGHT_CLARABEL).solve_many(wrenches)
    assert all(s.found for s in ref)
    daqp = gb.compile(grasp, "qp", "daqp", spin_scale=spin_scale)
    for sols in (daqp.solve_many(wrenches), [daqp.solve(w) for w in wrenches]):
        assert all(s.found for s in sols), next(s.message for s in sols if not s.found)
        for sol, want in zip(sols, ref):
            assert sol.objective == pytest.approx(want.objective, rel=1e-7)
