"""Exact (conic) force-closure margin: closed forms, limits, invariances, linearized agreement."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import gripbench as gb
from gripbench.analysis.exact_closure import exact_force_closure_margin, transmitted_wrenches


def margin(grasp: gb.Grasp) -> float:
    return gb.force_closure_margin(grasp, exact=True)


@pytest.mark.parametrize("model", ["linear", "elliptical"])
def test_equal_shares_balance_gives_margin_one(flask_grasp, antipodal, model):
    # f_i = e_n / m balances for the flask and for two antipodal soft fingers, so the
    # largest normal shift is t = 1/m and the margin m t = 1.
    assert margin(flask_grasp(model)) == pytest.approx(1.0, abs=1e-6)
    assert margin(antipodal(gb.SoftFinger(0.3, 0.2, model))) == pytest.approx(1.0, abs=1e-6)
    assert gb.force_closure(flask_grasp(model), exact=True)


@settings(max_examples=25, deadline=None)
@given(tilt=st.floats(0.0, 1.2), mu=st.floats(0.1, 1.5),
       kind=st.sampled_from(["hard", "linear", "elliptical"]))
def test_tilted_tripod_closed_form(antipodal, tilted_tripod, tilt, mu, kind):
    # Three contacts at 120 degrees with normals tilted up by `tilt`: by symmetry the best
    # forces are equal, f_n = 1/3 and f_o = -f_n tan(tilt) (vertical balance), so
    # f - t e_n is in the cone for t = f_n (1 - tan(tilt) / mu): margin 1 - tan(tilt) / mu.
    model = gb.HardFinger(mu) if kind == "hard" else gb.SoftFinger(mu, 0.1, kind)
    grasp = tilted_tripod(model, tilt)
    expected = 1.0 - np.tan(tilt) / mu
    assert margin(grasp) == pytest.approx(expected, abs=1e-6)
    if abs(expected) > 1e-4:
        assert gb.force_closure(grasp, exact=True) == (expected > 0)


@pytest.mark.parametrize(
    "make",
    [lambda antipodal: antipodal(gb.HardFinger(0.5)),
     lambda antipodal: antipodal(gb.Frictionless()),
     lambda antipodal: antipodal(gb.SoftFinger(0.5, 0.0)),
     lambda _: gb.Grasp.from_arrays([(-1, 0, 0)], [(1, 0, 0)], gb.Frictionless())],
    ids=["two-hard", "two-frictionless", "two-soft-no-spin", "one-frictionless"],
)
def test_rank_deficient_grasps_are_not_closure(antipodal, make):
    grasp = make(antipodal)
    assert np.linalg.matrix_rank(transmitted_wrenches(grasp)) < 6
    assert margin(grasp) == 0.0
    assert not gb.force_closure(grasp, exact=True)


def _frictionless_upward(n: int, seed: int) -> gb.Grasp:
    rng = np.random.default_rng(seed)
    pos = rng.normal(size=(n, 3))
    normals = rng.normal(size=(n, 3))
    normals[:, 2] = np.abs(normals[:, 2]) + 0.5
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return gb.Grasp.from_arrays(pos, normals, gb.Frictionless())


def test_one_sided_frictionless_grasp_has_negative_margin():
    # Seven frictionless contacts all pushing upward: rank 6, and balancing forces exist
    # only with some f_n < 0 (they cannot sum to a zero vertical force otherwise).
    grasp = _frictionless_upward(7, seed=3)
    assert np.linalg.matrix_rank(transmitted_wrenches(grasp)) == 6
    assert -np.inf < margin(grasp) < 0
    assert not gb.force_closure(grasp, exact=True)


def test_six_frictionless_contacts_cannot_balance_at_all():
    # Six generic frictionless contacts: G E is invertible, only f = 0 balances, so no
    # forces with total normal force 1 do (cones or not): the margin is -inf.
    grasp = _frictionless_upward(6, seed=4)
    assert np.linalg.matrix_rank(transmitted_wrenches(grasp)) == 6
    assert margin(grasp) == -np.inf


def test_units_and_frame_invariance(flask_grasp, tilted_tripod):
    grasp = flask_grasp("elliptical")
    base = exact_force_closure_margin(tilted_tripod(gb.SoftFinger(0.4, 0.05), 0.25))
    # metres instead of millimetres: positions and mu_s (a length) scale together
    scaled = tilted_tripod(gb.SoftFinger(0.4, 0.05e-3), 0.25, radius=1e-3)
    assert exact_force_closure_margin(scaled) == pytest.approx(base, abs=1e-6)
    R = Rotation.from_rotvec([0.3, -1.1, 0.7]).as_matrix()
    moved = grasp.moved(R, [10.0, -4.0, 2.5])
    assert exact_force_closure_margin(moved) == pytest.approx(margin(grasp), abs=1e-6)


@pytest.mark.parametrize("seed", range(12))
def test_agrees_with_linearized_test(random_mixed_grasp, random_wrenches, seed):
    # A linearized yes implies an exact yes, and quantitatively the exact margin is at
    # least (m min_i l_i / N) times the linearized margin (module docstring).
    rng = np.random.default_rng(100 + seed)
    m = int(rng.integers(2, 6))
    grasp = random_mixed_grasp(rng, m)
    J = 6
    lin = gb.force_closure_margin(grasp, J=J, K=1)
    exact = margin(grasp)
    counts = [c.model.n_edges(J, 1) for c in grasp.contacts]
    factor = grasp.m * min(counts) / sum(counts)
    if lin > 0:
        assert exact > 0
        assert exact >= factor * lin - 1e-6
    if exact > 1e-6:  # an exact yes: every wrench must be balanceable in the exact cones
        wrenches = random_wrenches(seed, 4, torque_scale=50.0)
        sols = gb.compile(grasp, "socp").solve_many(wrenches)
        assert all(s.found for s in sols)


def test_exact_yes_where_coarse_linearization_says_no(tilted_tripod):
    # Tilt between atan(mu cos(pi/3)) and atan(mu): the J = 3 triangle does not reach the
    # needed friction in every direction, the exact cone does.
    mu = 0.5
    tilt = float(np.arctan(0.8 * mu))
    grasp = tilted_tripod(gb.HardFinger(mu), tilt)
    lin_coarse = gb.force_closure_margin(grasp, J=3, K=1)
    lin_fine = gb.force_closure_margin(grasp, J=64, K=1)
    assert margin(grasp) == pytest.approx(0.2, abs=1e-6)
    assert lin_fine > 0  # the -o direction it needs is a vertex of the 64-gon
    assert lin_coarse == -np.inf  # ... and the middle of an edge of the triangle
    assert not gb.force_closure(grasp, J=3, K=1)
    assert gb.force_closure(grasp, exact=True)
