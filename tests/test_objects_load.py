"""gripbench.objects: the catalogue, loading, mass properties against closed forms, bad input."""

from __future__ import annotations

import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest

import gripbench as gb

trimesh = pytest.importorskip("trimesh")
go = pytest.importorskip("gripbench.objects")


def test_catalog_lists_the_named_objects_and_the_thousand_random_ones():
    names = go.catalog()
    assert {"bunny", "duck", "teddy"} <= set(names)
    assert sum(n.startswith("random/") for n in names) == 1000
    assert names == sorted(set(names), key=names.index)  # no duplicates


def test_catalogue_object_takes_the_urdf_scale_in_si_units():
    obj = go.load("random/000")
    raw = trimesh.load(obj.source, force="mesh")
    np.testing.assert_allclose(obj.mesh.extents, raw.extents * 0.015, rtol=1e-12)
    assert obj.scale == (0.015, 0.015, 0.015)
    assert 0.01 < obj.size < 1.0 and 0.01 < obj.mass < 2.0


def test_box_mass_properties_equal_the_closed_form():
    a, b, c, rho = 0.2, 0.1, 0.05, 700.0
    center = np.array([0.3, -0.1, 0.05])
    box = trimesh.creation.box((a, b, c), transform=trimesh.transformations.translation_matrix(
        center))
    obj = go.from_mesh(box, density=rho)
    mass = rho * a * b * c
    assert obj.mass == pytest.approx(mass, rel=1e-12)
    np.testing.assert_allclose(obj.center_of_mass, center, atol=1e-15)
    expected = mass / 12 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    np.testing.assert_allclose(obj.inertia, expected, rtol=1e-10, atol=1e-15 * mass)


def test_sphere_mesh_mass_properties_equal_the_closed_form():
    r, rho = 0.04, 1200.0
    center = np.array([0.01, 0.02, -0.03])
    sphere = trimesh.creation.icosphere(subdivisions=6, radius=r)
    sphere.apply_translation(center)
    obj = go.from_mesh(sphere, density=rho)
    mass = rho * 4 / 3 * np.pi * r ** 3
    # the inscribed polyhedron of 81920 faces: within 2e-4 of the sphere's closed forms
    assert obj.mass == pytest.approx(mass, rel=2e-4)
    np.testing.assert_allclose(obj.center_of_mass, center, atol=1e-12)
    np.testing.assert_allclose(obj.inertia, np.eye(3) * 0.4 * mass * r * r, rtol=5e-4,
                               atol=1e-6 * mass * r * r)


def test_gravity_and_disturbances_scale_with_weight_and_size():
    obj = go.load("duck")
    w = obj.gravity_wrench((0, 0, -2.0))
    np.testing.assert_allclose(w, [0, 0, -obj.mass * 9.81, 0, 0, 0])
    d = obj.disturbances(200, seed=3, force_scale=0.5, torque_scale=0.5)
    assert d.shape == (200, 6)
    np.testing.assert_array_equal(d, obj.disturbances(200, seed=3))
    f, t = np.linalg.norm(d[:, :3], axis=1), np.linalg.norm(d[:, 3:], axis=1)
    assert f.max() <= 0.5 * obj.weight and f.max() > 0.4 * obj.weight
    assert t.max() <= 0.25 * obj.weight * obj.size and t.max() > 0.2 * obj.weight * obj.size
    held = obj.held_wrenches(50, seed=1)
    assert np.all(np.linalg.norm(held[:, :3], axis=1) >= 0.5 * obj.weight - 1e-12)


def test_non_watertight_mesh_is_an_input_error_that_says_why(tmp_path):
    box = trimesh.creation.box((0.1, 0.1, 0.1))
    opened = trimesh.Trimesh(box.vertices, box.faces[:-1], process=False)
    path = tmp_path / "open.stl"
    opened.export(path)
    with pytest.raises(gb.InputError, match=r"not watertight.*mass"):
        go.load(path)


def test_two_separate_bodies_are_not_one_object():
    a = trimesh.creation.box((0.05, 0.05, 0.05))
    b = trimesh.creation.box((0.05, 0.05, 0.05))
    b.apply_translation((0.3, 0, 0))
    with pytest.raises(gb.InputError, match="not a single body"):
        go.from_mesh(trimesh.util.concatenate([a, b]))


def test_overlapping_pieces_are_refused():
    a = trimesh.creation.box((0.1, 0.1, 0.1))
    b = trimesh.creation.box((0.1, 0.1, 0.1))
    b.apply_translation((0.05, 0, 0))
    with pytest.raises(gb.InputError, match="overlap"):
        go.from_mesh(trimesh.util.concatenate([a, b]))


def test_missing_path_and_unknown_name(tmp_path):
    with pytest.raises(gb.InputError, match="does not exist"):
        go.load(tmp_path / "nothing.obj")
    with pytest.raises(gb.UnknownNameError, match="did you mean 'bunny'"):
        go.load("bunnny")
    with pytest.raises(gb.UnknownNameError, match="random/012"):
        go.load("random/12")


@pytest.mark.parametrize("kwargs", [{"density": -1.0}, {"density": 0.0},
                                    {"density": float("nan")}, {"scale": -0.1},
                                    {"scale": (1.0, 0.0, 1.0)}, {"scale": "big"}])
def test_negative_density_or_scale_is_an_input_error(kwargs):
    with pytest.raises(gb.InputError):
        go.load("duck", **kwargs)


def test_a_mesh_in_millimetres_warns_and_scale_fixes_it(tmp_path):
    box = trimesh.creation.box((80.0, 40.0, 20.0))  # mm, as CAD exports it
    path = tmp_path / "part_mm.stl"
    box.export(path)
    with pytest.warns(gb.GripbenchWarning, match="millimetres"):
        go.load(path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        obj = go.load(path, scale=0.001)
    assert obj.size == pytest.approx(np.sqrt(0.08 ** 2 + 0.04 ** 2 + 0.02 ** 2))  # diameter
    assert obj.mass == pytest.approx(1000 * 0.08 * 0.04 * 0.02)


@pytest.mark.slow
def test_without_the_extra_the_error_names_it():
    code = textwrap.dedent("""
        import sys

        class Block:
            def find_spec(self, name, path=None, target=None):
                if name.split(".")[0] in ("trimesh", "pybullet_data", "pybullet"):
                    raise ImportError("blocked: " + name)
                return None

        sys.meta_path.insert(0, Block())
        import gripbench as gb
        import gripbench.objects as go
        for call in (lambda: go.catalog(), lambda: go.load("bunny")):
            try:
                call()
            except gb.InputError as exc:
                assert isinstance(exc, go.MissingExtraError), type(exc)
                print(exc)
            else:
                raise SystemExit("no error")
        from gripbench.studies import real_objects
        print(real_objects.config(False))
    """)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 3
    assert all('pip install "gripbench[objects]"' in line for line in lines), lines
    assert "skipped" in lines[2]


@pytest.mark.slow
def test_import_gripbench_imports_no_mesh_package():
    code = ("import sys, gripbench, gripbench.objects, gripbench.report; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('trimesh', 'pybullet_data', 'embreex', 'rtree')))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"
