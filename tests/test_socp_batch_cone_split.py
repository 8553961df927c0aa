"""The conic form the compiled socp/batch kernels take: nonneg rows as orthant entries.

:class:`~gripbench.programs.socp_batch.conic_form.ConeSplit` must be the padded form's
problem with its variables reordered (no real variable dropped, no row changed), and the
kernels must solve it for every mix of cones and orthant entries, down to a grasp with no
second-order cone at all.
"""

from __future__ import annotations

import numpy as np
import pytest

import gripbench as gb
from gripbench.programs.socp.cone_blocks import build_socp_model
from gripbench.programs.socp_batch.batch_ipm import (
    IPM_OPTIMAL,
    IPM_UNBALANCEABLE,
    conic_data,
    solve_conic_batch,
    solve_conic_one,
)

ORTHANT_ROWS = {"frictionless": 1, "hard": 0, "linear": 2, "elliptical": 0}
"""The ``nonneg`` rows of each contact kind: a frictionless ``f_n >= 0``, the soft-linear
spin pair ``f_n - a -+ g >= 0``."""
CONE_DIM = {"frictionless": 0, "hard": 3, "linear": 3, "elliptical": 4}
"""The dimension of each kind's second-order cone (0: none)."""


def _kind(model: gb.ContactModel) -> str:
    if isinstance(model, gb.Frictionless):
        return "frictionless"
    if isinstance(model, gb.HardFinger):
        return "hard"
    return str(model.model)


@pytest.mark.parametrize("kinds", [("frictionless",), ("hard",), ("linear",), ("elliptical",),
                                   ("frictionless", "hard", "linear", "elliptical")])
def test_the_split_is_the_padded_problem_with_its_variables_reordered(random_mixed_grasp,
                                                                       kinds):
    grasp = random_mixed_grasp(np.random.default_rng(11), 8, kinds)
    data = conic_data(build_socp_model(grasp), grasp)
    split = data.split
    r, q, d = split.A_cones.shape
    found = [_kind(model) for model in grasp.models]
    assert split.A_orth.shape == (r, sum(ORTHANT_ROWS[k] for k in found))
    assert q == sum(CONE_DIM[k] > 0 for k in found)
    assert d == max([CONE_DIM[k] for k in found if CONE_DIM[k] > 0], default=1)
    assert split.size == q * d + split.A_orth.shape[1]
    # a selection: every kernel variable is one padded variable, none taken twice
    to_u = split.to_u
    assert set(np.unique(to_u)) <= {0.0, 1.0}
    assert np.all(to_u.sum(axis=0) <= 1) and np.all(to_u.sum(axis=1) <= 1)
    padding = to_u.sum(axis=0) == 0
    assert np.all(split.A_cones.reshape(r, -1)[:, padding[:q * d]] == 0)
    # the same rows, cost and forces: what the split drops is padding
    np.testing.assert_array_equal(data.A @ to_u, np.hstack(
        [split.A_cones.reshape(r, -1), split.A_orth]))
    np.testing.assert_array_equal(to_u.T @ data.c, np.concatenate(
        [split.c_cones.ravel(), split.c_orth]))
    dropped = to_u.sum(axis=1) == 0
    assert np.all(data.A[:, dropped] == 0) and np.all(data.c[dropped] == 0)
    assert np.all(data.force_map[:, dropped] == 0)


@pytest.mark.parametrize("kinds", [("frictionless",), ("frictionless", "linear")])
def test_kernels_solve_grasps_of_orthant_entries_alone_or_mostly(random_mixed_grasp,
                                                                  random_wrenches, kinds):
    # frictionless contacts only: no second-order cone left for the kernels (q = 0)
    rng = np.random.default_rng(4)
    grasp = random_mixed_grasp(rng, 8, kinds)
    G = grasp.grasp_matrix()
    pushes = np.zeros((4, len(grasp.models), 4))
    pushes[:, :, 0] = rng.uniform(0.5, 2.0, size=(4, len(grasp.models)))
    balanced = -np.einsum("ij,nj->ni", G, pushes.reshape(4, -1))  # pushes balance them
    wrenches = np.vstack([balanced, random_wrenches(5, 6, torque_scale=20.0)])
    data = conic_data(build_socp_model(grasp), grasp)
    lanes = solve_conic_batch(data, wrenches)
    numpy = solve_conic_batch(data, wrenches, engine="numpy")
    ones = [solve_conic_one(data, w) for w in wrenches]
    ref = gb.compile(grasp, "socp", "clarabel").solve_many(wrenches)
    assert all(s.found for s in ref[:4])
    for i, s in enumerate(ref):
        got = (lanes.code[i], numpy.code[i], ones[i].code[0])
        if s.found:
            assert got == (IPM_OPTIMAL,) * 3, (i, got)
            for objective in (lanes.objective[i], numpy.objective[i], ones[i].objective[0]):
                assert objective == pytest.approx(s.total_normal_force, rel=1e-7)
        else:
            assert s.status is gb.Status.UNBALANCEABLE
            assert got == (IPM_UNBALANCEABLE,) * 3, (i, got)
