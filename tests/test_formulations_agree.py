"""Cross-formulation properties: LP, exact SOCP (two backends) and QP on the same grasps."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import gripbench as gb

REL = 1e-6


def totals(solutions) -> np.ndarray:
    assert all(s.found for s in solutions), [s.message for s in solutions if not s.found]
    return np.array([s.total_normal_force for s in solutions])


@pytest.fixture(scope="module", params=["linear", "elliptical"])
def flask(request):
    return gb.scenarios.whirling_flask(model=request.param)


def test_cvxpy_and_clarabel_agree_on_the_flask(flask):
    _, wrenches = flask.trajectory(n_points=60)
    direct = totals(gb.compile(flask.grasp, "socp", "clarabel").solve_many(wrenches))
    modelled = totals(gb.compile(flask.grasp, "socp", "cvxpy").solve_many(wrenches))
    np.testing.assert_allclose(modelled, direct, rtol=REL)


@pytest.mark.parametrize("seed", range(6))
def test_cvxpy_and_clarabel_agree_on_random_grasps(random_fc_grasp, random_wrenches, seed):
    grasp = random_fc_grasp(seed, m=int(3 + seed % 3))
    wrenches = random_wrenches(seed, 6, torque_scale=50.0)
    direct = gb.compile(grasp, "socp", "clarabel").solve_many(wrenches)
    modelled = gb.compile(grasp, "socp", "cvxpy").solve_many(wrenches)
    np.testing.assert_allclose(totals(modelled), totals(direct), rtol=REL)


@pytest.mark.parametrize(
    ("model", "J", "K"), [("linear", 10, 1), ("elliptical", 10, 1), ("elliptical", 8, 3)]
)
def test_lp_never_below_exact_on_the_flask(model, J, K):
    # The polyhedral cones are inscribed in the exact ones (same model, linear vs linear,
    # elliptical vs elliptical): the LP optimum can only be larger.
    flask = gb.scenarios.whirling_flask(model=model)
    _, wrenches = flask.trajectory(n_points=300)
    exact = totals(gb.compile(flask.grasp, "socp").solve_many(wrenches))
    lp = totals(gb.compile(flask.grasp, "primal_lp", J=J, K=K).solve_many(wrenches))
    assert np.all(lp >= exact * (1 - REL))
    assert np.max(lp / exact) < 1.1  # and not absurdly above it


@pytest.mark.parametrize("seed", range(8))
def test_lp_never_below_exact_on_random_grasps(random_fc_grasp, random_wrenches, seed):
    grasp = random_fc_grasp(1000 + seed, m=int(3 + seed % 3))
    wrenches = random_wrenches(seed, 8, torque_scale=50.0)
    exact = totals(gb.compile(grasp, "socp").solve_many(wrenches))
    for J, K in [(6, 1), (12, 2)]:
        lp = totals(gb.compile(grasp, "primal_lp", J=J, K=K).solve_many(wrenches))
        assert np.all(lp >= exact * (1 - REL))


def test_refining_the_linearization_approaches_the_exact_optimum():
    flask = gb.scenarios.whirling_flask(model="elliptical")
    _, wrenches = flask.trajectory(n_points=20)
    exact = totals(gb.compile(flask.grasp, "socp").solve_many(wrenches))
    gaps = [
        np.max(totals(gb.compile(flask.grasp, "primal_lp", J=J, K=K).solve_many(wrenches))
               / exact - 1)
        for J, K in [(6, 1), (12, 2), (48, 8)]
    ]
    assert gaps[0] > gaps[1] > gaps[2] >= -REL
    assert gaps[2] < 5e-3


@pytest.mark.parametrize("formulation", ["primal_lp", "qp"])
def test_linearized_forces_lie_in_the_exact_cones(flask, formulation):
    _, wrenches = flask.trajectory(n_points=30)
    for sol in gb.compile(flask.grasp, formulation, J=10, K=1).solve_many(wrenches):
        assert sol.found
        viol = flask.grasp.cone_violations(sol.forces)
        assert viol.max() <= 1e-6 * sol.total_normal_force


@pytest.mark.parametrize("seed", range(4))
def test_mixed_contact_grasps_solve_in_all_four_formulations(
    random_fc_grasp, random_wrenches, seed,
):
    grasp = random_fc_grasp(2000 + seed, m=5)
    wrenches = random_wrenches(seed, 5, torque_scale=50.0)
    J, K = 8, 2
    results = {
        "polar_lp": gb.compile(grasp, "polar_lp", J=J, K=K).solve_many(wrenches),
        "primal_lp": gb.compile(grasp, "primal_lp", J=J, K=K).solve_many(wrenches),
        "socp/clarabel": gb.compile(grasp, "socp", "clarabel").solve_many(wrenches),
        "socp/cvxpy": gb.compile(grasp, "socp", "cvxpy").solve_many(wrenches),
        "qp": gb.compile(grasp, "qp", J=J, K=K).solve_many(wrenches),
    }
    tot = {name: totals(sols) for name, sols in results.items()}
    np.testing.assert_allclose(tot["polar_lp"], tot["primal_lp"], rtol=REL)
    np.testing.assert_allclose(tot["socp/cvxpy"], tot["socp/clarabel"], rtol=REL)
    assert np.all(tot["primal_lp"] >= tot["socp/clarabel"] * (1 - REL))
    assert np.all(tot["qp"] >= tot["primal_lp"] * (1 - REL))


OUTSIDE = [
    pytest.param(gb.Frictionless(), [0, 1.0, 0, 0, 0, 0], id="frictionless-side"),
    pytest.param(gb.HardFinger(0.5), [0, 0, 0, 2.0, 0, 0], id="hard-axis-twist"),
    pytest.param(gb.SoftFinger(0.5, 0.0, "elliptical"), [0, 0, 0, 1.0, 0, 0],
                 id="soft-no-spin-twist"),
]


@pytest.mark.parametrize(("model", "w"), OUTSIDE)
def test_wrench_outside_the_exact_cone_is_unbalanceable_everywhere(antipodal, model, w):
    grasp = antipodal(model)
    problems = [
        gb.compile(grasp, "polar_lp", require_force_closure=False),
        gb.compile(grasp, "primal_lp"),
        gb.compile(grasp, "socp", "clarabel"),
        gb.compile(grasp, "socp", "cvxpy"),
        gb.compile(grasp, "qp"),
    ]
    for problem in problems:
        sol = problem.solve(w)
        assert not sol.found, problem
        assert sol.status is gb.Status.UNBALANCEABLE, (problem, sol.backend_status)
        assert sol.forces is None
    with pytest.raises(gb.NotForceClosureError):
        gb.compile(grasp, "polar_lp")


def test_inside_the_exact_cone_but_outside_the_polyhedral_one():
    # One hard finger: the only balancing force is f itself. Put its tangential part at
    # 0.95 mu in the middle of a hexagon edge (where the hexagon reaches mu cos(30 deg)).
    mu, J = 0.5, 6
    grasp = gb.Grasp([gb.Contact([0, 0, 0], [0, 0, 1], [1, 0, 0], model=gb.HardFinger(mu))])
    ang = np.pi / J
    f = np.array([1.0, 0.95 * mu * np.cos(ang), 0.95 * mu * np.sin(ang), 0.0])
    w = -grasp.wrench(f[None, :])
    exact = gb.solve(grasp, w, "socp")
    assert exact.found
    np.testing.assert_allclose(exact.forces[0], f, atol=1e-7)
    for formulation in ("primal_lp", "qp"):
        sol = gb.solve(grasp, w, formulation, J=J, K=1)
        assert sol.status is gb.Status.UNBALANCEABLE


@settings(max_examples=25, deadline=None)
@given(F=st.floats(0.1, 50.0), theta=st.floats(0.0, 2 * np.pi), mu=st.floats(0.1, 1.2),
       J=st.integers(3, 16))
def test_lp_on_antipodal_squeeze_matches_the_polygon_closed_form(antipodal, F, theta, mu, J):
    # Each finger carries half the tangential force in direction phi of its (o, t) frame;
    # the inscribed J-gon reaches mu cos(pi/J) / cos(delta) there, delta the angle to the
    # middle of its edge. The two fingers see mirrored angles (the J-gon is symmetric).
    grasp = antipodal(gb.HardFinger(mu))
    w = np.array([0.0, F * np.sin(theta), F * np.cos(theta), 0, 0, 0])
    phi = np.arctan2(F * np.sin(theta) / 2, -F * np.cos(theta) / 2)  # finger 1: o = z, t = -y
    step = 2 * np.pi / J
    delta = np.mod(phi, step) - step / 2
    expected = F * np.cos(delta) / (mu * np.cos(np.pi / J))
    lp = gb.solve(grasp, w, "primal_lp", J=J, K=1)
    exact = gb.solve(grasp, w, "socp")
    assert lp.total_normal_force == pytest.approx(expected, rel=1e-6)
    assert exact.total_normal_force == pytest.approx(F / mu, rel=1e-6)
