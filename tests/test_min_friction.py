"""min_friction and min_force against closed forms and independent references."""

from __future__ import annotations

import math

import numpy as np
import pytest

import gripbench as gb
from gripbench.analysis.min_friction import friction_scaled, min_force, min_friction
from gripbench.analysis.quality import wrench_scaling


def _two(theta: float, model: gb.ContactModel, layout: str, d: float = 1.0) -> gb.Grasp:
    """Two contacts at (-d, 0, 0) and (d, 0, 0), normals at angle theta from the line."""
    c, s = math.cos(theta), math.sin(theta)
    n1 = (c, s, 0.0)
    n2 = {"V": (-c, s, 0.0), "Z": (-c, -s, 0.0), "skew": (-c, 0.0, s)}[layout]
    return gb.Grasp([gb.Contact((-d, 0, 0), n1, model=model),
                     gb.Contact((d, 0, 0), n2, model=model)])


def _contains(result, value: float, rel: float = 1e-6) -> bool:
    return result.lower <= value * (1 + rel) and result.upper >= value * (1 - rel)


@pytest.mark.parametrize("layout", ["V", "Z"])
@pytest.mark.parametrize("friction", ["elliptical", "linear"])
@pytest.mark.parametrize("mu_s", [0.3, 0.01])
@pytest.mark.parametrize("theta", [0.2, 0.6])
def test_two_coplanar_soft_fingers_need_tan_theta(layout, friction, mu_s, theta):
    """Coplanar normals and line: mu > tan(theta) exactly, whatever mu_s.

    The spin moments cannot help (torques about the plane's normal come only from the
    forces), so the grasp holds exactly when the force along the line is inside both cones.
    """
    mu = 0.5
    grasp = _two(theta, gb.SoftFinger(mu, mu_s, friction), layout)
    result = min_friction(grasp)
    assert result.method == "bisection"
    assert _contains(result, math.tan(theta) / mu)
    assert (result.upper - result.lower) <= 1e-6 * result.upper
    lin = min_friction(grasp, exact=False, J=8, K=2)
    assert lin.lower >= result.lower * (1 - 1e-6)  # the inscribed cones need more


def test_skewed_soft_fingers_hold_below_tan_theta_thanks_to_their_spin_moments():
    """Normals tilted out of a common plane: less than tan(theta), back to it as mu_s -> 0.

    A force off the line balances its torque with the two spin moments, and lowers the
    friction needed below tan(theta). The elliptical cone charges a small spin moment
    second-order, so it always helps.
    """
    theta = 0.6
    values = {}
    for mu_s in (0.5, 0.05, 1e-5):
        values[mu_s] = min_friction(_two(theta, gb.SoftFinger(1.0, mu_s, "elliptical"), "skew"))
    assert values[0.5].upper < math.tan(theta) * (1 - 1e-3)
    assert values[0.5].upper < values[0.05].lower
    assert _contains(values[1e-5], math.tan(theta), rel=1e-4)


@pytest.mark.parametrize("mu", [0.1, 1.0, 1e6])
def test_two_hard_fingers_are_never_force_closure_in_3d(mu):
    grasp = _two(0.0, gb.HardFinger(mu), "V")
    result = min_friction(grasp)
    assert math.isinf(result.value) and math.isinf(result.lower) and math.isinf(result.upper)
    assert "never force-closure" in result.method and "rank 5" in result.method
    assert not gb.force_closure(friction_scaled(grasp, 1e6), exact=True)
    q = gb.grasp_quality(grasp, "min_friction", exact=True)
    assert math.isinf(q.value) and q.metric == "min_friction"


def test_contacts_that_cannot_balance_at_any_friction_are_infinite():
    """Three soft fingers all pushing down from above: full rank, but no balance."""
    model = gb.SoftFinger(1.0, 0.1, "elliptical")
    grasp = gb.Grasp([gb.Contact((x, y, 1.0), (0, 0, -1), model=model)
                      for x, y in ((1, 0), (-0.5, 0.8), (-0.5, -0.8))])
    result = min_friction(grasp)
    assert math.isinf(result.value) and "infinite friction" in result.method


def test_a_grasp_whose_normal_forces_balance_alone_needs_no_friction():
    grasp = gb.scenarios.whirling_flask("elliptical").grasp
    result = min_friction(grasp)
    assert result.value == 0.0 and result.upper == 0.0
    assert gb.force_closure(friction_scaled(grasp, 1e-4), exact=True)


def _random_grasp(seed: int) -> gb.Grasp:
    rng = np.random.default_rng(seed)
    contacts = []
    for _ in range(4):
        p = rng.normal(size=3)
        p /= np.linalg.norm(p)
        n = -p + 0.6 * rng.normal(size=3)
        n /= np.linalg.norm(n)
        contacts.append(gb.Contact(p, n, model=gb.SoftFinger(0.3, 0.05, "elliptical")))
    return gb.Grasp(contacts)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_force_closure_is_monotone_in_the_scale_and_the_scale_is_homogeneous(seed):
    grasp = _random_grasp(seed)
    result = min_friction(grasp, tol=1e-4)
    assert 0 < result.value < math.inf, result.method  # these seeds need some friction
    for s in np.geomspace(result.lower / 4, result.lower * (1 - 1e-3), 4):
        assert not gb.force_closure(friction_scaled(grasp, s), exact=True)
    for s in np.geomspace(result.upper * (1 + 1e-3), result.upper * 8, 4):
        assert gb.force_closure(friction_scaled(grasp, s), exact=True)
    doubled = min_friction(friction_scaled(grasp, 2.0), tol=1e-4)
    assert _contains(doubled, result.value / 2.0, rel=2e-4)


def test_grasp_quality_dispatches_both_metrics():
    grasp = _two(0.4, gb.SoftFinger(0.5, 0.1, "elliptical"), "V")
    exact = gb.grasp_quality(grasp, "min_friction", exact=True)
    assert exact.metric == "min_friction" and exact.exact
    assert _contains(exact, math.tan(0.4) / 0.5)
    lin = gb.grasp_quality(grasp, "min_friction", J=8, K=2)
    assert not lin.exact and lin.lower >= exact.lower * (1 - 1e-6)
    with pytest.raises(gb.InputError, match="no w_ext"):
        gb.grasp_quality(grasp, "min_friction", w_ext=np.zeros(6))
    with pytest.raises(gb.InputError, match="needs w_ext"):
        gb.grasp_quality(grasp, "min_force")


def test_min_force_is_dfd_exact_and_linearized():
    scenario = gb.scenarios.whirling_flask("elliptical")
    w = scenario.external_wrench(0.7)
    exact = gb.grasp_quality(scenario.grasp, "min_force", w_ext=w, exact=True)
    sol = gb.solve(scenario.grasp, w, "socp", "cvxpy")  # a second SOCP backend
    assert exact.value == pytest.approx(sol.total_normal_force, rel=1e-6)
    assert exact.lower == exact.value == exact.upper
    lin = gb.grasp_quality(scenario.grasp, "min_force", w_ext=w, J=10, K=2)
    polar = gb.solve(scenario.grasp, w, "polar_lp", J=10, K=2)  # the paper's DFD
    assert lin.value == pytest.approx(polar.total_normal_force, rel=1e-6)
    assert lin.value >= exact.value * (1 - 1e-9)


def test_min_force_of_a_torque_two_hard_fingers_cannot_resist_is_infinite():
    grasp = _two(0.0, gb.HardFinger(0.5), "V")
    result = min_force(grasp, [0, 0, 0, 1.0, 0, 0])
    assert math.isinf(result.value) and result.method == "unbalanceable"


@pytest.mark.slow
def test_the_worst_unit_wrench_needs_one_over_epsilon():
    """The least force for the weakest unit wrench is 1 / epsilon; no unit wrench needs more.

    GraspIt's epsilon (L1) is the radius of the wrench ball that unit total normal force
    resists.
    """
    scenario = gb.scenarios.whirling_flask("elliptical")
    grasp, L = scenario.grasp, 50.0
    q = gb.grasp_quality(grasp, "epsilon", exact=True, torque_scale=L, tol=1e-3)
    M_inv = np.linalg.inv(wrench_scaling(L))
    u = np.array(q.direction)
    worst = min_force(grasp, -(M_inv @ u)).value  # the fingers supply M^-1 u
    assert 1.0 / q.upper * (1 - 1e-6) <= worst <= 1.0 / q.lower * (1 + 1e-6)
    rng = np.random.default_rng(0)
    for _ in range(5):
        v = rng.normal(size=6)
        v /= np.linalg.norm(v)
        assert min_force(grasp, -(M_inv @ v)).value <= 1.0 / q.lower * (1 + 1e-6)


def test_options_a_metric_does_not_use_are_refused_not_ignored():
    """w_ext is min_force's only; center and torque_scale belong to the epsilons."""
    grasp = _two(0.4, gb.SoftFinger(0.5, 0.1, "elliptical"), "V")
    w = np.array([0.0, 0.0, -1.0, 0.0, 0.0, 0.0])
    with pytest.raises(gb.InputError, match="w_ext"):
        gb.grasp_quality(grasp, "epsilon", w_ext=w)
    for metric, extra in (("min_force", {"w_ext": w}), ("min_friction", {})):
        with pytest.raises(gb.InputError, match="center"):
            gb.grasp_quality(grasp, metric, center=(0, 0, 1), **extra)
        with pytest.raises(gb.InputError, match="torque_scale"):
            gb.grasp_quality(grasp, metric, torque_scale=2.0, **extra)


def _my_closure_margin(grasp: gb.Grasp, s: float) -> float:
    """Return an independent exact force-closure margin at friction scale ``s``.

    cvxpy on cones written here: max t with f_i - t e_n in C_i(s), G f = 0, sum f_n = 1;
    positive exactly when the grasp, friction scaled by s, is force-closure.
    """
    import cvxpy as cp

    F, t = cp.Variable((grasp.m, 4)), cp.Variable()
    cons, total = [cp.sum(F[:, 0]) == 1], 0
    for i, c in enumerate(grasp.contacts):
        n, o = c.normal, c.tangent
        b, r = np.cross(n, o), c.position
        G = np.vstack([np.column_stack([n, o, b, np.zeros(3)]),
                       np.column_stack([np.cross(r, n), np.cross(r, o), np.cross(r, b), n])])
        total = total + G @ F[i]
        g, md = F[i] - cp.hstack([t, 0, 0, 0]), c.model
        if isinstance(md, gb.HardFinger):
            cons += [cp.norm(g[1:3]) <= s * md.mu * g[0], F[i, 3] == 0]
        elif md.model == "elliptical":
            cons.append(cp.norm(cp.hstack([g[1:3] / (s * md.mu), g[3] / (s * md.mu_s)])) <= g[0])
        else:
            cons.append(cp.norm(g[1:3]) / (s * md.mu) + cp.abs(g[3]) / (s * md.mu_s) <= g[0])
    problem = cp.Problem(cp.Maximize(t), [*cons, total == 0])
    problem.solve(solver="CLARABEL")
    assert problem.status == "optimal", problem.status
    return float(t.value) * grasp.m


@pytest.mark.parametrize("seed", [4, 5, 6])
def test_the_bracket_holds_against_an_independent_exact_test(seed):
    """The bracket holds against conic cones written independently.

    Mixed contact models, a grasp far from the origin in mm: just below ``lower`` the
    independent model says not closed, just above ``upper`` it says closed.
    """
    rng = np.random.default_rng(seed)
    models = [gb.HardFinger(0.6), gb.SoftFinger(0.4, 3.0, "linear"),
              gb.SoftFinger(0.8, 5.0, "elliptical"), gb.SoftFinger(0.5, 2.0, "elliptical")]
    contacts = []
    for model in models:
        p = rng.normal(size=3)
        p /= np.linalg.norm(p)
        n = -p + 0.6 * rng.normal(size=3)
        contacts.append(gb.Contact(50.0 * p + [300.0, -200.0, 100.0], n / np.linalg.norm(n),
                                   model=model))
    grasp = gb.Grasp(contacts)
    result = min_friction(grasp, tol=1e-5)
    assert 0 < result.lower <= result.upper < math.inf, result.method
    assert _my_closure_margin(grasp, result.lower * (1 - 1e-4)) < 0
    assert _my_closure_margin(grasp, result.upper * (1 + 1e-4)) > 0
