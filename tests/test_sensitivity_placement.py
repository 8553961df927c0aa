"""Gradient steps of contacts on a sphere: the surface gradient and the steps' bookkeeping."""

from __future__ import annotations

import numpy as np
import pytest

import gripbench as gb
from gripbench.analysis.placement import (
    epsilon_quality,
    peak_force,
    sphere_steps,
    surface_gradient,
)


def _on_sphere(grasp, center, radius, moves):
    """Move each contact along the sphere by the tangent vector ``moves[i]`` (exactly)."""
    contacts = []
    for c, d in zip(grasp.contacts, moves):
        u = c.position + d - center
        u /= np.linalg.norm(u)
        n = -u
        o = c.tangent - (c.tangent @ n) * n
        contacts.append(gb.Contact(position=center + radius * u, normal=n,
                                   tangent=o / np.linalg.norm(o), model=c.model))
    return gb.Grasp(contacts)


@pytest.fixture
def flask_on_sphere():
    flask = gb.scenarios.whirling_flask("elliptical")
    grasp = flask.grasp
    center = grasp.centroid.copy()
    radius = float(np.linalg.norm(grasp.contacts[0].position - center))
    return flask, grasp, center, radius


@pytest.mark.parametrize("objective", ["force", "epsilon"])
def test_surface_gradient_is_the_derivative_along_the_sphere(objective, flask_on_sphere):
    flask, grasp, center, radius = flask_on_sphere
    if objective == "force":
        evaluate = peak_force(flask.external_wrench(0.4)[None, :])
    else:
        # the flask's grasp is symmetric, so its epsilon's minimizer is not unique: move the
        # contacts off the symmetry first (a smooth point)
        moves = np.random.default_rng(4).normal(size=(grasp.m, 3)) * 2.0
        normals = np.array([c.normal for c in grasp.contacts])
        moves -= np.einsum("ij,ij->i", moves, normals)[:, None] * normals
        grasp = _on_sphere(grasp, center, radius, moves)
        evaluate = epsilon_quality(radius, exact=False, J=8, K=2)
        q = gb.grasp_quality(grasp, torque_scale=radius, J=8, K=2, gradient=True)
        assert q.smooth, q.gradient_notes
    g = surface_gradient(grasp, evaluate(grasp).gradient, radius)
    rng = np.random.default_rng(0)
    for _ in range(3):
        d = rng.normal(size=(grasp.m, 3))
        d -= np.einsum("ij,ij->i", d, [c.normal for c in grasp.contacts])[:, None] * \
            np.array([c.normal for c in grasp.contacts])  # tangent moves
        h = 1e-3
        # a move of h d on the sphere; central differences cancel the curvature's O(h) term
        plus = evaluate(_on_sphere(grasp, center, radius, h * d)).value
        minus = evaluate(_on_sphere(grasp, center, radius, -h * d)).value
        fd = (plus - minus) / (2 * h)
        # to 1e-4 of the natural scale |g| |d| (the solver's own accuracy over h is ~1e-5)
        assert abs(float(np.sum(g * d)) - fd) <= 1e-4 * np.linalg.norm(g) * np.linalg.norm(d)


def test_sphere_steps_only_accept_improvements(flask_on_sphere):
    flask, grasp, center, radius = flask_on_sphere
    _, wrenches = flask.trajectory(8)
    run = sphere_steps(grasp, center, radius, peak_force(wrenches), n_steps=3, step=2.0)
    assert len(run.values) >= 2
    assert np.all(np.diff(run.values) < 0)
    for moved in run.grasps:
        for c in moved.contacts:
            assert np.linalg.norm(c.position - center) == pytest.approx(radius, rel=1e-12)
            assert np.allclose(c.normal, -(c.position - center) / radius, atol=1e-12)
    # the peak force of the last grasp, solved again from scratch
    last = gb.compile(run.grasps[-1], "socp").solve_many(wrenches)
    assert max(s.objective for s in last) == pytest.approx(run.values[-1], rel=1e-6)


def test_sphere_steps_refuse_contacts_off_the_sphere(flask_on_sphere):
    flask, grasp, center, radius = flask_on_sphere
    with pytest.raises(gb.InputError, match="sphere"):
        sphere_steps(grasp, center, radius * 1.1, peak_force(flask.external_wrench(0.1)))
