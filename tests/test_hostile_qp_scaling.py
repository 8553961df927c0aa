"""Group 4 of the hostile-input review: the QP on a grasp far from the object origin.

The minimum-norm QP is feasible exactly when the linearized LP is (same cones, same
equality), so it must balance what the primal LP balances; its coefficients do not depend
on where the object frame sits (a rigid motion maps the feasible set onto itself), so the
QP at the original pose is the reference for the QP at a far one.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import gripbench as gb


def test_far_origin_case_of_the_review_is_balanced():
    c0 = np.array([1042.5133694426777, -128.53466294403427, 1366.4634705496858])
    dirs = np.array([[-0.5657796848527125, 0.2989760210155769, 0.768444329190904],
                     [0.07913876866317118, -0.625871471044291, -0.7759007391589031],
                     [-0.40499928034712485, 0.19483031443833962, -0.8933178222190402]])
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    g = gb.Grasp([gb.Contact(c0 + d, -d, model=gb.SoftFinger(0.5, 0.05)) for d in dirs])
    w = [-0.20917557487171307, -0.15922500991447772, 0.5408455846858077,
         214.6591225063409, 355.3727090399214, -653.8286094183394]
    lp = gb.solve(g, w, "primal_lp", J=8)
    qp = gb.solve(g, w, "qp", J=8)
    assert lp.found
    assert qp.found, (qp.status, qp.message)
    # same cones: the QP's total normal force is never below the LP optimum
    assert qp.total_normal_force >= lp.total_normal_force * (1 - 1e-6)
    assert gb.verify_forces(g, w, qp.forces).ok


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31), distance=st.sampled_from([1e2, 1e3, 1e4]),
       rotvec=st.tuples(*[st.floats(-3, 3)] * 3))
def test_qp_is_invariant_when_the_grasp_moves_far_from_the_origin(
    random_sphere_grasp, random_wrenches, seed, distance, rotvec
):
    rng = np.random.default_rng(seed)
    grasp = random_sphere_grasp(rng, 3, gb.SoftFinger(0.5, 0.05), J=8)
    wrenches = random_wrenches(rng, 3)
    R = Rotation.from_rotvec(rotvec).as_matrix()
    p = distance * rng.normal(size=3) / np.sqrt(3)
    moved = grasp.moved(R, p)
    force = wrenches[:, :3] @ R.T
    torque = wrenches[:, 3:] @ R.T + np.cross(p, force)
    near = gb.compile(grasp, "qp", J=8).solve_many(wrenches)
    far = gb.compile(moved, "qp", J=8).solve_many(np.hstack([force, torque]))
    for a, b in zip(near, far):
        assert a.found == b.found, (a.status, b.status, b.message)
        if a.found:
            assert b.total_normal_force == pytest.approx(a.total_normal_force, rel=1e-5)
