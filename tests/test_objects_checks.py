"""gripbench.objects against independent references: pieces of decompositions, wrenches, bad input.

Each test here once failed: a piece wound inside out was accepted with a wrong mass, a
decomposition whose pieces share an edge was refused as "not watertight", a gravity
direction of huge norm gave a zero wrench, and bad arguments escaped as raw numpy errors.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

import gripbench as gb

trimesh = pytest.importorskip("trimesh")
go = pytest.importorskip("gripbench.objects")


def _box(extents, at=(0.0, 0.0, 0.0)):
    box = trimesh.creation.box(extents)
    box.apply_translation(at)
    return box


def test_a_piece_wound_inside_out_is_turned_outward_not_subtracted():
    # three touching boxes, the small one wound inside out: its signed volume would be
    # subtracted from the others' (mass 1.875 kg instead of 2.125 kg)
    small = _box((0.05, 0.05, 0.05), (-0.075, 0, 0))
    small.invert()
    parts = [small, _box((0.1, 0.1, 0.1)), _box((0.1, 0.1, 0.1), (0.1, 0, 0))]
    obj = go.from_mesh(trimesh.util.concatenate(parts))
    mass = 1000 * (2 * 0.1 ** 3 + 0.05 ** 3)
    assert obj.mass == pytest.approx(mass, rel=1e-12)
    com = 1000 * (0.05 ** 3 * -0.075 + 0.1 ** 3 * 0.1) / mass
    np.testing.assert_allclose(obj.center_of_mass, [com, 0, 0], atol=1e-14)
    assert all(p.volume > 0 for p in obj.pieces)
    # every face normal points out of the object: a probe along it leaves every piece
    centers = obj.mesh.triangles_center
    exterior = obj.is_exterior(centers, obj.mesh.face_normals)
    probe = centers[exterior] + 1e-4 * obj.size * obj.mesh.face_normals[exterior]
    assert not np.any([p.contains(probe) for p in obj.pieces])


def test_two_touching_boxes_one_inside_out_are_one_body_not_zero_volume():
    inverted = _box((0.1, 0.1, 0.1), (0.1, 0, 0))
    inverted.invert()
    obj = go.from_mesh(trimesh.util.concatenate([_box((0.1, 0.1, 0.1)), inverted]))
    assert obj.mass == pytest.approx(2.0, rel=1e-12)
    np.testing.assert_allclose(obj.center_of_mass, [0.05, 0, 0], atol=1e-14)
    expected = np.diag([2 / 12 * 0.02, 2 / 12 * 0.05, 2 / 12 * 0.05])  # a 0.2 x 0.1 x 0.1 box
    np.testing.assert_allclose(obj.inertia, expected, rtol=1e-10, atol=1e-16)


def test_a_decomposition_whose_pieces_share_an_edge_is_one_body():
    # random/230: 49 closed convex pieces, two of which meet along an edge; welding the
    # whole file's vertices made that edge one of four faces ("not watertight")
    obj = go.load("random/230")
    path = os.path.join(go.extra.data_path(), "random_urdfs", "230", "230.obj")
    raw = trimesh.load(path, force="mesh", process=False)
    pieces = raw.split(only_watertight=False)
    for p in pieces:
        p.merge_vertices(merge_tex=True, merge_norm=True)
    assert len(obj.pieces) == len(pieces) == 49
    volume = 0.015 ** 3 * sum(p.volume for p in pieces)  # the URDF's scale
    assert sum(p.volume for p in obj.pieces) == pytest.approx(volume, rel=1e-9)
    assert 0.99 * volume < obj.volume <= volume  # less what two pieces share


def test_a_mesh_with_an_open_edge_is_still_refused_by_the_reader(tmp_path):
    box = _box((0.1, 0.1, 0.1))
    other = _box((0.1, 0.1, 0.1), (0.1, 0, 0))
    opened = trimesh.Trimesh(other.vertices, other.faces[:-1], process=False)
    path = tmp_path / "two_one_open.obj"
    trimesh.util.concatenate([box, opened]).export(path)
    with pytest.raises(gb.InputError, match="not watertight"):
        go.load(path)


@pytest.fixture(scope="module")
def duck():
    return go.load("duck")


@pytest.mark.parametrize("direction", [(1e300, 1e300, 0.0), (1e-200, 0.0, -1e-200)])
def test_gravity_of_a_huge_or_tiny_direction_vector_is_still_the_weight(duck, direction):
    w = duck.gravity_wrench(direction)
    d = np.array(direction) / np.abs(direction).max()
    np.testing.assert_allclose(w[:3], duck.mass * 9.81 * d / np.linalg.norm(d), rtol=1e-12)
    assert np.linalg.norm(w[:3]) == pytest.approx(duck.weight, rel=1e-12)
    np.testing.assert_array_equal(w[3:], 0.0)


def test_gravity_is_the_weight_the_contacts_balance(duck):
    # gripbench's convention: G f + w_ext = 0; the weight points down, the fingers push up
    grasp = go.sample_grasps(duck, n_fingers=3, n=1, seed=4)[0]
    sol = gb.solve(grasp, duck.gravity_wrench(), formulation="socp")
    assert sol.found
    pushed = sum(f[0] * c.normal + f[1] * c.tangent + f[2] * c.binormal
                 for f, c in zip(sol.forces, grasp.contacts))
    np.testing.assert_allclose(pushed, [0, 0, duck.weight], rtol=1e-5, atol=1e-7 * duck.weight)


BAD = [
    ("load", {"scale": object()}, "scale"),
    ("load", {"scale": 1e300}, "scale"),
    ("load", {"density": True}, "density"),
    ("gravity", {"direction": "abc"}, "direction"),
    ("gravity", {"g": "x"}, "g must"),
    ("gravity", {"g": None}, "g must"),
    ("disturbances", {"seed": -1}, "seed"),
    ("disturbances", {"seed": "a"}, "seed"),
    ("disturbances", {"seed": 1.5}, "seed"),
    ("disturbances", {"force_scale": None}, "force_scale"),
    ("disturbances", {"torque_scale": "x"}, "torque_scale"),
    ("disturbances", {"n": 10 ** 12}, "n must"),
    ("held", {"seed": -1}, "seed"),
    ("exterior", {}, "points"),
    ("sample", {"seed": -1}, "seed"),
    ("sample", {"seed": "a"}, "seed"),
    ("sample", {"closure_J": 2}, "J must"),
    ("sample", {"n": 10 ** 9}, "n must be an integer <="),
    ("sample", {"n_fingers": 10 ** 6}, "more than the .* surface points"),
    ("sample", {"closure_J": "a", "closure": "linearized"}, "J must"),
    ("default_model", {"mu": "a"}, "mu"),
    ("default_model", {"obj": "duck"}, "RigidObject"),
    ("plot", {"forces": [["a"] * 4] * 3}, "forces"),
    ("plot", {"forces": np.full((3, 4), np.nan)}, "forces"),
    ("plot", {"ax": "x"}, "ax"),
    ("pick", {"n": -1}, r"n \(objects\) must"),
    ("cases", {"objects": 0}, "objects"),
    ("cases", {"objects": []}, "objects"),
    ("cases", {"m": "a"}, r"m \(fingers per grasp\) must"),
]


@pytest.mark.parametrize("call, kwargs, words", BAD,
                         ids=[f"{c}-{'-'.join(k)}" for c, k, _ in BAD])
def test_bad_arguments_are_input_errors_that_name_them(duck, call, kwargs, words):
    import matplotlib

    matplotlib.use("Agg")
    from gripbench.objects.scenario import objects_cases, pick_objects

    grasp = go.sample_grasps(duck, n_fingers=3, n=1, seed=0)[0]
    calls = {
        "load": lambda: go.load("duck", **kwargs),
        "gravity": lambda: duck.gravity_wrench(**kwargs),
        "disturbances": lambda: duck.disturbances(**{"n": 3, **kwargs}),
        "held": lambda: duck.held_wrenches(3, **kwargs),
        "exterior": lambda: duck.is_exterior([1.0, 2.0], [1.0]),
        "sample": lambda: go.sample_grasps(duck, **{"n": 1, **kwargs}),
        "default_model": lambda: go.default_model(**{"obj": duck, **kwargs}),
        "plot": lambda: go.plot_grasp(duck, grasp, **kwargs),
        "pick": lambda: pick_objects(**kwargs),
        "cases": lambda: objects_cases(**{"objects": ["duck"], "n_wrenches": 1, **kwargs}),
    }
    with pytest.raises(gb.InputError, match=words):
        calls[call]()


def test_a_mesh_wound_inside_out_gives_inward_contact_normals():
    # trimesh's invert() keeps its cached face normals: the object's normals pointed out of
    # it, and every sampled contact "pushed" from inside (a pulling grasp, force-closure all
    # the same since closure does not see the sign of all the cones at once)
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=0.05)
    inside_out = trimesh.Trimesh(sphere.vertices, sphere.faces[:, ::-1])
    assert inside_out.volume < 0
    obj = go.from_mesh(inside_out)
    assert obj.volume == pytest.approx(-inside_out.volume)
    normals = obj.mesh.face_normals
    np.testing.assert_allclose(normals, trimesh.triangles.normals(obj.mesh.triangles)[0],
                               atol=1e-12)
    assert np.all(np.einsum("ij,ij->i", normals, obj.mesh.triangles_center) > 0)
    for method in ("surface", "antipodal"):
        for grasp in go.sample_grasps(obj, n_fingers=3, n=2, seed=0, method=method):
            for c in grasp.contacts:  # the centre of mass is the sphere's: inward is -p
                assert c.position @ c.normal < -0.9 * np.linalg.norm(c.position)


def test_overlapping_pieces_count_their_common_volume_once():
    # two boxes overlapping by 2 mm (less than the 2 % of the size refused): their union is
    # a 0.198 x 0.1 x 0.1 box; adding the pieces' mass properties counted 2e-5 m^3 twice
    d = 0.002
    union = trimesh.util.concatenate([_box((0.1, 0.1, 0.1)),
                                      _box((0.1, 0.1, 0.1), (0.1 - d, 0, 0))])
    obj = go.from_mesh(union)
    a, b, c = 0.2 - d, 0.1, 0.1
    mass = 1000 * a * b * c
    assert obj.mass == pytest.approx(mass, rel=1e-12)
    np.testing.assert_allclose(obj.center_of_mass, [(0.1 - d) / 2, 0, 0], atol=1e-15)
    expected = mass / 12 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    np.testing.assert_allclose(obj.inertia, expected, rtol=1e-10, atol=1e-16)


def test_touching_pieces_have_no_overlap_and_add_up():
    obj = go.from_mesh(trimesh.util.concatenate([_box((0.1, 0.1, 0.1)),
                                                 _box((0.1, 0.1, 0.1), (0.1, 0, 0))]))
    assert obj.overlaps == ()
    assert obj.mass == pytest.approx(2.0, rel=1e-12)


@pytest.mark.slow
def test_a_many_piece_decomposition_subtracts_the_overlap_a_monte_carlo_count_finds():
    # random/444: 63 convex pieces; points uniform in each piece, counted in the later ones
    obj = go.load("random/444")
    rng = np.random.default_rng(0)
    twice, spread = 0.0, 0.0
    for i, a in enumerate(obj.pieces):
        points = rng.uniform(*a.bounds, size=(20_000, 3))
        points = points[a.contains(points)]
        later = [b for b in obj.pieces[i + 1:]
                 if np.all(b.bounds[0] < a.bounds[1]) and np.all(a.bounds[0] < b.bounds[1])]
        for b in later:
            share = b.contains(points).mean()
            twice += share * a.volume
            spread += share * (1 - share) / len(points) * a.volume ** 2
    summed = sum(p.volume for p in obj.pieces)
    assert twice > 0.003 * summed  # the pieces' sum counted 0.3 % or more twice
    assert summed - obj.volume == pytest.approx(twice, abs=4 * np.sqrt(spread) + 0.05 * twice)


def test_a_urdf_naming_a_missing_mesh_is_an_input_error(tmp_path):
    urdf = tmp_path / "part.urdf"
    urdf.write_text('<robot name="part"><link name="base"><visual><geometry>'
                    '<mesh filename="part.obj" scale="1 1 1"/></geometry></visual></link>'
                    '</robot>')
    with pytest.raises(gb.InputError, match=r"names the mesh file 'part.obj'.*does not exist"):
        go.load(urdf)


def test_a_rotated_mesh_gives_the_rotated_grasp_linearized_cones_included():
    # the contact tangents (which orient the polyhedral cones) came from the world's z axis:
    # the same grasp on a rotated mesh had another LP optimum
    from scipy.spatial.transform import Rotation

    obj = go.load("duck")
    R = Rotation.from_euler("xyz", [0.9, -0.4, 2.2]).as_matrix()
    T = np.eye(4)
    T[:3, :3] = R
    moved = go.from_mesh(obj.mesh.copy().apply_transform(T), name="moved")
    w = obj.held_wrenches(2, seed=3)
    for ga, gm in zip(go.sample_grasps(obj, n_fingers=3, n=2, seed=6),
                      go.sample_grasps(moved, n_fingers=3, n=2, seed=6)):
        for a, b in zip(ga.contacts, gm.contacts):
            np.testing.assert_allclose(b.tangent, R @ a.tangent, atol=1e-9)
            np.testing.assert_allclose(b.normal, R @ a.normal, atol=1e-9)
        for wi in w:
            wm = np.concatenate([R @ wi[:3], R @ wi[3:]])
            lp = gb.solve(ga, wi, formulation="polar_lp", J=4, K=1)
            lpm = gb.solve(gm, wm, formulation="polar_lp", J=4, K=1)
            assert lp.found == lpm.found
            if lp.found:
                assert lpm.total_normal_force == pytest.approx(lp.total_normal_force,
                                                               rel=1e-6)


def test_gravity_wrench_is_minus_what_gripbench_dynamics_asks_of_the_hand_at_rest(duck):
    from scipy.spatial.transform import Rotation

    body = duck.rigid_body()
    for R in Rotation.random(5, random_state=1).as_matrix():
        hand = body.required_wrench(R, np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3))
        down = R.T @ np.array([0.0, 0.0, -1.0])  # gravity seen in the object frame
        np.testing.assert_allclose(duck.gravity_wrench(down), -hand, rtol=1e-12,
                                   atol=1e-12 * duck.weight)


def test_non_finite_or_absurdly_large_meshes_are_input_errors():
    box = _box((0.1, 0.1, 0.1))
    v = box.vertices.copy()
    v[0, 0] = np.nan
    with pytest.raises(gb.InputError, match="non-finite vertex"):
        go.from_mesh(trimesh.Trimesh(v, box.faces, process=False))
    with pytest.raises(gb.InputError, match="not an object in metres"):  # was OverflowError
        go.from_mesh(trimesh.Trimesh(box.vertices * 1e150, box.faces, process=False))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["random/230", "random/444"])
def test_no_contact_lies_under_a_thin_layer_of_another_piece(name):
    # a point on one piece's face covered by a neighbour thinner than the 1 % probe was
    # taken for the outer surface: about 1 % of the pool lay inside the object
    obj = go.load(name)
    grasps = go.sample_grasps(obj, n_fingers=1, n=300, seed=1, method="surface",
                              closure=None)
    p = np.array([g.contacts[0].position for g in grasps]) + obj.center_of_mass
    outward = -np.array([g.contacts[0].normal for g in grasps])
    probe = p + 1e-4 * obj.size * outward
    assert not np.any([piece.contains(probe) for piece in obj.pieces])
