"""The quality bracket: certified at extreme torque scales, bounded in time and work, checked.

References: the exact support function evaluated independently from the contact models'
closed forms (any unit direction ``u`` gives ``epsilon <= h(u)``, so no certified lower
bound may exceed it), the linearized epsilon of Qhull (an inscribed polytope: never above
the exact one) and analytic values.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import gripbench as gb
from gripbench.analysis.quality import wrench_scaling

S3 = np.sqrt(3)


def _readme_flask() -> gb.Grasp:
    soft = gb.SoftFinger(mu=0.2, mu_s=0.4, model="linear")
    return gb.Grasp([
        gb.Contact((16, 0, 105), (-1, 0, 0), (0, 0, 1), model=soft),
        gb.Contact((-8, -8 * S3, 105), (0.5, S3 / 2, 0), (0, 0, 1), model=soft),
        gb.Contact((-8, 8 * S3, 105), (0.5, -S3 / 2, 0), (0, 0, 1), model=soft),
    ])


def _support(grasp: gb.Grasp, L: float, u: np.ndarray) -> float:
    """Return the exact L1 support ``h(u)`` from the models' ``support`` functions."""
    Gs = np.einsum("ij,mjk->mik", wrench_scaling(L), grasp.contact_matrix_stack)
    c = np.einsum("mij,i->mj", Gs, u)
    return float(max(c[i, 0] + mdl.support(c[i, 1:][None])[0]
                     for i, mdl in enumerate(grasp.models)))


@pytest.mark.slow
def test_the_lower_bound_holds_at_a_small_torque_scale():
    grasp = _readme_flask()
    small = gb.grasp_quality(grasp, exact=True, torque_scale=1e-7)
    other = gb.grasp_quality(grasp, exact=True, torque_scale=1e-6)
    for q, L in ((small, 1e-7), (other, 1e-6)):
        for d, L_d in ((small.direction, 1e-7), (other.direction, 1e-6)):
            u = np.array(d)
            u[3:] *= L / L_d  # the same functional on [f; tau / L]
            u /= np.linalg.norm(u)
            assert q.lower <= _support(grasp, L, u) * (1 + 1e-12), (L, L_d)
        assert q.stop == "converged" and q.lower <= q.upper


def _soft_pair(mu_s: float) -> gb.Grasp:
    soft = gb.SoftFinger(mu=0.5, mu_s=mu_s, model="elliptical")
    return gb.Grasp([gb.Contact((1, 0, 0), (-1, 0, 0), model=soft),
                     gb.Contact((-1, 0, 0), (1, 0, 0), model=soft)])


def _hard_triple(mu: float) -> gb.Grasp:
    hard = gb.HardFinger(mu)
    return gb.Grasp([gb.Contact((1, 0, 0), (-1, 0, 0), model=hard),
                     gb.Contact((-0.5, S3 / 2, 0), (0.5, -S3 / 2, 0), model=hard),
                     gb.Contact((-0.5, -S3 / 2, 0), (0.5, S3 / 2, 0), model=hard)])


@pytest.mark.parametrize("metric", ["epsilon", "epsilon_linf"])
def test_a_soft_pair_of_tiny_spin_friction_has_its_quality(metric):
    # the twist about the pair's axis is resisted by spin alone, mu_s f_n per finger
    grasp = _soft_pair(1e-9)
    q = gb.grasp_quality(grasp, metric=metric, exact=True, torque_scale=1.0)
    want = 1e-9 if metric == "epsilon" else 2e-9  # one finger's, or both fingers' spin
    assert q.stop == "converged"
    assert q.lower <= want * (1 + 1e-9) and q.upper >= want * (1 - 1e-9)
    assert q.upper == pytest.approx(want, rel=1e-5)


@pytest.mark.parametrize("metric", ["epsilon", "epsilon_linf"])
def test_a_hard_triple_of_tiny_friction_has_its_quality(metric):
    grasp = _hard_triple(1e-6)
    exact = gb.grasp_quality(grasp, metric=metric, exact=True)
    lin = gb.grasp_quality(grasp, metric=metric, J=16)
    assert exact.stop == "converged" and lin.stop == "converged"
    assert lin.lower <= exact.upper * (1 + 1e-6)  # inscribed cones: never above the exact
    assert exact.upper == pytest.approx(lin.upper, rel=1e-3)  # mu 1e-6: J=16 is close


@pytest.mark.slow
@pytest.mark.parametrize("metric", ["epsilon", "epsilon_linf"])
@pytest.mark.parametrize("L", [1e-10, pytest.param(3e5, marks=pytest.mark.slow)])
def test_the_flask_at_extreme_torque_scales_has_its_exact_quality(metric, L):
    grasp = gb.scenarios.whirling_flask("linear").grasp
    q = gb.grasp_quality(grasp, metric=metric, exact=True, torque_scale=L)
    assert q.stop == "converged" and 0 < q.lower <= q.upper
    assert q.lower <= _support(grasp, L, np.array(q.direction)) * (1 + 1e-12) \
        if metric == "epsilon" else True
    lin = gb.grasp_quality(grasp, metric=metric, torque_scale=L, J=16)
    assert lin.lower <= q.upper * (1 + 1e-6)


def _coplanar_elliptical() -> gb.Grasp:
    soft = gb.SoftFinger(mu=0.5, mu_s=0.1, model="elliptical")
    pos = [(1, 0, 0), (0, 1, 0), (-1, 0, 0), (0, -1, 0)]
    return gb.Grasp([gb.Contact(p, -np.array(p, float), model=soft) for p in pos])


@pytest.mark.slow
def test_a_bracket_stops_at_its_time_limit_with_a_valid_bracket():
    with pytest.warns(gb.GripbenchWarning, match="time_limit"):
        q = gb.grasp_quality(_coplanar_elliptical(), metric="epsilon_linf", exact=True,
                             time_limit=1.0)
    assert q.stop == "time_limit" and "time_limit" in q.message
    assert 0 < q.lower <= q.value <= q.upper and q.gap > 1e-6
    with pytest.warns(gb.GripbenchWarning, match="max_boxes"):  # 300 boxes do not close it
        longer = gb.grasp_quality(_coplanar_elliptical(), metric="epsilon_linf", exact=True,
                                  max_boxes=300, time_limit=None)
    # both are certified brackets of one value: they overlap
    assert max(q.lower, longer.lower) <= min(q.upper, longer.upper) * (1 + 1e-9)


def test_a_bracket_stops_at_max_boxes_with_a_valid_bracket():
    with pytest.warns(gb.GripbenchWarning, match="max_boxes"):
        q = gb.grasp_quality(_coplanar_elliptical(), metric="epsilon_linf", exact=True,
                             max_boxes=40)
    assert q.stop == "max_boxes" and q.n_lps <= 41 and q.lower <= q.upper


def test_the_progress_bar_is_drawn_when_asked_and_quiet_otherwise(capsys):
    grasp = _hard_triple(0.5)
    options = {"metric": "epsilon_linf", "exact": True, "max_boxes": 30}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gb.GripbenchWarning)  # stopped at max_boxes
        gb.grasp_quality(grasp, progress=True, **options)
        assert "LP" in capsys.readouterr().err
        gb.grasp_quality(grasp, **options)  # stderr is not a terminal here
        gb.grasp_quality(grasp, progress=False, **options)
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("bad", [
    {"max_boxes": "10"}, {"max_boxes": 0}, {"max_boxes": -5}, {"max_boxes": 1.5},
    {"max_boxes": True}, {"tol": 1.5}, {"tol": 1.0}, {"tol": 0.0}, {"tol": float("nan")},
    {"tol": "1e-3"}, {"time_limit": 0}, {"time_limit": -1.0}, {"time_limit": "60"},
    {"time_limit": float("inf")}, {"progress": "yes"},
])
def test_bad_bracket_options_are_input_errors(bad):
    with pytest.raises(gb.InputError):
        gb.grasp_quality(_hard_triple(0.5), **bad)


def test_good_bracket_options_are_accepted():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gb.GripbenchWarning)
        q = gb.grasp_quality(_hard_triple(0.5), metric="epsilon_linf", max_boxes=np.int64(5),
                             tol=np.float64(1e-3), time_limit=30, progress=False)
    assert q.lower <= q.upper
