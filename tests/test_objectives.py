"""Objectives (sum_normal, max_normal, norm2) across formulations: closed forms, bounds, errors."""

from __future__ import annotations

import numpy as np
import pytest

import gripbench as gb
from gripbench.programs.objectives import objective_value

EXACT = [("socp", "clarabel"), ("socp", "cvxpy")]
# (linearized formulation, backend, objective): each must never beat the exact optimum
LINEARIZED = [
    ("primal_lp", "highs", "sum_normal"),
    ("primal_lp", "highs", "max_normal"),
    ("qp", "qpsolvers", "norm2"),
]


def _squeeze(F: float = 2.0) -> np.ndarray:
    return np.array([0.0, 0.0, F, 0.0, 0.0, 0.0])  # along the contacts' common tangent o


@pytest.mark.parametrize("form,backend", [*EXACT, ("primal_lp", "highs")])
def test_antipodal_squeeze_max_normal_is_half_the_sum(form, backend, antipodal):
    # Two hard fingers, a force F along their tangent: each carries F/2 at f_n = F/(2 mu).
    mu, F = 0.5, 2.0
    grasp = antipodal(gb.HardFinger(mu))
    total = gb.solve(grasp, _squeeze(F), form, backend, J=4, objective="sum_normal")
    peak = gb.solve(grasp, _squeeze(F), form, backend, J=4, objective="max_normal")
    assert total.found and peak.found, (total.message, peak.message)
    assert total.objective == pytest.approx(F / mu, rel=1e-6)
    assert peak.objective == pytest.approx(F / (2 * mu), rel=1e-6)
    assert peak.objective == pytest.approx(total.objective / 2, rel=1e-6)
    assert peak.objective == pytest.approx(peak.forces[:, 0].max(), rel=1e-12)


@pytest.mark.parametrize("form,backend", [*EXACT, ("qp", "qpsolvers")])
def test_symmetric_squeeze_norm2_closed_form(form, backend, antipodal):
    # min 2 (f_n^2 + (F/2)^2) with F/2 <= mu f_n: f_n = F/(2 mu), norm2 = F^2/2 (1 + 1/mu^2).
    mu, F = 0.5, 2.0
    sol = gb.solve(antipodal(gb.HardFinger(mu)), _squeeze(F), form, backend, J=4,
                   objective="norm2")
    assert sol.found, sol.message
    assert sol.objective == pytest.approx(F**2 / 2 * (1 + 1 / mu**2), rel=1e-5)
    np.testing.assert_allclose(sol.forces[:, 0], [F / (2 * mu)] * 2, rtol=1e-4)


@pytest.mark.parametrize("backend", ["clarabel", "cvxpy"])
@pytest.mark.parametrize("spin_scale", [1.0, 0.1])
def test_norm2_spin_scale_closed_form(backend, spin_scale, antipodal):
    # Soft fingers twisted about their axis by tau: f_s = +-tau/2, f_n = tau/(2 mu_s), so
    # norm2 = 2 (tau / (2 mu_s))^2 + 2 (tau / (2 spin_scale))^2.
    mu, mu_s, tau = 0.5, 0.2, 1.0
    grasp = antipodal(gb.SoftFinger(mu, mu_s, "elliptical"))
    w = np.array([0.0, 0.0, 0.0, tau, 0.0, 0.0])
    sol = gb.solve(grasp, w, "socp", backend, objective="norm2", spin_scale=spin_scale)
    assert sol.found, sol.message
    expected = 2 * (tau / (2 * mu_s)) ** 2 + 2 * (tau / (2 * spin_scale)) ** 2
    assert sol.objective == pytest.approx(expected, rel=1e-5)
    assert sol.objective == pytest.approx(
        objective_value(sol.forces, "norm2", spin_scale), rel=1e-12
    )


@pytest.mark.parametrize("seed", range(3))
def test_linearized_never_below_exact_on_mixed_contacts(seed, random_fc_grasp,
                                                        random_wrenches):
    # Every seeded grasp mixes contact types; the inscribed cones can only cost more, and
    # the two exact backends agree within Clarabel's accuracy.
    grasp = random_fc_grasp(seed, m=4)
    wrenches = random_wrenches(seed, 3, torque_scale=50.0)
    for form, backend, objective in LINEARIZED:
        lin = gb.compile(grasp, form, backend, J=6, objective=objective).solve_many(wrenches)
        exact = [
            gb.compile(grasp, "socp", b, objective=objective).solve_many(wrenches)
            for _, b in EXACT
        ]
        for lo, ex_a, ex_b in zip(lin, *exact):
            assert lo.found and ex_a.found and ex_b.found, (lo.message, ex_a.message)
            assert ex_b.objective == pytest.approx(ex_a.objective, rel=1e-5)
            assert lo.objective >= ex_a.objective * (1 - 1e-6), (form, objective)


def test_max_normal_is_below_sum_and_above_mean(random_fc_grasp, random_wrenches):
    grasp = random_fc_grasp(7, m=4)
    for w in random_wrenches(7, 3, torque_scale=50.0):
        total = gb.solve(grasp, w, "socp", objective="sum_normal")
        peak = gb.solve(grasp, w, "socp", objective="max_normal")
        assert peak.objective <= total.forces[:, 0].max() * (1 + 1e-6)
        assert peak.objective >= total.objective / grasp.m * (1 - 1e-6)


def test_default_objective_is_the_formulations_first(antipodal):
    grasp = antipodal(gb.HardFinger(0.5))
    assert gb.compile(grasp, "polar_lp", J=4, require_force_closure=False).objective == (
        "sum_normal"
    )
    assert gb.compile(grasp, "socp").objective == "sum_normal"
    assert gb.compile(grasp, "qp", J=4).objective == "norm2"
    sol = gb.solve(grasp, _squeeze(), "socp")
    assert sol.objective == pytest.approx(sol.total_normal_force, rel=1e-12)


@pytest.mark.parametrize(
    "form,backend,objective,having",
    [
        ("polar_lp", "highs", "max_normal", ["primal_lp/highs", "socp/clarabel"]),
        ("polar_lp", "highs", "norm2", ["qp/qpsolvers", "socp/cvxpy"]),
        ("polar_lp", "fast", "norm2", ["qp/qpsolvers", "socp/clarabel"]),
        ("primal_lp", "highs", "norm2", ["qp/qpsolvers", "socp/clarabel"]),
        ("qp", "qpsolvers", "sum_normal", ["polar_lp/highs", "primal_lp/highs"]),
        ("qp", "qpsolvers", "max_normal", ["primal_lp/highs", "socp/cvxpy"]),
    ],
)
def test_missing_combination_names_the_formulations_having_it(form, backend, objective, having,
                                                              antipodal):
    grasp = antipodal(gb.HardFinger(0.5))
    with pytest.raises(gb.InputError) as info:
        gb.compile(grasp, form, backend, J=4, objective=objective)
    text = str(info.value)
    assert f"{form}/{backend} has no objective {objective!r}" in text
    for name in having:
        assert name in text


def test_unknown_objective_and_bad_spin_scale(antipodal):
    grasp = antipodal(gb.HardFinger(0.5))
    with pytest.raises(gb.UnknownNameError, match="known: sum_normal, max_normal, norm2"):
        gb.compile(grasp, "socp", objective="min_torque")
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(gb.InputError, match="spin_scale"):
            gb.compile(grasp, "socp", objective="norm2", spin_scale=bad)


SUM_NORMAL = [("polar_lp", "highs"), ("polar_lp", "fast"), ("primal_lp", "highs"),
              ("socp", "clarabel"), ("socp", "batch")]


@pytest.mark.parametrize("form,backend", SUM_NORMAL)
def test_sum_normal_objective_is_the_total_normal_force(form, backend, random_fc_grasp,
                                                        random_wrenches):
    # including the backends that build their solutions themselves (fast, batch paths)
    grasp = random_fc_grasp(3, m=4)
    problem = gb.compile(grasp, form, backend, J=6)
    first = problem.solve(random_wrenches(3, 1, torque_scale=50.0)[0])
    sols = [first, *problem.solve_many(random_wrenches(4, 3, torque_scale=50.0))]
    for sol in sols:
        assert sol.found, sol.message
        assert sol.objective == pytest.approx(sol.total_normal_force, rel=1e-12)


@pytest.mark.parametrize("backend", ["clarabel", "cvxpy"])
def test_tiny_spin_scale_is_an_input_error_not_a_false_unbalanceable(backend, antipodal):
    # spin_scale 1e-10 on a unit grasp weights f_s by 1e20 in P: Clarabel called the
    # balanceable twist below "PrimalInfeasible", i.e. found=False, status unbalanceable.
    grasp = antipodal(gb.SoftFinger(0.5, 0.2, "elliptical"))
    w = np.array([0.0, 0.0, 1.0, 0.1, 0.0, 0.0])
    assert gb.solve(grasp, w, "socp", backend, objective="sum_normal").found
    with pytest.raises(gb.InputError, match=r"spin_scale .* length scale"):
        gb.compile(grasp, "socp", backend, objective="norm2", spin_scale=1e-10)
    sol = gb.solve(grasp, w, "socp", backend, objective="norm2", spin_scale=1e-6)
    assert sol.found, sol.message
    assert sol.objective == pytest.approx(objective_value(sol.forces, "norm2", 1e-6), rel=1e-9)
