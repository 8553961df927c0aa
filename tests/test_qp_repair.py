"""The repair of a failed OSQP polish: the norm2 QP solved exactly on an active-set guess."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import gripbench as gb
from gripbench.errors import InputError
from gripbench.programs.qp_repair import ActiveSetRepair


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


def test_from_every_facet_the_repair_is_the_exact_optimum(flask_qp):
    # x = 0 leaves every facet's slack at 0: all facets are in the working set, so the
    # least-distance problem is the whole QP; Clarabel solves the same QP independently.
    _, wrenches, reference, kept = flask_qp
    repair = ActiveSetRepair(kept.qp)
    for w in wrenches[::6]:
        x = repair.solve(w, np.zeros(kept.qp.n), None)
        assert x is not None
        forces = kept.qp.forces(x)
        ref = reference.solve(w)
        assert np.abs(forces - ref.forces).max() < 1e-6 * np.abs(ref.forces).max()
        assert (kept.qp.A_cone @ x).max() < 1e-9 * np.abs(x).max()
        assert np.allclose(kept.qp.A_eq @ x, kept.qp.equilibrium_rhs(w), atol=1e-10)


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
    out = ActiveSetRepair(kept.qp).solve(w, x, duals)
    if out is not None:
        assert np.abs(out - best).max() < 1e-6 * np.abs(best).max()


def test_a_wrench_no_forces_balance_is_not_repaired():
    # One soft finger pushing up (+z) cannot hold an object pushed up: HiGHS finds the QP
    # infeasible and the repair gives up instead of returning forces.
    grasp = gb.Grasp([gb.Contact([0, 0, 0], [0, 0, 1],
                                  model=gb.SoftFinger(0.5, 0.1, "elliptical"))])
    kept = gb.compile(grasp, "qp", "osqp", J=8, K=2)
    w = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    assert kept.qp.infeasible(w)
    assert ActiveSetRepair(kept.qp).solve(w, np.zeros(kept.qp.n), None) is None
    assert kept.solve(w).status is gb.Status.UNBALANCEABLE


@pytest.mark.parametrize("backend", ["osqp", "qpsolvers"])
def test_at_osqp_accuracy_failed_polishes_are_repaired_to_the_optimum(backend):
    # Along the flask at eps 1e-3 OSQP's polish fails on some wrenches (a degenerate vertex):
    # those are repaired, not solved again, and every answer equals Clarabel's up to
    # round-off where repaired, within OSQP's accuracy where polished.
    flask = gb.scenarios.whirling_flask("elliptical")
    _, wrenches = flask.trajectory(n_points=60)
    acc = gb.programs.qp_osqp.accuracy_settings()
    options = {"settings": acc} if backend == "osqp" else {"solver": "osqp",
                                                           "solver_options": acc}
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
