"""Unbalanceable wrenches are ``unbalanceable`` under every objective of the exact SOCP.

Whether a wrench can be balanced does not depend on the objective. Under ``norm2`` (a conic
QP whose objective grows as the square of the forces) Clarabel stopped
``AlmostPrimalInfeasible`` on wrenches the ``sum_normal`` problem calls infeasible, and
``socp/clarabel`` and ``socp/cvxpy`` reported them ``inaccurate``. The reference is
``sum_normal``'s verdict and, for the frictionless sphere, the mechanics: no normal through
the centre makes a torque about it.
"""

from __future__ import annotations

import numpy as np
import pytest

import gripbench as gb

# two hard fingers 2 cm apart and torque-dominated wrenches (a hostile pass's draw)
_PAIR = [
    ((0.013934530487779857, -0.015496304789978847, 0.011235457637393675),
     (-0.6084664633943142, 0.5954089369211523, -0.5246491787459875),
     (-0.3749847079870481, 0.36693763711931693, 0.8513185298354318), 0.7650686540510958),
    ((-0.0002542093307056488, -0.022861645455920687, -0.006150012605224362),
     (-0.07232427754126826, 0.9926701327460778, 0.09682564965967352),
     (0.007035904353632662, -0.09656967682427217, 0.9953013581664512), 0.4132324851602813),
]
_WRENCHES = np.array([
    [-0.3895271360855872, 0.48206395770046312, 5.8334206612523145, 1.9827476087604059,
     -3.9029741430429223, 2.0150553046992212],
    [-49.234388308912997, -103.80735578557639, -186.92282695962299, -5.8452826744074908,
     -13.384903574210764, -89.521938418284691],
    [-2.1743889121753108, -2.6683417259653459, 0.20004211742749584, 0.27853731069973331,
     3.4122703333823226, -0.27925357311939225],
])


def _pair() -> gb.Grasp:
    return gb.Grasp([gb.Contact(p, n, t, model=gb.HardFinger(mu)) for p, n, t, mu in _PAIR])


@pytest.mark.parametrize(("backend", "options"), [
    ("clarabel", {}), ("cvxpy", {}), ("cvxpy", {"solver": "QOCO"}),
])
def test_norm2_calls_unbalanceable_what_sum_normal_does(backend, options):
    grasp = _pair()
    reference = gb.compile(grasp, "socp", "clarabel").solve_many(_WRENCHES)
    assert all(s.status is gb.Status.UNBALANCEABLE for s in reference)
    sols = gb.compile(grasp, "socp", backend, objective="norm2", **options).solve_many(_WRENCHES)
    assert [s.status for s in sols] == [gb.Status.UNBALANCEABLE] * len(sols), \
        [s.message for s in sols]


@pytest.mark.parametrize("objective", ["sum_normal", "max_normal", "norm2"])
@pytest.mark.parametrize("backend", ["clarabel", "cvxpy"])
def test_torques_about_a_point_all_normals_pass_through_are_unbalanceable(backend, objective):
    rng = np.random.default_rng(0)
    normals = rng.normal(size=(6, 3))
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    grasp = gb.Grasp([gb.Contact(p, -p, model=gb.Frictionless()) for p in normals])
    wrenches = rng.normal(size=(12, 6))  # every one has a torque about the centre
    sols = gb.compile(grasp, "socp", backend, objective=objective).solve_many(wrenches)
    assert [s.status for s in sols] == [gb.Status.UNBALANCEABLE] * len(sols), \
        [(s.status, s.total_normal_force) for s in sols]
