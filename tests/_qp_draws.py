"""A seeded draw OSQP calls infeasible, shared by the QP tests that replay it."""

from __future__ import annotations

import numpy as np

import gripbench as gb


def hostile_pair() -> tuple[gb.Grasp, np.ndarray, int, int, int, str]:
    """Draw ``(1, 24)``: two elliptical soft fingers of mu 7 to 10, J = 4, K = 8.

    Returns the grasp, its 30 wrenches, ``J``, ``K`` and the drawn ``m`` and model (the
    callers check the draw is still the one they mean). OSQP calls every wrench primal
    infeasible; HiGHS finds the linearized cones' constraints feasible.
    """
    rng = np.random.default_rng((1, 24))
    m, model = int(rng.choice([2, 3, 4, 6, 10, 20])), str(rng.choice(
        ["linear", "elliptical", "hard", "mixed"]))
    mu = tuple(float(x) for x in sorted(rng.choice(
        [[1e-3, 1e-2], [0.01, 0.1], [0.2, 0.8], [1, 10], [10, 1000]])))
    mu_s = tuple(float(x) for x in sorted(rng.choice(
        [[1e-5, 1e-4], [0.01, 0.1], [1, 10], [100, 1000]])))
    radius = float(rng.choice([1e-3, 1, 100, 1e4]))
    J, K = int(rng.choice([3, 4, 8, 16])), int(rng.choice([1, 2, 4, 8]))
    rng.choice([1e-3, 1e-2, 0.1])  # the draw the tester made next, kept for the stream
    grasp = gb.scenarios.random_grasp(m, rng, model, mu_range=mu, mu_s_range=mu_s,
                                      radius=radius, max_tries=200)
    wrenches, _ = gb.scenarios.random_wrenches(30, rng, radius=radius)
    return grasp, wrenches, J, K, m, model
