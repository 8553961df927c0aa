"""Round-off in a part of the balance that is exactly zero (a cancelled torque or force).

When the torque (or the force) of the balance cancels in exact arithmetic, its round-off
must be judged against the size of the terms it was summed from, not against zero. The
references are closed forms: a push along the contact normals is carried by the normal
forces alone, so the least total normal force is the push itself.
"""

from __future__ import annotations

import numpy as np
import pytest

import gripbench as gb

S = gb.SoftFinger(0.5, 0.1)

#: every formulation and backend; the polar LPs need a force-closure grasp
ANY_GRASP = [("primal_lp", None, {}), ("polar_lp", "highs", {"require_force_closure": False}),
             ("socp", "clarabel", {}), ("socp", "cvxpy", {}), ("qp", None, {})]
FORCE_CLOSURE = [*ANY_GRASP, ("polar_lp", "fast", {})]


def _pinch() -> gb.Grasp:
    return gb.Grasp([gb.Contact((1, 0, 0), (-1, 0, 0), model=S),
                     gb.Contact((-1, 0, 0), (1, 0, 0), model=S)])


def _single() -> gb.Grasp:
    return gb.Grasp([gb.Contact((1, 0, 0), (-1, 0, 0), model=S)])


def _same_side() -> gb.Grasp:
    return gb.Grasp([gb.Contact((1, 0.5, 0), (-1, 0, 0), model=S),
                     gb.Contact((1, -0.5, 0), (-1, 0, 0), model=S)])


CASES = [
    pytest.param(_pinch, [0.3, 0, 0, 0, 0, 0], 0.3, FORCE_CLOSURE, id="pinch"),
    pytest.param(_pinch, [-7.5, 0, 0, 0, 0, 0], 7.5, FORCE_CLOSURE, id="pinch-other-side"),
    pytest.param(_single, [2.0, 0, 0, 0, 0, 0], 2.0, ANY_GRASP, id="single-contact"),
    pytest.param(_same_side, [1.0, 0, 0, 0, 0, 0], 1.0, ANY_GRASP, id="same-side"),
    pytest.param(_same_side, [0.0] * 6, 0.0, ANY_GRASP, id="zero-wrench-not-closure"),
]


@pytest.mark.parametrize(("make", "wrench", "total", "methods"), CASES)
@pytest.mark.parametrize("J", [4, 8])
def test_push_along_the_normals_is_found_with_its_closed_form(make, wrench, total, methods, J):
    for formulation, backend, options in methods:
        sol = gb.solve(make(), wrench, formulation, backend, J=J, **options)
        label = f"{formulation}/{backend}"
        assert sol.found, (label, sol.status, sol.message)
        assert sol.total_normal_force == pytest.approx(total, rel=1e-6, abs=1e-12), label
        assert sol.residual <= gb.Tolerances().residual, label


def test_verify_forces_accepts_round_off_in_a_cancelled_torque():
    # the exact answer of the pinch with one ulp of noise in the tangential forces
    g = _pinch()
    forces = np.array([[0.3, 1e-17, -1e-17, 0.0], [0.0, 0.0, 0.0, 0.0]])
    check = gb.verify_forces(g, [0.3, 0, 0, 0, 0, 0], forces)
    assert check.ok, check.reasons
    # ... but a real torque imbalance of the same grasp is still rejected
    bad = np.array([[0.3, 1e-3, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]])
    assert not gb.verify_forces(g, [0.3, 0, 0, 0, 0, 0], bad).ok
