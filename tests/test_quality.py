"""Grasp quality: Ferrari-Canny epsilon (linearized and exact), epsilon_linf, volume."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

import gripbench as gb
from gripbench.analysis.quality import _polytope_oracle, grasp_quality, wrench_scaling
from gripbench.analysis.support_bracket import bracket_min_support

MODELS = [
    gb.Frictionless(),
    gb.HardFinger(0.4),
    gb.SoftFinger(0.4, 0.3, friction="linear"),
    gb.SoftFinger(0.4, 0.3, friction="elliptical"),
]
SETTINGS = settings(
    max_examples=4, deadline=None, derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)


@pytest.mark.parametrize("model", MODELS, ids=lambda m: m.label)
def test_support_point_lies_in_section_and_attains_support(model):
    c = np.random.default_rng(0).normal(size=(200, 3))
    t = model.support_point(c)
    np.testing.assert_allclose(np.sum(c * t, axis=1), model.support(c), atol=1e-12)
    forces = np.column_stack([np.ones(len(c)), t])
    assert np.all(model.cone_violation(forces) <= 1e-12)


def _exact_h(grasp, L, U):
    """Compute the exact support function from the models' ``support`` (no support points)."""
    Gs = np.einsum("ij,mjk->mik", wrench_scaling(L), grasp.contact_matrix_stack)
    C = np.einsum("mij,ni->nmj", Gs, U)
    return np.max(
        [C[:, i, 0] + mdl.support(C[:, i, 1:]) for i, mdl in enumerate(grasp.models)], axis=0
    )


@pytest.mark.slow
def test_exact_bracket_against_brute_force_minimisation(tilted_tripod):
    grasp = tilted_tripod(gb.SoftFinger(0.5, 0.2, friction="elliptical"), tilt=0.3)
    q = grasp_quality(grasp, exact=True, torque_scale=1.0, tol=1e-4)
    U = np.random.default_rng(1).normal(size=(20000, 6))
    U /= np.linalg.norm(U, axis=1, keepdims=True)
    h = _exact_h(grasp, 1.0, U)

    def on_sphere(v):
        return _exact_h(grasp, 1.0, (v / np.linalg.norm(v))[None, :])[0]

    polished = [
        minimize(on_sphere, U[k], method="Nelder-Mead",
                 options={"xatol": 1e-10, "fatol": 1e-13, "maxiter": 4000}).fun
        for k in np.argsort(h)[:3]
    ]
    brute = min(h.min(), *polished)
    assert q.lower <= brute + 1e-12  # the certificate: nothing lower exists
    assert brute <= q.upper * 1.05  # a coarse search in 6-D gets near the minimum
    u = np.array(q.direction)
    assert np.linalg.norm(u) == pytest.approx(1.0)
    assert _exact_h(grasp, 1.0, u[None, :])[0] == pytest.approx(q.upper, rel=1e-12)
    assert q.upper - q.lower <= 1e-4 * q.upper


def test_linearized_epsilon_is_smallest_facet_offset_and_matches_lp_bracket(random_fc_grasp):
    grasp = random_fc_grasp(3, m=4)
    L = 50.0
    points = (wrench_scaling(L) @ grasp.primitive_wrenches(8, 1)).T
    hull = ConvexHull(points)
    smallest = float(np.min(-hull.equations[:, -1]))
    q = grasp_quality(grasp, torque_scale=L, J=8, K=1)
    assert q.method == "qhull"
    assert q.value == pytest.approx(smallest, rel=1e-12)
    lp = bracket_min_support([points], _polytope_oracle([points], "max"), exact_model=True)
    assert lp.lower <= smallest * (1 + 1e-9) and smallest <= lp.upper * (1 + 1e-9)
    assert lp.upper - lp.lower <= 1e-6 * lp.upper


def test_epsilon_linf_matches_hull_of_minkowski_sum(antipodal, tilted_tripod):
    grasp = tilted_tripod(gb.HardFinger(0.5), tilt=0.2)
    L = 1.0
    M = wrench_scaling(L)
    lin = grasp.linearize(4, 1)
    per_contact = [
        np.vstack([np.zeros(6), (M @ lin.W[:, lin.contact_of_column == i]).T])
        for i in range(grasp.m)
    ]
    sums = np.array([sum(c) for c in itertools.product(*per_contact)])
    smallest = float(np.min(-ConvexHull(sums).equations[:, -1]))
    q = grasp_quality(grasp, "epsilon_linf", torque_scale=L, J=4, K=1)
    assert q.lower <= smallest * (1 + 1e-9) and smallest <= q.upper * (1 + 1e-9)
    assert q.value >= grasp_quality(grasp, torque_scale=L, J=4, K=1).value


@SETTINGS
@given(seed=st.integers(0, 10_000), m=st.sampled_from([3, 4]))
def test_linearized_below_exact_and_nested_refinement_never_lowers(random_fc_grasp, seed, m):
    grasp = random_fc_grasp(seed, m=m)
    values = [grasp_quality(grasp, torque_scale=50.0, J=J, K=K).value
              for J, K in ((4, 1), (8, 1), (8, 2))]
    assert values[0] <= values[1] * (1 + 1e-9) and values[1] <= values[2] * (1 + 1e-9)
    exact = grasp_quality(grasp, torque_scale=50.0, J=4, exact=True, tol=1e-3)
    assert values[-1] <= exact.upper * (1 + 1e-9)
    assert exact.lower <= exact.upper


@pytest.mark.slow
@SETTINGS
@given(seed=st.integers(0, 10_000))
def test_invariant_under_rigid_motion(random_fc_grasp, seed):
    grasp = random_fc_grasp(seed, m=3)
    rng = np.random.default_rng(seed)
    R = Rotation.random(random_state=rng).as_matrix()
    p = rng.normal(size=3) * 30
    moved = grasp.moved(R, p)
    for metric in ("epsilon", "volume"):
        a = grasp_quality(grasp, metric, torque_scale=40.0, J=6).value
        b = grasp_quality(moved, metric, torque_scale=40.0, J=6, center=p).value
        assert b == pytest.approx(a, rel=1e-7)
    a = grasp_quality(grasp, torque_scale=40.0, exact=True, tol=1e-2)
    b = grasp_quality(moved, torque_scale=40.0, exact=True, tol=1e-2, center=p)
    assert b.lower <= a.upper * (1 + 1e-9) and a.lower <= b.upper * (1 + 1e-9)


def test_zero_when_not_force_closure(antipodal):
    two_hard = antipodal(gb.HardFinger(0.5))
    normals = np.vstack([np.eye(3), -np.eye(3)])
    six_frictionless = gb.Grasp.from_arrays(-normals, normals, gb.Frictionless())
    for grasp in (two_hard, six_frictionless):
        for metric, exact in (("epsilon", False), ("epsilon", True), ("epsilon_linf", False)):
            q = grasp_quality(grasp, metric, torque_scale=1.0, exact=exact)
            assert (q.value, q.lower, q.upper) == (0.0, 0.0, 0.0)
            assert q.method == "not force-closure"


def test_volume_is_sum_of_facet_simplices(random_fc_grasp):
    grasp = random_fc_grasp(5, m=3)
    points = (wrench_scaling(50.0) @ grasp.primitive_wrenches(6, 1)).T
    hull = ConvexHull(points)
    cones = sum(abs(np.linalg.det(points[s])) for s in hull.simplices) / 720.0
    assert grasp_quality(grasp, "volume", torque_scale=50.0, J=6).value == pytest.approx(cones)


def test_bad_input(flask_grasp):
    grasp = flask_grasp()
    with pytest.raises(gb.InputError):
        grasp_quality(grasp, "grip")
    with pytest.raises(gb.InputError):
        grasp_quality(grasp, torque_scale=-1.0)
    with pytest.raises(gb.InputError):
        grasp_quality(grasp, "volume", exact=True)
    with pytest.raises(gb.GripbenchError):
        grasp_quality(grasp, "volume", J=256, K=1)


@pytest.mark.slow
def test_quality_study_tables_and_section(tmp_path):
    from gripbench.report.findings import findings
    from gripbench.report.sections.quality import HEADING, render_quality
    from gripbench.report.study import RenderContext
    from gripbench.studies import quality as quality_study

    cfg = {**quality_study.config(True), "J": [4, 8], "K": [1], "n_grasps": 3}
    tables = quality_study.run(cfg)
    for name in ("quality_flask", "quality_random"):
        t = tables[name]
        assert np.all(t["linearized"] <= t["exact_upper"] * (1 + 1e-9))
        assert np.all(t["exact_lower"] <= t["exact_upper"])
    ranking = tables["quality_ranking"]
    assert list(ranking["n_grasps"]) == [3, 3] and ranking["kendall_tau"].between(-1, 1).all()
    text = render_quality(tables, RenderContext(tmp_path, tmp_path, {}))
    assert HEADING in text and (tmp_path / "quality_epsilon.png").exists()
    (found,) = findings({"quality": tables})
    assert found.values["fine_tau"] == ranking["kendall_tau"].iloc[-1]
