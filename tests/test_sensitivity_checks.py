"""Sensitivities against diffcp, under rigid motions, and on bad input and unsolvable cases."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import sparse
from scipy.spatial.transform import Rotation

import gripbench as gb
from _plugin_registry import isolated  # noqa: F401
from gripbench.analysis.sensitivity_model import SensitivityModel

diffcp = pytest.importorskip("diffcp")
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _flask(model="elliptical"):
    flask = gb.scenarios.whirling_flask(model)
    return flask.grasp, flask.external_wrench(0.7)


@pytest.mark.parametrize("objective", ["sum_normal", "max_normal"])
@pytest.mark.parametrize("kinds", [("hard", "linear", "elliptical"),
                                   ("frictionless", "hard", "linear", "elliptical")])
def test_force_jacobians_agree_with_diffcp(objective, kinds, random_fc_grasp):
    # diffcp differentiates the same cone program with its own solver (ECOS) and its own
    # derivative of the homogeneous embedding; our Jacobians are the KKT system's
    grasp = random_fc_grasp(seed=5, m=4, kinds=kinds, radius=50.0)
    problem = gb.compile(grasp, "socp", objective=objective)
    rng = np.random.default_rng(1)
    for _ in range(20):
        w = rng.normal(size=6)
        w[3:] *= 20.0
        sens = problem.sensitivity(w)
        if sens.smooth and sens.margin > 1e-3:
            break
    assert sens.smooth
    unit = float(problem.wrench_scale(w)[0])
    model = SensitivityModel(grasp, "exact", objective, 10, 1)
    model.set_wrench(w / unit)
    prog = model.program
    cone_dict = {"z": 6, "l": sum(s for k, s in prog.cones if k == "nonneg"),
                 "q": [s for k, s in prog.cones if k == "soc"]}
    x, _, _, derivative, _ = diffcp.solve_and_derivative(
        sparse.csc_matrix(prog.A), prog.b, prog.q, cone_dict, solve_method="ECOS",
        mode="dense", abstol=1e-10, reltol=1e-10, feastol=1e-10)
    assert np.allclose(model.forces(x) * unit, sens.forces, atol=1e-6 * np.abs(sens.forces).max())
    directions = model.directions(("wrench", "positions", "normals"))
    for name in ("wrench", "positions", "normals"):
        dA, db, _, _ = directions[name]
        ours = sens.d_forces[name].reshape(grasp.m, 4, -1)
        for k in range(len(dA)):
            dx, _, _ = derivative(sparse.csc_matrix(dA[k]), db[k], np.zeros(len(prog.q)))
            theirs = model.forces(dx) * (1.0 if name == "wrench" else unit)
            scale = max(np.abs(ours).max(), 1e-9)
            assert np.abs(theirs - ours[:, :, k]).max() <= 1e-4 * scale, (name, k)


def _rigid(seed):
    rot = Rotation.random(random_state=seed).as_matrix()
    shift = np.random.default_rng(seed).normal(size=3) * 30.0
    return rot, shift


@pytest.mark.slow
@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000),
       case=st.sampled_from([("socp", "sum_normal"), ("socp", "norm2"),
                             ("primal_lp", "sum_normal"), ("qp", "norm2")]))
def test_rigid_motions_rotate_the_gradients(seed, case):
    grasp, w = _flask("elliptical")
    R, p = _rigid(seed)
    moved = grasp.moved(R, p)
    # the wrench in the moved frame: force R F, torque about the new origin R T + p x R F
    F, T = R @ w[:3], R @ w[3:]
    w_moved = np.concatenate([F, T + np.cross(p, F)])
    formulation, objective = case
    a = gb.compile(grasp, formulation, objective=objective, J=8, K=2).sensitivity(w)
    b = gb.compile(moved, formulation, objective=objective, J=8, K=2).sensitivity(w_moved)
    assert a.found and b.found
    assert b.value == pytest.approx(a.value, rel=1e-6)
    scale = np.abs(a.d_value["positions"]).max()
    # positions: d V / d (R r + p) = R d V / d r; normals, friction: unchanged
    assert np.allclose(b.d_value["positions"], a.d_value["positions"] @ R.T, atol=1e-5 * scale)
    for name in ("normals", "mu", "mu_s"):
        assert np.allclose(b.d_value[name], a.d_value[name],
                           atol=1e-5 * max(np.abs(a.d_value[name]).max(), 1e-9)), name
    # forces live in the contact frames, which move with the grasp: Jacobians in positions
    # rotate by R, the others stay
    fscale = np.abs(a.d_forces["positions"]).max()
    assert np.allclose(b.d_forces["positions"], a.d_forces["positions"] @ R.T,
                       atol=1e-4 * fscale)
    assert np.allclose(b.d_forces["normals"], a.d_forces["normals"],
                       atol=1e-4 * np.abs(a.d_forces["normals"]).max())


def test_unknown_parameter_names_are_input_errors():
    grasp, w = _flask()
    problem = gb.compile(grasp, "socp")
    with pytest.raises(gb.InputError, match="unknown parameter 'friction_coefficient'"):
        problem.sensitivity(w, wrt=("wrench", "friction_coefficient"))
    with pytest.raises(gb.InputError, match="wrt"):
        problem.sensitivity(w, wrt=())
    with pytest.raises(gb.InputError, match="wrt"):
        problem.sensitivity(w, wrt=3)


def test_a_solution_that_was_not_found_is_an_input_error():
    grasp, _ = _flask()
    problem = gb.compile(grasp, "socp")
    # a frictionless pair cannot resist a sideways push: unbalanceable
    pair = gb.Grasp.from_arrays([[-1, 0, 0], [1, 0, 0]], [[1, 0, 0], [-1, 0, 0]],
                                gb.Frictionless())
    lost = gb.compile(pair, "socp").solve([0.0, 1.0, 0.0, 0.0, 0.0, 0.0])
    assert not lost.found
    with pytest.raises(gb.InputError, match="not found"):
        problem.sensitivity([0.0, 0.0, -1.0, 0.0, 0.0, 0.0], solution=lost)
    with pytest.raises(gb.InputError, match="Solution"):
        problem.sensitivity([0.0, 0.0, -1.0, 0.0, 0.0, 0.0], solution="optimal")


def test_an_unbalanceable_wrench_gives_its_status_and_no_gradient():
    pair = gb.Grasp.from_arrays([[-1, 0, 0], [1, 0, 0]], [[1, 0, 0], [-1, 0, 0]],
                                gb.HardFinger(0.3))
    sens = gb.sensitivity(pair, [0.0, 0.0, -1.0, 1.0, 0.0, 0.0])  # a twist about their axis
    assert sens.status == "unbalanceable"
    assert not sens.found and sens.d_value == {} and sens.d_forces == {}
    assert np.isnan(sens.value)


def test_a_grasp_that_is_not_force_closure_gives_a_status_not_a_gradient():
    # two hard fingers squeezing: balanceable along the axis, but not force-closure
    pair = gb.Grasp.from_arrays([[-1, 0, 0], [1, 0, 0]], [[1, 0, 0], [-1, 0, 0]],
                                gb.HardFinger(0.5))
    sens = gb.sensitivity(pair, [0.0, 0.0, -0.1, 0.0, 0.0, 0.0])
    assert sens.solution is not None and sens.solution.found
    assert sens.status == "not_force_closure" and not sens.found
    assert "force-closure" in sens.notes[0]


def test_formulations_without_sensitivities_name_those_with(tmp_path):
    grasp, w = _flask()
    problem = gb.compile(grasp, "socp")

    class Renamed:  # a formulation the module does not know, by the problem's own fields
        formulation, backend, objective = "my_lp", "mine", "sum_normal"

    from gripbench.analysis.sensitivity import compute_sensitivity

    with pytest.raises(gb.InputError, match="socp/norm2"):
        compute_sensitivity(Renamed(), w)
    assert problem.sensitivity(w, wrt="mu").d_value.keys() == {"mu"}


def test_zero_wrench_has_no_derivative():
    grasp, _ = _flask()
    sens = gb.compile(grasp, "socp").sensitivity(np.zeros(6))
    assert sens.status == "zero_wrench" and not sens.found


def test_a_degenerate_lp_basis_is_flagged(square_grasp):
    # the square grasp of frictionless-free hard fingers pushed straight down is degenerate:
    # symmetric contacts share the load and several bases are optimal
    grasp = square_grasp(gb.HardFinger(0.5))
    sens = gb.compile(grasp, "primal_lp", J=4).sensitivity([0.0, 0.0, -1.0, 0.0, 0.0, 0.0])
    assert sens.found
    assert not sens.smooth
    assert sens.notes


@pytest.mark.slow
def test_conformance_kit_sensitivity_rule_passes_built_in_backends():
    from gripbench.testing import cases
    from gripbench.testing.conformance import check_sensitivity

    chosen = [c for c in cases() if c.name in ("flask-elliptical", "random-mixed")]
    for formulation, options in (("socp", {}), ("polar_lp", {}), ("qp", {"backend": "osqp"})):
        report = check_sensitivity(formulation, cases=chosen, **options)
        assert report.passed
        assert any(c.ok for c in report.checks)


@pytest.mark.usefixtures("isolated")  # the wrong backend must not leak into later studies
def test_conformance_kit_sensitivity_rule_catches_a_wrong_backend():
    from gripbench.testing import cases
    from gripbench.testing.conformance import check_sensitivity

    gb.load_plugin(str(EXAMPLES / "wrong_backend.py"))
    chosen = [c for c in cases() if c.name == "flask-linear"]
    with pytest.raises(AssertionError, match="sensitivity_agrees  FAIL"):
        check_sensitivity("polar_lp", "nnls", cases=chosen)
    with pytest.raises(gb.InputError, match="sensitivities exist"):
        check_sensitivity("socp", objective="bogus_objective", cases=chosen)
