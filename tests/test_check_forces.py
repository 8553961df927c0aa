"""gb.check_forces against hand-made cases with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

import gripbench as gb
from gripbench.testing.cases import case


@pytest.fixture(scope="module")
def flask():
    scenario = gb.scenarios.whirling_flask("elliptical")
    w = scenario.external_wrench(0.4)
    sol = gb.solve(scenario.grasp, w, "socp")
    assert sol.found
    return scenario.grasp, w, sol.forces


def _internal(grasp: gb.Grasp) -> np.ndarray:
    """Equal normal forces of the flask's three coplanar fingers: they balance alone."""
    f = np.zeros((grasp.m, 4))
    f[:, 0] = 1.0
    assert np.allclose(grasp.wrench(f), 0.0, atol=1e-12)
    return f


def test_the_optimum_itself_is_ok_with_squeeze_one(flask):
    grasp, w, forces = flask
    check = gb.check_forces(grasp, forces, w)
    assert isinstance(check, gb.ForceCheck)
    assert check.ok and check.violating == () and check.reasons == ()
    assert check.squeeze == pytest.approx(1.0, rel=1e-6)
    assert check.force_residual_rel < 1e-8 and check.torque_residual_rel < 1e-8
    assert check.residual.shape == (6,) and check.cone_violation.shape == (3,)


def test_added_internal_force_is_the_squeeze_it_adds(flask):
    grasp, w, forces = flask
    k = 7.5
    check = gb.check_forces(grasp, forces + k * _internal(grasp), w,
                            objectives=("sum_normal", "max_normal", "norm2"))
    least = float(forces[:, 0].sum())
    assert check.ok
    assert check.total_normal_force == pytest.approx(least + 3 * k)
    assert check.squeeze == pytest.approx((least + 3 * k) / least, rel=1e-6)
    assert check.max_normal_force == pytest.approx(float(forces[:, 0].max()) + k)
    for name in ("max_normal", "norm2"):
        assert check.given[name] >= check.optimal[name]
        assert check.ratio[name] == pytest.approx(check.given[name] / check.optimal[name])
    # an independent solver: the linearized LP's optimum is never below the exact one
    lp = gb.solve(grasp, w, "primal_lp", J=64, K=8)
    assert check.optimal["sum_normal"] <= lp.total_normal_force * (1 + 1e-9)
    assert check.optimal["sum_normal"] >= lp.total_normal_force * (1 - 2e-3)
    assert np.all(check.friction_margin > 0)


def test_a_force_outside_its_cone_is_named_with_its_violation_and_margin():
    mu = 0.5
    grasp = gb.Grasp([
        gb.Contact((0, 0, 0), (0, 0, 1), (1, 0, 0), model=gb.HardFinger(mu)),
        gb.Contact((1, 0, 0), (0, 0, 1), (1, 0, 0), model=gb.HardFinger(mu)),
        gb.Contact((0, 1, 0), (0, 0, 1), (1, 0, 0), model=gb.HardFinger(mu)),
    ])
    forces = np.array([[1.0, 0.3, 0.0, 0.0], [1.0, 0.8, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]])
    w = -grasp.wrench(forces)  # balanced by construction
    check = gb.check_forces(grasp, forces, w)
    assert not check.ok and check.violating == (1,)
    assert check.cone_violation[1] == pytest.approx(0.8 / mu - 1.0)
    assert check.cone_violation[0] == 0.0 and check.cone_violation[2] == 0.0
    np.testing.assert_allclose(check.friction_margin, [1 - 0.3 / mu, 1 - 0.8 / mu, 1.0])
    assert any("cone" in r for r in check.reasons)
    assert check.force_residual == pytest.approx(0.0, abs=1e-15)
    text = str(check)
    assert "NOT ok" in text and "<- outside its cone" in text
    assert text.count("outside its cone") == 1


def test_an_unbalanced_wrench_shows_in_the_residual(flask):
    grasp, w, forces = flask
    delta = np.array([0.0, 0.3, 0.0, 0.0, 0.0, 2.0])
    check = gb.check_forces(grasp, forces, w + delta)
    assert not check.ok and any("residual" in r for r in check.reasons)
    np.testing.assert_allclose(check.residual, delta, atol=1e-8)
    assert check.force_residual == pytest.approx(0.3, rel=1e-7)
    assert check.torque_residual == pytest.approx(2.0, rel=1e-7)
    assert check.violating == ()


def test_zero_forces(flask):
    grasp, w, _ = flask
    zero = np.zeros((grasp.m, 4))
    nothing = gb.check_forces(grasp, zero, np.zeros(6), objectives=("sum_normal", "norm2"))
    assert nothing.ok and nothing.squeeze == 1.0 and nothing.optimal == {"sum_normal": 0.0,
                                                                          "norm2": 0.0}
    assert np.all(nothing.friction_margin == 1.0) and nothing.total_normal_force == 0.0
    loaded = gb.check_forces(grasp, zero, w)
    assert not loaded.ok
    np.testing.assert_allclose(loaded.residual, w)
    assert loaded.force_residual_rel == pytest.approx(1.0)
    assert loaded.squeeze == 0.0 and loaded.optimal["sum_normal"] > 0


def test_a_wrench_no_forces_can_balance_has_an_infinite_optimum():
    grasp = gb.Grasp([
        gb.Contact((-1, 0, 0), (1, 0, 0), model=gb.HardFinger(0.5)),
        gb.Contact((1, 0, 0), (-1, 0, 0), model=gb.HardFinger(0.5)),
    ])
    w = np.array([0, 0, 0, 1.0, 0, 0])  # a torque about the line through two hard fingers
    check = gb.check_forces(grasp, np.zeros((2, 4)), w)
    assert math.isinf(check.optimal["sum_normal"]) and math.isnan(check.squeeze)
    assert any("unbalanceable" in n for n in check.notes)


@pytest.mark.parametrize(
    ("forces", "w_ext", "match"),
    [
        (np.full((3, 4), np.nan), np.zeros(6), "finite"),
        (np.zeros((3, 3)), np.zeros(6), "shape"),
        (np.zeros((4, 4)), np.zeros(6), "shape"),
        (np.zeros((3, 4)), np.zeros(5), "shape"),
        (np.zeros((3, 4)), [0, 0, np.inf, 0, 0, 0], "finite"),
        ("forces", np.zeros(6), "numeric"),
    ],
    ids=["nan-forces", "three-columns", "four-contacts", "five-wrench", "inf-wrench", "text"],
)
def test_bad_input_is_an_input_error(flask, forces, w_ext, match):
    grasp = flask[0]
    with pytest.raises(gb.InputError, match=match):
        gb.check_forces(grasp, forces, w_ext)


def test_bad_options_are_input_errors(flask):
    grasp, w, forces = flask
    with pytest.raises(gb.UnknownNameError, match="unknown objective"):
        gb.check_forces(grasp, forces, w, objectives=("least_squeeze",))
    for bad in (None, 5, ("norm2", 5)):
        with pytest.raises(gb.InputError, match="objective"):
            gb.check_forces(grasp, forces, w, objectives=bad)
    with pytest.raises(gb.InputError, match="Tolerances"):
        gb.check_forces(grasp, forces, w, tol=1e-6)
    with pytest.raises(gb.InputError, match="Grasp"):
        gb.check_forces([1, 2], forces, w)
    loose = gb.check_forces(grasp, forces * (1 + 1e-3), w, tol=gb.Tolerances(residual=1e-2))
    strict = gb.check_forces(grasp, forces * (1 + 1e-3), w)
    assert loose.ok and not strict.ok


def test_a_component_the_contact_cannot_transmit_has_a_negative_margin():
    """A part a contact cannot transmit makes its margin -inf.

    A frictionless contact with a tangential force, a hard finger with a spin moment: both
    lie outside their cones, so their margins say so (not the share of the normal force left).
    """
    grasp = gb.Grasp([
        gb.Contact((0, 0, 0), (0, 0, 1), (1, 0, 0), model=gb.Frictionless()),
        gb.Contact((1, 0, 0), (0, 0, 1), (1, 0, 0), model=gb.HardFinger(0.5)),
        gb.Contact((0, 1, 0), (0, 0, 1), (1, 0, 0), model=gb.SoftFinger(0.5, 0.0)),
        gb.Contact((1, 1, 0), (0, 0, 1), (1, 0, 0), model=gb.HardFinger(0.5)),
    ])
    forces = np.array([[1.0, 0.3, 0.0, 0.0], [1.0, 0.0, 0.0, 0.2], [1.0, 0.0, 0.1, 0.01],
                       [1.0, 0.25, 0.0, 0.0]])
    check = gb.check_forces(grasp, forces, -grasp.wrench(forces))
    assert check.violating == (0, 1, 2)
    assert np.all(np.isneginf(check.friction_margin[:3]))
    assert check.friction_margin[3] == pytest.approx(0.5)
    # inside its cone exactly when the margin is not negative, whatever the model
    assert np.array_equal(check.friction_margin >= 0, check.cone_violation == 0)


def test_violating_contacts_and_the_verdict_use_the_same_scale():
    """The contacts named outside their cones are the ones that make ``ok`` False.

    A spin moment large beside the normal force (mu_s in mm): a violation within the
    verification's tolerance is not named, one beyond it is.
    """
    grasp = gb.Grasp([gb.Contact((0, 0, 0), (0, 0, 1), (1, 0, 0),
                                 model=gb.SoftFinger(0.5, 100.0, "elliptical"))])
    for excess, inside in ((1e-5, True), (1e-3, False)):
        forces = np.array([[1.0, 0.0, 0.0, 100.0 * (1 + excess)]])
        check = gb.check_forces(grasp, forces, -grasp.wrench(forces))
        verdict = gb.verify_forces(grasp, -grasp.wrench(forces), forces)
        assert check.ok == verdict.ok == inside
        assert check.violating == (() if inside else (0,))
        assert ("outside its cone" in str(check)) != inside


def test_relative_residuals_are_the_verifications_and_do_not_depend_on_the_frame(flask):
    """The relative residuals are those ``ok`` is judged by.

    Torques about the contacts' centroid: the larger is the verification's residual, and
    moving the grasp and its wrench far from the frame's origin changes neither.
    """
    grasp, w, forces = flask
    delta = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.01])
    near = gb.check_forces(grasp, forces, w + delta)
    verdict = gb.verify_forces(grasp, w + delta, forces)
    assert max(near.force_residual_rel, near.torque_residual_rel) == pytest.approx(
        verdict.residual, rel=1e-9)
    shift = np.array([1e4, -3e3, 2e3])
    moved = gb.Grasp([c.moved(np.eye(3), shift) for c in grasp.contacts])
    w_far = w + delta
    w_far = np.concatenate([w_far[:3], w_far[3:] + np.cross(shift, w_far[:3])])
    far = gb.check_forces(moved, forces, w_far)
    assert far.ok == near.ok is False
    assert far.torque_residual_rel == pytest.approx(near.torque_residual_rel, rel=1e-6)
    assert far.force_residual_rel == pytest.approx(near.force_residual_rel, rel=1e-6, abs=1e-15)


@pytest.mark.parametrize("unit", [1e-200, 1e200])
def test_huge_and_tiny_units_give_the_same_check(flask, unit):
    grasp, w, forces = flask
    delta = np.array([0.01, 0.0, 0.0, 0.0, 0.0, 0.0])
    one = gb.check_forces(grasp, forces, w + delta)
    scaled = gb.check_forces(grasp, forces * unit, (w + delta) * unit)
    assert scaled.ok == one.ok
    assert scaled.force_residual_rel == pytest.approx(one.force_residual_rel, rel=1e-9)
    assert scaled.torque_residual_rel == pytest.approx(one.torque_residual_rel, rel=1e-9,
                                                       abs=1e-15)
    assert scaled.squeeze == pytest.approx(one.squeeze, rel=1e-6)
    np.testing.assert_allclose(scaled.friction_margin, one.friction_margin, atol=1e-9)


def _frame_matrix(c: gb.Contact) -> np.ndarray:
    n, o, r = c.normal, c.tangent, c.position
    t = np.cross(n, o)
    return np.vstack([np.column_stack([n, o, t, np.zeros(3)]),
                      np.column_stack([np.cross(r, n), np.cross(r, o), np.cross(r, t), n])])


def _cvxpy_cone(model: gb.ContactModel, f):
    import cvxpy as cp

    if isinstance(model, gb.Frictionless):
        return [f[0] >= 0, f[1:] == 0]
    if isinstance(model, gb.HardFinger):
        return [cp.norm(f[1:3]) <= model.mu * f[0], f[3] == 0]
    if model.model == "elliptical":
        return [cp.norm(cp.hstack([f[1:3] / model.mu, f[3] / model.mu_s])) <= f[0]]
    return [cp.norm(f[1:3]) / model.mu + cp.abs(f[3]) / model.mu_s <= f[0]]


@pytest.mark.parametrize("name", ["random-mixed", "flask-linear"])
def test_optima_agree_with_an_independent_cvxpy_model(name):
    """Every objective's optimum against cones and contact matrices written here."""
    import cvxpy as cp

    reference = case(name)
    grasp, w = reference.grasp, reference.wrenches[1]
    forces = gb.solve(grasp, w, "socp").forces
    check = gb.check_forces(grasp, forces + 0.1, w, objectives=("max_normal", "norm2"))
    F = cp.Variable((grasp.m, 4))
    cons = [sum(_frame_matrix(c) @ F[i] for i, c in enumerate(grasp.contacts)) == -w]
    for i, c in enumerate(grasp.contacts):
        cons += _cvxpy_cone(c.model, F[i])
    goals = {"sum_normal": cp.sum(F[:, 0]), "max_normal": cp.max(F[:, 0]),
             "norm2": cp.sum_squares(F)}
    for objective, goal in goals.items():
        problem = cp.Problem(cp.Minimize(goal), cons)
        problem.solve(solver="CLARABEL")
        assert check.optimal[objective] == pytest.approx(problem.value, rel=1e-5), objective
    assert check.squeeze == pytest.approx(check.total_normal_force / check.optimal["sum_normal"])


def test_the_verdict_agrees_with_criteria_written_here():
    """``ok`` is the residual and cone test written here.

    Perturbed optima of a mixed grasp moved far from the origin, in a large unit: the
    residual about the contacts' centroid against its own scale, the cones against
    ``max(|total normal force|, max |f|)``.
    """
    reference = case("random-mixed")
    shift, unit = np.array([1e3, -2e3, 5e2]), 1e6
    grasp = gb.Grasp([c.moved(np.eye(3), shift) for c in reference.grasp.contacts])
    rng = np.random.default_rng(0)
    verdicts = set()
    for w0 in reference.wrenches[:3]:
        base = gb.solve(reference.grasp, w0, "socp").forces
        w = unit * np.concatenate([w0[:3], w0[3:] + np.cross(shift, w0[:3])])
        for size in (0.0, 1e-7, 1e-5, 1e-5, 1e-5):
            f = unit * base * (1 + size * rng.normal(size=base.shape))
            check = gb.check_forces(grasp, f, w)
            c0 = np.mean([c.position for c in grasp.contacts], axis=0)
            r = sum(_frame_matrix(c) @ fi for c, fi in zip(grasp.contacts, f)) + w
            Fi = [np.linalg.norm(c.frame @ fi[:3]) for c, fi in zip(grasp.contacts, f)]
            t_ext = w[3:] - np.cross(c0, w[:3])
            s_f = np.linalg.norm(w[:3]) + sum(Fi)
            s_t = np.linalg.norm(t_ext) + sum(
                np.linalg.norm(c.position - c0) * x + abs(fi[3])
                for c, x, fi in zip(grasp.contacts, Fi, f))
            residual = max(np.linalg.norm(r[:3]) / s_f,
                           np.linalg.norm(r[3:] - np.cross(c0, r[:3])) / s_t)
            scale = max(abs(f[:, 0].sum()), np.abs(f).max())
            cone = max(float(c.model.cone_violation(fi)) for c, fi in zip(grasp.contacts, f))
            assert check.ok == (residual <= 1e-6 and cone <= 1e-6 * scale)
            verdicts.add(check.ok)
    assert verdicts == {True, False}  # both verdicts were exercised
