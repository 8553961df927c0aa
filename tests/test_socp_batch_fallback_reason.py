"""socp/batch's ``extras["fallback_reason"]``: why a wrench went to the kept Clarabel."""

from __future__ import annotations

import numpy as np
import pytest

import gripbench as gb

POSITIONS = np.array([
    (-33.676, -25.895, -26.369), (-7.491, -49.271, -4.025), (-29.511, 27.549, 29.499),
    (43.763, 24.124, -1.667), (23.202, 40.627, -17.638), (19.505, -1.364, 46.018),
])
"""Six contacts on a sphere of radius 50, normals through its centre."""


def huge_friction_grasp() -> gb.Grasp:
    """Build a mix of every contact kind with ``mu = 1e4``, where the kernels mostly break down.

    (Their Newton steps stop being finite, or the Schur complement has no Cholesky factor,
    after 10 to 30 steps, on every engine.)
    """
    mu = 1e4
    models = [gb.HardFinger(mu), gb.SoftFinger(mu, 23.0, model="linear"),
              gb.SoftFinger(mu, 10.9, model="linear"), gb.Frictionless(),
              gb.SoftFinger(mu, 6.6, model="elliptical"), gb.Frictionless()]
    normals = -POSITIONS / np.linalg.norm(POSITIONS, axis=1)[:, None]
    return gb.Grasp.from_arrays(POSITIONS, normals, models)


def _wrenches() -> np.ndarray:
    w = np.random.default_rng(4).normal(size=(63, 6))
    w[:, 3:] *= 50.0
    return w


@pytest.mark.parametrize("call", ["solve_many", "solve"])
def test_a_breakdown_is_not_reported_as_the_step_limit(call):
    problem = gb.compile(huge_friction_grasp(), "socp", "batch")
    wrenches = _wrenches()
    sols = problem.solve_many(wrenches) if call == "solve_many" else [
        problem.solve(w) for w in wrenches]
    assert all(s.found for s in sols)  # Clarabel's answers
    stopped = [s for s in sols if s.extras.get("fallback") and
               s.extras["ipm_iterations"] < problem.max_iter and
               "interior-point method" in s.extras["fallback_reason"] and
               "verification" not in s.extras["fallback_reason"]]
    assert len(stopped) >= 10
    for s in stopped:
        reason = s.extras["fallback_reason"]
        assert f"in {problem.max_iter} steps" not in reason, reason
        assert f"after {s.extras['ipm_iterations']} " in reason, reason


@pytest.mark.parametrize("call", ["solve_many", "solve"])
def test_the_step_limit_is_reported_as_such(call):
    problem = gb.compile(huge_friction_grasp(), "socp", "batch", max_iter=3)
    wrenches = _wrenches()[:8]
    sols = problem.solve_many(wrenches) if call == "solve_many" else [
        problem.solve(w) for w in wrenches]
    assert all(s.extras["fallback"] for s in sols)
    for s in sols:
        assert s.extras["ipm_iterations"] == 3
        assert s.extras["fallback_reason"] == (
            "the interior-point method did not converge in 3 steps")
