"""socp/batch on grasps whose kernels take orthant entries: the public answers against Clarabel.

The compiled kernels take every ``nonneg`` row (a frictionless contact's normal force, the
soft-linear spin pair) as an orthant entry beside the padded second-order cones. A wrong
kernel step would mostly be hidden by the Clarabel fallback, so these tests also ask that
the kernels themselves answered (no fallback) where they do on these cases, besides the
statuses and optima of ``solve`` and ``solve_many`` against a tight Clarabel.
"""

from __future__ import annotations

import numpy as np
import pytest

import gripbench as gb

TIGHT = {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10}
"""Clarabel settings for a reference tighter than the 1e-7 the comparison asks."""

MODELS = {
    "frictionless": gb.Frictionless(),
    "hard": gb.HardFinger(0.5),
    "linear": gb.SoftFinger(0.5, 0.3, model="linear"),
    "elliptical": gb.SoftFinger(0.5, 0.3, model="elliptical"),
}


def tilted_grasp(rng: np.random.Generator, models: list[gb.ContactModel], radius: float = 50.0,
                 offset: float = 0.0) -> gb.Grasp:
    """Contacts on a sphere, normals inward tilted off the centre (so they make torques)."""
    m = len(models)
    pos = rng.normal(size=(m, 3))
    pos /= np.linalg.norm(pos, axis=1)[:, None]
    normals = -pos + 0.5 * rng.normal(size=(m, 3))
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    return gb.Grasp.from_arrays(radius * pos + offset, normals, models)


def mixed_wrenches(grasp: gb.Grasp, rng: np.random.Generator, n: int) -> np.ndarray:
    """``n`` wrenches, shuffled: half balanced by normal pushes, half random (often not)."""
    G = grasp.grasp_matrix()
    m = len(grasp.models)
    half = n - n // 2
    pushes = np.zeros((half, m, 4))
    pushes[:, :, 0] = rng.uniform(0.5, 2.0, size=(half, m))
    balanced = -np.einsum("ij,nj->ni", G, pushes.reshape(half, -1))
    random = rng.normal(size=(n // 2, 6))
    random[:, 3:] *= 50.0
    return np.vstack([balanced, random])[rng.permutation(n)]


def assert_like_clarabel(grasp: gb.Grasp, wrenches: np.ndarray, *,
                         kernel_answers: bool = True) -> None:
    """``solve_many`` and ``solve`` give Clarabel's statuses and optima (rel 1e-7)."""
    problem = gb.compile(grasp, "socp", "batch")
    many = problem.solve_many(wrenches)
    ones = [problem.solve(w) for w in wrenches]
    ref = gb.compile(grasp, "socp", "clarabel", settings=TIGHT).solve_many(wrenches)
    assert all(s.status is not gb.Status.INACCURATE for s in ref)
    assert [s.status for s in many] == [s.status for s in ref]
    assert [s.status for s in ones] == [s.status for s in ref]
    for got, one, want in zip(many, ones, ref):
        if want.found:
            assert got.objective == pytest.approx(want.objective, rel=1e-7, abs=1e-12)
            assert one.objective == pytest.approx(got.objective, rel=1e-7, abs=1e-12)
    if kernel_answers:
        # (the zero wrench never reaches the backend: its extras have no "fallback")
        assert not any(s.extras.get("fallback", False) for s in many)
        assert not any(s.extras.get("fallback", False) for s in ones)


@pytest.mark.parametrize("n", [1, 63, 64, 65, 129])
@pytest.mark.parametrize("kinds", [("frictionless",), ("frictionless", "hard", "linear",
                                                        "elliptical")])
def test_lane_boundaries_with_balanceable_and_unbalanceable_wrenches_in_one_batch(kinds, n):
    rng = np.random.default_rng(n)
    models = [MODELS[kinds[i % len(kinds)]] for i in range(9)]
    grasp = tilted_grasp(rng, models)
    wrenches = mixed_wrenches(grasp, rng, n)
    assert_like_clarabel(grasp, wrenches)


def _degenerate(shape: str, model: gb.ContactModel) -> gb.Grasp:
    if shape == "one contact":
        return gb.Grasp.from_arrays([(3, 1, 2)], [(0, 1, 0)], model)
    if shape == "collinear":
        xs = np.linspace(-2.0, 2.0, 5)
        normals = [(0, 1, 0), (0, -1, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1)]
        return gb.Grasp.from_arrays(np.column_stack([xs, 0 * xs, 0 * xs]), normals, model)
    # four contacts at one point
    normals = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0)]
    return gb.Grasp.from_arrays([(1, 2, 3)] * 4, normals, model)


@pytest.mark.parametrize("kind", ["frictionless", "linear"])
@pytest.mark.parametrize("shape", ["one contact", "collinear", "coincident"])
def test_rank_deficient_grasps_of_orthant_entries(shape, kind):
    # G E of rank 1 to 5: wrenches outside its span are unbalanceable without iterating
    grasp = _degenerate(shape, MODELS[kind])
    rng = np.random.default_rng(0)
    wrenches = np.vstack([mixed_wrenches(grasp, rng, 20), np.zeros((1, 6)), np.eye(6)])
    assert_like_clarabel(grasp, wrenches)


@pytest.mark.parametrize("mu_s", [1e-8, 1e6])
def test_spin_coefficients_far_from_the_grasp_size(mu_s):
    # soft-linear spin pairs with mu_s 1e-10 and 2e4 times the grasp's radius, beside
    # frictionless and elliptical contacts
    models = [gb.Frictionless(), gb.SoftFinger(0.4, mu_s, model="linear"),
              gb.SoftFinger(0.6, mu_s, model="elliptical")] * 3
    rng = np.random.default_rng(7)
    grasp = tilted_grasp(rng, models)
    assert_like_clarabel(grasp, mixed_wrenches(grasp, rng, 65))


@pytest.mark.parametrize("kinds", [("frictionless",), ("frictionless", "linear")])
def test_grasps_1e8_from_the_frame_origin(kinds):
    rng = np.random.default_rng(8)
    models = [MODELS[kinds[i % len(kinds)]] for i in range(10)]
    grasp = tilted_grasp(rng, models, offset=1e8)
    assert_like_clarabel(grasp, mixed_wrenches(grasp, rng, 65))


def test_magnitudes_from_1e_minus_12_to_1e12_with_orthant_entries():
    rng = np.random.default_rng(9)
    grasp = tilted_grasp(rng, [MODELS["frictionless"]] * 7)
    wrenches = mixed_wrenches(grasp, rng, 25) * np.logspace(-12, 12, 25)[:, None]
    assert_like_clarabel(grasp, wrenches)
