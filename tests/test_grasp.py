"""Contacts and grasps: frames, contact matrices, primitive wrenches, coefficient map, errors."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import gripbench as gb

SOFT = gb.SoftFinger(mu=0.2, mu_s=0.4)


def test_frame_is_right_handed_with_t_equal_n_cross_o():
    c = gb.Contact(position=(1, 2, 3), normal=(0, -1, 0), tangent=(1, 0, 0), model=SOFT)
    np.testing.assert_array_equal(c.binormal, np.cross(c.normal, c.tangent))
    np.testing.assert_allclose(c.frame.T @ c.frame, np.eye(3), atol=1e-15)
    assert np.linalg.det(c.frame) == pytest.approx(1.0)


@pytest.mark.parametrize(
    "normal", [(1, 0, 0), (0, 0, 1), (0, 0, -1), (0.6, 0, 0.8), (0, 0.8, -0.6)]
)
def test_default_tangent_is_deterministic_and_orthonormal(normal):
    a = gb.Contact(position=(0, 0, 0), normal=normal, model=SOFT)
    b = gb.Contact(position=(5, 5, 5), normal=normal, model=SOFT)
    np.testing.assert_array_equal(a.tangent, b.tangent)
    assert a.tangent @ a.normal == pytest.approx(0.0, abs=1e-15)
    assert np.linalg.norm(a.tangent) == pytest.approx(1.0)


def test_default_tangent_is_z_for_horizontal_normals():
    c = gb.Contact(position=(16, 0, 105), normal=(-1, 0, 0), model=SOFT)
    np.testing.assert_array_equal(c.tangent, [0, 0, 1])


def test_contact_matrix_columns_follow_eq_3():
    r, n, o = np.array([1.0, 2.0, 3.0]), np.array([0.0, 0.0, -1.0]), np.array([1.0, 0.0, 0.0])
    G = gb.Contact(position=r, normal=n, tangent=o, model=SOFT).contact_matrix()
    t = np.cross(n, o)
    expected = np.vstack(
        [np.column_stack([n, o, t, np.zeros(3)]),
         np.column_stack([np.cross(r, n), np.cross(r, o), np.cross(r, t), n])]
    )
    np.testing.assert_array_equal(G, expected)


@pytest.mark.parametrize("J,K", [(10, 1), (4, 3), (8, 2)])
def test_primitive_wrenches_are_G_times_edges(J, K):
    models = [gb.SoftFinger(0.3, 0.2, "elliptical"), gb.HardFinger(0.5), gb.Frictionless()]
    grasp = gb.Grasp.from_arrays([(1, 0, 0), (0, 1, 0), (0, 0, 1)],
                                 [(-1, 0, 0), (0, -1, 0), (0, 0, -1)], models)
    lin = grasp.linearize(J, K)
    assert lin.W.shape == (6, (2 * J * K - J + 2) + J + 1) == (6, grasp.n_primitives(J, K))
    for col in range(lin.n_primitives):
        i, j = lin.contact_of_column[col], lin.edge_of_column[col]
        expected = grasp.contact_matrices()[i] @ models[i].edges(J, K)[j]
        np.testing.assert_allclose(lin.W[:, col], expected, rtol=0, atol=1e-14)


def test_flask_has_36_primitive_wrenches_at_J10_K1(flask_grasp):
    assert flask_grasp(SOFT).primitive_wrenches(J=10, K=1).shape == (6, 36)


def test_forces_from_coefficients_reproduce_W_lambda(flask_grasp):
    grasp = flask_grasp(gb.SoftFinger(0.2, 0.4, "elliptical"))
    lin = grasp.linearize(6, 2)
    lam = np.random.default_rng(3).uniform(0, 1, lin.n_primitives)
    forces = lin.forces(lam)
    assert forces.shape == (3, 4)
    np.testing.assert_allclose(grasp.wrench(forces), lin.W @ lam, rtol=1e-13, atol=1e-12)
    # eq. (12): the normal force of a contact is the sum of its coefficients
    for i in range(3):
        assert forces[i, 0] == pytest.approx(lam[lin.contact_of_column == i].sum())


def test_moved_grasp_transforms_wrenches_as_a_rigid_motion(random_sphere_grasp):
    rng = np.random.default_rng(0)
    grasp = random_sphere_grasp(rng, 4, gb.HardFinger(0.6))
    R = Rotation.from_rotvec([0.3, -0.5, 0.9]).as_matrix()
    p = np.array([0.2, -1.0, 3.0])
    moved = grasp.moved(R, p)
    W, W2 = grasp.primitive_wrenches(6, 1), moved.primitive_wrenches(6, 1)
    forces, torques = R @ W[:3], R @ W[3:]
    np.testing.assert_allclose(W2[:3], forces, atol=1e-12)
    np.testing.assert_allclose(W2[3:], torques + np.cross(p, forces.T).T, atol=1e-12)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"normal": (0, 0, 0)}, "zero vector"),
        ({"normal": (2, 0, 0)}, "unit vector"),
        ({"normal": (np.nan, 0, 1)}, "finite"),
        ({"normal": (1, 0)}, "shape"),
        ({"position": (0, np.inf, 0)}, "finite"),
        ({"position": "here"}, "numeric"),
        ({"tangent": (1, 0, 0)}, "orthogonal"),
        ({"tangent": (0, 0, 2)}, "unit vector"),
        ({"model": "soft"}, "model must be"),
    ],
)
def test_bad_contacts_raise_input_error(kwargs, match):
    args = {"position": (0, 0, 1), "normal": (1, 0, 0), "tangent": None, "model": SOFT} | kwargs
    with pytest.raises(gb.InputError, match=match):
        gb.Contact(**args)


def test_bad_grasps_raise_input_error(flask_grasp):
    with pytest.raises(gb.InputError, match="at least one"):
        gb.Grasp([])
    with pytest.raises(gb.InputError, match=r"gripbench\.Contact"):
        gb.Grasp([(0, 0, 0)])
    grasp = flask_grasp(SOFT)
    with pytest.raises(gb.InputError, match="rotation"):
        grasp.moved(np.diag([1.0, 1.0, -1.0]), np.zeros(3))
    with pytest.raises(gb.InputError, match="shape"):
        grasp.linearize(10, 1).forces(np.ones(5))
    with pytest.raises(gb.InputError, match="shape"):
        grasp.wrench(np.ones((2, 4)))


def test_grasp_pickles_without_its_caches():
    import pickle

    grasp = gb.scenarios.whirling_flask("elliptical").grasp
    W = grasp.primitive_wrenches(16, 8)
    G = grasp.grasp_matrix()
    clone = pickle.loads(pickle.dumps(grasp))
    assert clone is not grasp and len(pickle.dumps(grasp)) < W.nbytes
    np.testing.assert_array_equal(clone.primitive_wrenches(16, 8), W)
    np.testing.assert_array_equal(clone.grasp_matrix(), G)
    assert clone.models == grasp.models
    assert clone.linearize(16, 8) is clone.linearize(16, 8)  # cached again after unpickling
