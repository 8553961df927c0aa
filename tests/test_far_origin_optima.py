"""Exact and QP optima far from the object frame's origin equal those at the origin.

A grasp's optimum does not depend on where its frame's origin is. Far from it, the base
class divides each wrench by its largest torque over the origin's distance, so about the
contacts' centroid the right-hand side held torques orders of magnitude above its forces:
Clarabel (and cvxpy on it) stopped 0.3-8 % above the optimum, called balanceable wrenches
infeasible under ``norm2``, and ``qp/qpsolvers`` failed. The references are the same grasp
and wrenches at the origin, and ``primal_lp``'s inscribed optimum (never below the exact).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import gripbench as gb

MUS = (1e-4, 0.3, 1.0, 1e3)


def _hostile_grasp(m: int, radius: float, seed: int) -> gb.Grasp:
    """``m`` hard fingers on a sphere of ``radius``, normals to its centre, mu cycling MUS."""
    rng = np.random.default_rng(seed)
    pos = rng.normal(size=(m, 3))
    pos /= np.linalg.norm(pos, axis=1)[:, None]
    return gb.Grasp([gb.Contact(radius * p, -p, model=gb.HardFinger(MUS[i % 4]))
                     for i, p in enumerate(pos)])


def _moved(grasp: gb.Grasp, wrenches: np.ndarray, t: np.ndarray):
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
    grasp = _hostile_grasp(40, 0.01, seed=0)
    rng = np.random.default_rng(1)
    wrenches = _torque_dominated(rng, 4)
    far, moved = _moved(grasp, wrenches, 1e6 * np.array([0.8, -0.56, 0.24]))
    here = gb.compile(grasp, formulation, backend, objective=objective).solve_many(wrenches)
    there = gb.compile(far, formulation, backend, objective=objective).solve_many(moved)
    for a, b in zip(here, there):
        assert a.found, a.message
        assert b.found, (b.status, b.message)
        # Clarabel at its default accuracy on mu from 1e-4 to 1e3: 2e-5 apart (was 0.3-8 %)
        assert b.objective == pytest.approx(a.objective, rel=1e-4)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**20), exponent=st.floats(0.0, 8.0),
       radius=st.sampled_from([0.01, 1.0, 50.0]),
       objective=st.sampled_from(["sum_normal", "max_normal", "norm2"]))
def test_exact_optima_are_never_above_the_inscribed_lp_far_away(seed, exponent, radius,
                                                                objective):
    rng = np.random.default_rng(seed)
    grasp = _hostile_grasp(20, radius, seed)
    force = 10.0 ** rng.uniform(-4, 0)  # down to torque-dominated wrenches
    wrenches = np.hstack([force * rng.normal(size=(3, 3)), radius * rng.normal(size=(3, 3))])
    direction = rng.normal(size=3)
    far, moved = _moved(grasp, wrenches, 10.0**exponent * direction / np.linalg.norm(direction))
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
