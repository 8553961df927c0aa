"""The epsilon's gradient (Danskin) against central differences of the epsilon itself."""

from __future__ import annotations

import numpy as np
import pytest

import gripbench as gb
from gripbench.analysis.grasp_derivatives import perturbed_grasp

STEPS = {"positions": 1e-2, "normals": 1e-4, "mu": 1e-5, "mu_s": 1e-4}
KIND_SETS = [("hard",), ("linear",), ("elliptical",), ("frictionless", "hard", "linear",
                                                       "elliptical")]
KIND_PARAMS = [pytest.param(k, marks=() if len(k) == 4 else pytest.mark.slow,
                            id="+".join(k)) for k in KIND_SETS]
"""Every contact type; the single-type grasps are marked slow (the mixed one runs always)."""


def _coordinates(grasp, name):
    if name == "positions":
        return [(i, k) for i in range(grasp.m) for k in range(3)]
    if name == "normals":
        return [(i, k) for i in range(grasp.m) for k in range(2)]
    return [i for i in range(grasp.m) if getattr(grasp.contacts[i].model, name, 0.0) > 0]


def _fd(grasp, name, idx, h, **kw):
    plus = gb.grasp_quality(perturbed_grasp(grasp, name, idx, h), **kw)
    minus = gb.grasp_quality(perturbed_grasp(grasp, name, idx, -h), **kw)
    return (plus.upper - minus.upper) / (2 * h)


@pytest.mark.parametrize("torque_scale", [50.0, None], ids=["fixed-L", "default-L"])
@pytest.mark.parametrize("kinds", KIND_PARAMS)
def test_linearized_epsilon_gradient_matches_central_differences(kinds, torque_scale,
                                                                random_fc_grasp):
    grasp = random_fc_grasp(seed=3, m=4, kinds=kinds)
    # contacts on a sphere about the origin are all equally far from it: the default torque
    # scale then has no derivative; about an off-centre point one contact is the farthest
    kw = {"torque_scale": torque_scale, "J": 6, "K": 1,
          "center": None if torque_scale else (6.0, -4.0, 3.0)}
    q = gb.grasp_quality(grasp, gradient=True, **kw)
    assert q.method == "qhull" and q.value > 0
    assert q.smooth, q.gradient_notes
    assert q.gradient["positions"].shape == (grasp.m, 3)
    assert q.gradient["normals"].shape == (grasp.m, 2)
    for name in ("positions", "normals", "mu", "mu_s"):
        coords = _coordinates(grasp, name)
        if not coords:
            continue
        fd = np.array([_fd(grasp, name, idx, STEPS[name], **kw) for idx in coords])
        ours = np.array([q.gradient[name][idx] for idx in coords])
        assert np.abs(ours - fd).max() <= 1e-5 * np.abs(fd).max() + 1e-9 * q.value, name


@pytest.mark.slow
@pytest.mark.parametrize("kinds", [("frictionless", "hard", "linear", "elliptical")],
                         ids=lambda k: "+".join(k))
def test_exact_epsilon_gradient_matches_central_differences(kinds, random_fc_grasp):
    # differences of the certified bracket's upper bound at tol 1e-8: the bracket's own
    # resolution limits them to about 1e-4 of the gradient
    grasp = random_fc_grasp(seed=3, m=4, kinds=kinds)
    q = gb.grasp_quality(grasp, gradient=True, torque_scale=50.0, exact=True)
    assert q.smooth, q.gradient_notes
    kw = {"torque_scale": 50.0, "exact": True, "tol": 1e-8}
    for name in ("positions", "normals", "mu", "mu_s"):
        coords = _coordinates(grasp, name)[-1:]
        h = {"positions": 1e-1, "normals": 1e-3, "mu": 1e-3, "mu_s": 1e-2}[name]
        fd = np.array([_fd(grasp, name, idx, h, **kw) for idx in coords])
        ours = np.array([q.gradient[name][idx] for idx in coords])
        assert np.abs(ours - fd).max() <= 1e-3 * np.abs(fd).max(), (name, ours, fd)


def test_no_gradient_without_force_closure_and_for_other_metrics():
    pair = gb.Grasp.from_arrays([[-1, 0, 0], [1, 0, 0]], [[1, 0, 0], [-1, 0, 0]],
                                gb.HardFinger(0.5))
    q = gb.grasp_quality(pair, gradient=True)
    assert q.value == 0.0 and q.gradient == {} and q.smooth is False
    assert "force-closure" in q.gradient_notes[0]
    flask = gb.scenarios.whirling_flask("linear").grasp
    with pytest.raises(gb.InputError, match="metric='epsilon'"):
        gb.grasp_quality(flask, metric="volume", gradient=True)
    assert gb.grasp_quality(flask).gradient is None  # no gradient unless asked


def test_a_symmetric_grasp_has_a_non_unique_minimizer(square_grasp):
    # four identical hard fingers on a square: the weakest directions come in symmetric
    # pairs, several facets tie for the smallest offset
    q = gb.grasp_quality(square_grasp(gb.HardFinger(0.5)), gradient=True, J=8)
    if q.value > 0:
        assert q.smooth is False
        assert q.gradient_notes


def test_the_default_torque_scale_on_a_sphere_is_flagged(random_fc_grasp):
    grasp = random_fc_grasp(seed=3, m=4, kinds=("hard",))  # all contacts 50 from the origin
    q = gb.grasp_quality(grasp, gradient=True, J=6)
    assert q.smooth is False
    assert "torque scale" in " ".join(q.gradient_notes)
