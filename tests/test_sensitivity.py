"""Sensitivities of force distributions against central finite differences of real solves."""

from __future__ import annotations

import numpy as np
import pytest

import gripbench as gb
from gripbench.analysis.conic_ift import refine, solve_cone_program
from gripbench.analysis.grasp_derivatives import perturbed_grasp
from gripbench.analysis.sensitivity_model import SensitivityModel

TIGHT = {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10, "tol_ktratio": 1e-10}
STENCIL = ((-2, 1.0), (-1, -8.0), (1, 8.0), (2, -1.0))
"""Fourth-order central differences: ``sum_k c_k f(x + k h) / (12 h)``."""
CASES = [  # (formulation, backend, objective, options)
    ("socp", "clarabel", "sum_normal", {"settings": TIGHT}),
    ("socp", "clarabel", "max_normal", {"settings": TIGHT}),
    ("socp", "clarabel", "norm2", {"settings": TIGHT}),
    ("primal_lp", "highs", "sum_normal", {"J": 6, "K": 1}),
    ("primal_lp", "highs", "max_normal", {"J": 6, "K": 1}),
    ("polar_lp", "highs", "sum_normal", {"J": 6, "K": 2}),
    ("qp", "osqp", "norm2", {"J": 6, "K": 1}),
]
KIND_SETS = [("frictionless", "hard"), ("hard",), ("linear",), ("elliptical",),
             ("frictionless", "hard", "linear", "elliptical")]
KIND_PARAMS = [pytest.param(k, marks=() if len(k) == 4 else pytest.mark.slow,
                            id="+".join(k)) for k in KIND_SETS]
"""Every contact type; the single-type grasps are marked slow (the mixed one runs always)."""


def _compile(grasp, case):
    formulation, backend, objective, options = case
    return gb.compile(grasp, formulation, backend, objective=objective, **options)


def _coordinates(grasp, name):
    m = grasp.m
    if name == "positions":
        return [(i, k) for i in range(m) for k in range(3)]
    if name == "normals":
        return [(i, k) for i in range(m) for k in range(2)]
    return [i for i in range(m) if getattr(grasp.contacts[i].model, name, 0.0) > 0]


def _step(grasp, name):
    size = max(float(np.linalg.norm(c.position - grasp.centroid)) for c in grasp.contacts)
    return {"positions": 1e-3 * size, "normals": 1e-3, "mu": 1e-4, "mu_s": 1e-4 * size}[name]


def _solve(grasp, case, w):
    """Return the optimum and the forces of a real solve.

    The exact SOCP's interior-point answers carry forces accurate to about 1e-6 only, too
    little for differences at 1e-4; its optimum and forces are taken from the same program
    solved by Clarabel and polished by Newton steps on its KKT conditions (residual at
    round-off), after checking them against the backend's verified answer.
    """
    sol = _compile(grasp, case).solve(w)
    assert sol.found, sol.message
    if case[0] != "socp":
        return sol.objective, sol.forces
    model = SensitivityModel(grasp, "exact", case[2], 10, 1)
    unit = float(np.abs(w).max())
    model.set_wrench(w / unit)
    polished = solve_cone_program(model.program)
    if refine(model.program, polished) > 1e-12:  # Newton stalled (a kink): the backend's
        return sol.objective, sol.forces
    forces = model.forces(polished.x) * unit
    value = polished.value * unit ** (2 if case[2] == "norm2" else 1)
    assert np.abs(forces - sol.forces).max() <= 1e-4 * np.abs(forces).max()
    assert value == pytest.approx(sol.objective, rel=1e-6)
    return value, forces


def _smooth_sensitivity(grasp, case, seed):
    """Return a wrench whose answer is smooth (away from region boundaries), and its sensitivity."""
    problem = _compile(grasp, case)
    rng = np.random.default_rng(seed)
    for _ in range(30):
        w = rng.normal(size=6)
        w[3:] *= 20.0
        sens = problem.sensitivity(w)
        if sens.found and sens.smooth and sens.margin > 1e-2:
            return w, sens
    pytest.fail(f"no smooth wrench found for {case[:3]}")


def _check_against_fd(grasp, case, w, sens, names):
    for name in names:
        h = _step(grasp, name)
        fd_value, fd_forces, ours_value, ours_forces = [], [], [], []
        for idx in _coordinates(grasp, name):
            value, forces = 0.0, 0.0
            for k, coef in STENCIL:
                v, f = _solve(perturbed_grasp(grasp, name, idx, k * h), case, w)
                value, forces = value + coef * v, forces + coef * f
            fd_value.append(value / (12 * h))
            fd_forces.append(forces / (12 * h))
            ours_value.append(sens.d_value[name][idx])
            ours_forces.append(sens.d_forces[name][(slice(None), slice(None), *np.atleast_1d(idx))])
        if not fd_value:
            continue
        typical = {"positions": _step(grasp, name) * 1e3, "normals": 1.0, "mu": 1.0,
                   "mu_s": _step(grasp, name) * 1e4}[name]  # the parameter's own size
        fd_value, ours_value = np.array(fd_value), np.array(ours_value)
        scale = max(np.abs(fd_value).max(), 1e-2 * abs(sens.value) / typical)
        assert np.abs(ours_value - fd_value).max() <= 1e-5 * scale, (name, ours_value, fd_value)
        fd_forces, ours_forces = np.array(fd_forces), np.array(ours_forces)
        fscale = max(np.abs(fd_forces).max(), 1e-3 * np.abs(sens.forces).max() / typical)
        err = np.abs(ours_forces - fd_forces).max()
        assert err <= 1e-4 * fscale, (name, err, fscale)


def _wrench_fd(case, grasp, w, sens):
    h = 1e-3 * np.abs(w).max()
    for k in range(6):
        fd, dfd = 0.0, 0.0
        for step, coef in STENCIL:
            e = np.zeros(6)
            e[k] = step * h
            value, forces = _solve(grasp, case, w + e)
            fd, dfd = fd + coef * value / (12 * h), dfd + coef * forces / (12 * h)
        assert abs(sens.d_value["wrench"][k] - fd) <= 1e-5 * max(
            np.abs(sens.d_value["wrench"]).max(), 1e-9), (k, sens.d_value["wrench"][k], fd)
        jac = sens.d_forces["wrench"][:, :, k]
        assert np.abs(jac - dfd).max() <= 1e-4 * max(np.abs(sens.d_forces["wrench"]).max(),
                                                      1e-9)


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c[0]}-{c[2]}")
@pytest.mark.parametrize("kinds", KIND_PARAMS)
def test_gradients_match_central_differences(case, kinds, random_fc_grasp):
    grasp = random_fc_grasp(seed=11 + KIND_SETS.index(kinds), m=4, kinds=kinds, radius=50.0)
    w, sens = _smooth_sensitivity(grasp, case, seed=3)
    assert sens.d_value["positions"].shape == (grasp.m, 3)
    assert sens.d_forces["normals"].shape == (grasp.m, 4, grasp.m, 2)
    _wrench_fd(case, grasp, w, sens)
    _check_against_fd(grasp, case, w, sens, ("positions", "normals", "mu", "mu_s"))


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c[0]}-{c[2]}")
def test_euler_identity_of_the_homogeneous_optimum(case, flask_grasp):
    # the optimum is homogeneous in the wrench (degree 2 for norm2): w . dV/dw = degree V
    grasp = flask_grasp("elliptical")
    w = gb.scenarios.whirling_flask("elliptical").external_wrench(0.4)
    sens = _compile(grasp, case).sensitivity(w, wrt="wrench")
    degree = 2 if case[2] == "norm2" else 1
    assert sens.found
    assert w @ sens.d_value["wrench"] == pytest.approx(degree * sens.value, rel=1e-7)
    assert sens.d_forces["wrench"].shape == (3, 4, 6)
    # the forces are homogeneous of degree one: J w = f
    assert np.allclose(sens.d_forces["wrench"] @ w, sens.forces, atol=1e-6 * sens.value)
