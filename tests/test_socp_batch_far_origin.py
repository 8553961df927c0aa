"""``socp/batch`` far from the frame's origin, its Farkas verdicts, and its options.

About an origin 1e7 contact spreads away the equilibrium's torque rows are ``c x`` the force
rows up to 1e-7; whitened, their round-off gave balanceable wrenches a Farkas certificate,
and a Farkas verdict never reached the fallback. The references are Clarabel on the same
grasp at the origin.
"""

from __future__ import annotations

import numpy as np
import pytest

import gripbench as gb
from gripbench.programs.socp_batch.conic_form import conic_data


def _hard_sphere() -> tuple[gb.Grasp, np.ndarray]:
    """10 hard fingers on a 1 cm sphere, mu from 1e-4 to 1e3, and wrenches for it."""
    rng = np.random.default_rng(0)
    pos = rng.normal(size=(10, 3))
    pos /= np.linalg.norm(pos, axis=1)[:, None]
    mus = 10.0 ** np.linspace(-4, 3, 10)
    grasp = gb.Grasp([gb.Contact(0.01 * p, -p, model=gb.HardFinger(mu))
                      for p, mu in zip(pos, mus)])
    wrenches = rng.normal(size=(8, 6))
    wrenches[:, 3:] *= 0.01
    return grasp, wrenches


def _moved(grasp: gb.Grasp, wrenches: np.ndarray, distance: float):
    t = distance * np.array([0.8, -0.56, 0.24])
    moved = wrenches.copy()
    moved[:, 3:] += np.cross(t, wrenches[:, :3])
    return grasp.moved(np.eye(3), t), moved


@pytest.mark.parametrize("engine", ["compiled", "numpy"])
@pytest.mark.parametrize("distance", [1e5, 1e6])
def test_balanceable_wrenches_far_away_are_solved(engine, distance):
    grasp, wrenches = _hard_sphere()
    far, moved = _moved(grasp, wrenches, distance)
    ref = gb.compile(grasp, "socp", "clarabel").solve_many(wrenches)
    sols = gb.compile(far, "socp", "batch", engine=engine).solve_many(moved)
    for want, got in zip(ref, sols):
        assert want.found
        assert got.found, (got.status, got.message)
        assert got.total_normal_force == pytest.approx(want.total_normal_force, rel=1e-5)


def test_a_farkas_verdict_clarabel_refutes_does_not_stand():
    grasp, wrenches = _hard_sphere()
    far, moved = _moved(grasp, wrenches, 1e6)
    problem = gb.compile(far, "socp", "batch")
    problem.data = conic_data(problem.model)  # rows about the far origin: wrong certificates
    sols = problem.solve_many(moved)
    refuted = [s for s in sols if s.extras.get("fallback_reason", "").startswith(
        "Clarabel did not confirm")]
    assert refuted  # these had a Farkas certificate
    assert all(s.found for s in sols), [s.message for s in sols]


def test_a_confirmed_farkas_verdict_stands(antipodal):
    # hard fingers transmit no moment about their common normal
    problem = gb.compile(antipodal(gb.HardFinger(0.5)), "socp", "batch")
    sol = problem.solve_many(np.array([[0, 0, 0, 1.0, 0, 0]]))[0]
    assert sol.status is gb.Status.UNBALANCEABLE
    assert sol.extras["confirmed_by"] == "clarabel" and not sol.extras["fallback"]
    assert "confirmed by Clarabel" in sol.message


@pytest.mark.parametrize("bad", [{"fallback_settings": {"no_such_setting": 1}},
                                 {"fallback_settings": {"max_iter": -3}},
                                 {"fallback_settings": "tight"},
                                 {"tol": 10.0}, {"tol": 0.5}])
def test_bad_batch_options_are_input_errors_at_compile(flask_grasp, bad):
    with pytest.raises(gb.InputError):
        gb.compile(flask_grasp(), "socp", "batch", **bad)
