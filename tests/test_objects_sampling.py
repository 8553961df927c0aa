"""Grasps sampled on meshes: on the surface, inward normals, seeded, closure, invariances."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import gripbench as gb

trimesh = pytest.importorskip("trimesh")
go = pytest.importorskip("gripbench.objects")


@pytest.fixture(scope="module")
def bunny():
    return go.load("bunny")


@pytest.fixture(scope="module")
def blob():
    return go.load("random/000")  # a convex decomposition: five touching pieces


def _inside(obj, points):
    """Inside the object: inside one of its pieces (each closed, convex for the blob)."""
    return np.any([piece.contains(points) for piece in obj.pieces], axis=0)


@pytest.mark.parametrize("method", ["antipodal", "surface"])
@pytest.mark.parametrize("name", ["bunny", "blob"])
def test_contacts_lie_on_the_surface_with_inward_normals(request, name, method):
    obj = request.getfixturevalue(name)
    grasps = go.sample_grasps(obj, n_fingers=3, n=4, seed=5, method=method)
    for grasp in grasps:
        p = np.array([c.position for c in grasp.contacts]) + obj.center_of_mass
        n = np.array([c.normal for c in grasp.contacts])
        _, dist, tri = obj.mesh.nearest.on_surface(p)
        assert dist.max() <= 1e-12 * obj.size
        np.testing.assert_allclose(n, -obj.mesh.face_normals[tri], atol=1e-9)
        eps = 1e-3 * obj.size
        assert _inside(obj, p + eps * n).all()  # inward: into the object
        assert not _inside(obj, p - eps * n).any()
        assert obj.is_exterior(p, -n).all()  # not on a face where two pieces touch


def test_object_frame_has_the_centre_of_mass_as_origin(bunny):
    shift = np.array([1.5, -2.0, 0.7])  # the mesh's own origin far from the object
    far = go.from_mesh(bunny.mesh.copy().apply_translation(shift), name="far")
    np.testing.assert_allclose(far.center_of_mass, bunny.center_of_mass + shift, atol=1e-12)
    a = go.sample_grasps(bunny, n_fingers=2, n=2, seed=2)
    b = go.sample_grasps(far, n_fingers=2, n=2, seed=2)
    for ga, gf in zip(a, b):
        np.testing.assert_allclose([c.position for c in gf.contacts],
                                   [c.position for c in ga.contacts], atol=1e-9)


def test_same_seed_same_grasps_other_seed_other_grasps(blob):
    a = go.sample_grasps(blob, n_fingers=3, n=3, seed=11)
    b = go.sample_grasps(blob, n_fingers=3, n=3, seed=11)
    c = go.sample_grasps(blob, n_fingers=3, n=3, seed=12)
    pos = [np.array([k.position for k in g.contacts]) for g in a]
    for g, q in zip(b, pos):
        np.testing.assert_array_equal([k.position for k in g.contacts], q)
    assert not np.allclose([k.position for k in c[0].contacts], pos[0])


def test_antipodal_pairs_lie_in_each_others_friction_cones(bunny):
    model = gb.SoftFinger(0.3, 0.001, "elliptical")
    for grasp in go.sample_grasps(bunny, n_fingers=2, n=5, seed=0, model=model):
        (a, b) = grasp.contacts
        line = (b.position - a.position) / np.linalg.norm(b.position - a.position)
        half = np.arctan(0.3)
        assert a.normal @ line >= np.cos(half) - 1e-9
        assert b.normal @ -line >= np.cos(half) - 1e-9


@pytest.mark.parametrize("m", [2, 3, 5])
def test_grasps_kept_by_the_exact_test_pass_it(blob, m):
    for grasp in go.sample_grasps(blob, n_fingers=m, n=3, seed=m, closure="exact"):
        assert gb.force_closure(grasp, exact=True)


def test_grasps_kept_by_the_linearized_test_pass_it(bunny):
    for grasp in go.sample_grasps(bunny, n_fingers=3, n=3, seed=1, closure="linearized"):
        assert gb.force_closure(grasp, J=4, K=1)
        assert gb.force_closure(grasp, J=8, K=1)  # a nested refinement


def _exact(grasp, wrench):
    sol = gb.solve(grasp, wrench, formulation="socp")
    assert sol.found
    return sol.total_normal_force


def test_rigid_motion_moves_the_sampled_contacts_and_keeps_the_optima(bunny):
    R = Rotation.from_euler("xyz", [0.4, -1.1, 2.0]).as_matrix()
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, (0.3, -0.2, 0.5)
    moved = go.from_mesh(bunny.mesh.copy().apply_transform(T), name="moved")
    w = bunny.held_wrenches(3, seed=4)
    a = go.sample_grasps(bunny, n_fingers=3, n=2, seed=9)
    b = go.sample_grasps(moved, n_fingers=3, n=2, seed=9)
    for ga, gb_ in zip(a, b):
        pa = np.array([c.position for c in ga.contacts])
        pb = np.array([c.position for c in gb_.contacts])
        np.testing.assert_allclose(pb, pa @ R.T, atol=1e-9 * bunny.size)
        for wi in w:
            wm = np.concatenate([R @ wi[:3], R @ wi[3:]])
            assert _exact(gb_, wm) == pytest.approx(_exact(ga, wi), rel=1e-6)
        # the LP too, with the contact frames moved along (the grasp's own rigid motion)
        lp = gb.solve(ga, w[0], formulation="polar_lp", J=16, K=2)
        lpm = gb.solve(ga.moved(R, (0.3, -0.2, 0.5)),
                       np.concatenate([R @ w[0][:3], R @ w[0][3:] + np.cross(
                           (0.3, -0.2, 0.5), R @ w[0][:3])]),
                       formulation="polar_lp", J=16, K=2)
        if lp.found:
            assert lpm.total_normal_force == pytest.approx(lp.total_normal_force, rel=1e-6)


def test_scaling_the_object_scales_the_contacts_and_keeps_the_optima(blob):
    s = 3.0
    big = go.from_mesh(blob.mesh.copy().apply_scale(s), name="big")
    a = go.sample_grasps(blob, n_fingers=3, n=2, seed=7)
    b = go.sample_grasps(big, n_fingers=3, n=2, seed=7)  # default model: mu_s grows by s
    w = blob.held_wrenches(3, seed=2)
    for ga, gbig in zip(a, b):
        pa = np.array([c.position for c in ga.contacts])
        np.testing.assert_allclose([c.position for c in gbig.contacts], s * pa,
                                   atol=1e-9 * big.size)
        assert gbig.contacts[0].model.mu_s == pytest.approx(s * ga.contacts[0].model.mu_s)
        for wi in w:
            ws = np.concatenate([wi[:3], s * wi[3:]])  # torques scale with length
            assert _exact(gbig, ws) == pytest.approx(_exact(ga, wi), rel=1e-6)


def test_max_tries_message_says_how_many_and_why(bunny):
    # hard point fingers, two of them, are never force-closure
    with pytest.raises(go.SamplingError, match=r"found 0 of 2 .*refused: .*not force-closure"):
        go.sample_grasps(bunny, n_fingers=2, n=2, model=gb.HardFinger(0.5), max_tries=20)


@pytest.mark.parametrize("kwargs, words", [
    ({"n_fingers": 0}, "n_fingers"), ({"n_fingers": 2.5}, "n_fingers"),
    ({"n": 0}, "n must"), ({"method": "grid"}, "method"), ({"closure": "maybe"}, "closure"),
    ({"n_fingers": 1}, "one contact"), ({"max_tries": 0}, "max_tries"),
    ({"model": "soft"}, "ContactModel"),
])
def test_bad_sampling_arguments_are_input_errors(bunny, kwargs, words):
    with pytest.raises(gb.InputError, match=words):
        go.sample_grasps(bunny, **kwargs)


def test_single_contacts_without_closure(bunny):
    grasps = go.sample_grasps(bunny, n_fingers=1, n=3, closure=None, method="surface")
    assert [g.m for g in grasps] == [1, 1, 1]


def test_plot_grasp_draws_mesh_contacts_cones_and_forces(bunny):
    import matplotlib

    matplotlib.use("Agg")
    grasp = go.sample_grasps(bunny, n_fingers=3, n=1, seed=3)[0]
    sol = gb.solve(grasp, bunny.gravity_wrench(), formulation="socp")
    ax = go.plot_grasp(bunny, grasp, sol.forces)
    assert len(ax.collections) >= 1 + 3  # the surface, the contacts, the arrows
    assert len(ax.lines) == 3 * 5  # a rim and four spokes per cone
    with pytest.raises(gb.InputError, match="shape"):
        go.plot_grasp(bunny, grasp, np.zeros((2, 4)))


def test_objects_scenario_builds_cases_for_bench():
    one = gb.scenarios.get_scenario("objects", objects="duck", m=3, n_wrenches=1)
    assert [c.id for c in one] == ["duck-m03-g000"]
    cases = gb.scenarios.get_scenario("objects", objects=["duck", "random/001"], m=[3],
                                      n_wrenches=2)
    assert [c.id for c in cases] == ["duck-m03-g000", "random-001-m03-g000"]
    assert set(cases[0].models) == {"linear", "elliptical"}
    g = cases[0].grasp("elliptical")
    assert gb.force_closure(g, exact=True)
    assert cases[0].wrenches.shape == (2, 6)
    with pytest.raises(gb.InputError, match="unexpected keyword"):
        gb.scenarios.get_scenario("objects", fingers=3)
