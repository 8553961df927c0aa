"""Scenario registry, random force-closure grasps and grasp/wrench files."""

from __future__ import annotations

import json

import numpy as np
import pytest

import gripbench as gb
from gripbench.scenarios import (
    Case,
    get_scenario,
    load_grasp,
    load_grasps,
    load_wrenches,
    random_geometry,
    random_grasp,
    random_wrenches,
    register_scenario,
    save_grasp,
    scenarios,
)


def test_builtin_scenarios_are_listed():
    assert {"flask", "random", "file"} <= set(scenarios())


def test_unknown_scenario_names_the_known_ones():
    with pytest.raises(gb.UnknownNameError, match="flask"):
        get_scenario("no-such-scenario")


def test_flask_scenario_matches_the_flask_trajectory():
    (case,) = get_scenario("flask", n_points=7)
    flask = gb.scenarios.whirling_flask("elliptical")
    times, wrenches = flask.trajectory(7)
    np.testing.assert_array_equal(case.wrenches, wrenches)
    np.testing.assert_array_equal(case.info["times"], times)
    assert case.models == ("linear", "elliptical")
    grasp = case.grasp("elliptical")
    np.testing.assert_allclose(grasp.grasp_matrix(), flask.grasp.grasp_matrix())
    assert all(m.model == "elliptical" for m in grasp.models)
    assert all(m.model == "linear" for m in case.grasp("linear").models)


def test_random_scenario_is_seeded():
    a = get_scenario("random", m=[3, 5], n_grasps=2, n_wrenches=4, seed=7)
    b = get_scenario("random", m=[3, 5], n_grasps=2, n_wrenches=4, seed=7)
    c = get_scenario("random", m=[3, 5], n_grasps=2, n_wrenches=4, seed=8)
    assert [x.id for x in a] == ["m03-g000", "m03-g001", "m05-g000", "m05-g001"]
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x.wrenches, y.wrenches)
        np.testing.assert_array_equal(
            x.grasp("linear").grasp_matrix(), y.grasp("linear").grasp_matrix()
        )
    assert not np.allclose(a[0].wrenches, c[0].wrenches)


@pytest.mark.parametrize("m", [2, 3, 10, 50])
@pytest.mark.parametrize("model", ["linear", "elliptical", "mixed"])
def test_random_grasps_are_force_closure(m, model):
    rng = np.random.default_rng(m)
    grasp = random_grasp(m, rng, model=model)
    assert grasp.m == m
    assert gb.force_closure(grasp, J=4, K=1)
    # nested refinement keeps force closure
    assert gb.force_closure(grasp, J=8, K=2)


@pytest.mark.parametrize("model", ["linear", "elliptical", "mixed"])
def test_random_grasps_pass_the_exact_test(model):
    for m in (2, 3, 10):
        grasp = random_grasp(m, np.random.default_rng(m), model=model)
        assert gb.force_closure(grasp, exact=True)  # inscribed cones: linearized yes => yes


def test_random_geometry_frames_and_coefficients():
    rng = np.random.default_rng(3)
    geo = random_geometry(20, rng, models=("linear", "hard"), radius=50.0,
                          mu_range=(0.3, 0.4), mu_s_range=(0.02, 0.05), tilt=0.5)
    np.testing.assert_allclose(np.linalg.norm(geo.positions, axis=1), 50.0)
    np.testing.assert_allclose(np.linalg.norm(geo.normals, axis=1), 1.0)
    np.testing.assert_allclose(np.sum(geo.normals * geo.tangents, axis=1), 0.0, atol=1e-12)
    # inward normals tilted by less than half the friction angle
    inward = -geo.positions / 50.0
    angle = np.arccos(np.clip(np.sum(inward * geo.normals, axis=1), -1, 1))
    assert np.all(angle <= 0.5 * np.arctan(geo.mu) + 1e-12)
    assert np.all((geo.mu >= 0.3) & (geo.mu <= 0.4))
    assert np.all((geo.mu_s >= 0.02 * 50) & (geo.mu_s <= 0.05 * 50))
    kinds = {type(m).__name__ for m in geo.grasp("mixed").models}
    assert kinds <= {"HardFinger", "SoftFinger"}


def test_two_hard_fingers_are_rejected():
    with pytest.raises(gb.InputError, match="no force-closure grasp"):
        random_grasp(2, np.random.default_rng(0), model="hard", max_tries=20)


def test_random_wrenches_have_torque_dominated_rows():
    W, dominated = random_wrenches(400, np.random.default_rng(1), radius=2.0,
                                   torque_fraction=0.25)
    assert W.shape == (400, 6)
    assert 60 < dominated.sum() < 140
    ratio = np.linalg.norm(W[:, 3:], axis=1) / np.linalg.norm(W[:, :3], axis=1)
    assert np.median(ratio[dominated]) > 10 * np.median(ratio[~dominated])


def test_register_a_user_scenario():
    @register_scenario("test-antipodal")
    def antipodal(*, seed=0, n=3):
        rng = np.random.default_rng(seed)
        grasp = gb.Grasp.from_arrays([(-1, 0, 0), (1, 0, 0)], [(1, 0, 0), (-1, 0, 0)],
                                     gb.SoftFinger(0.5, 0.1))
        return [Case("pair", rng.standard_normal((n, 6)), {"given": grasp})]

    (case,) = get_scenario("test-antipodal", n=5, seed=1)
    assert case.wrenches.shape == (5, 6)
    assert case.grasp().m == 2
    assert "test-antipodal" in scenarios()


def test_registering_a_taken_scenario_name_is_an_error_unless_replace(monkeypatch):
    from gripbench.scenarios import registry

    monkeypatch.setattr(registry, "_SCENARIOS", dict(registry._SCENARIOS))
    assert {"flask", "random", "random-exact", "file"} <= set(scenarios())

    flask = registry._SCENARIOS["flask"]

    def other(*, seed=0):
        return flask(n_points=2)

    with pytest.raises(gb.InputError, match="already registered"):
        register_scenario("flask")(other)
    register_scenario("flask", replace=True)(other)
    (case,) = get_scenario("flask")
    assert case.wrenches.shape == (2, 6)


def test_case_rejects_bad_wrenches():
    grasp = gb.scenarios.whirling_flask().grasp
    with pytest.raises(gb.InputError):
        Case("bad", np.zeros((3, 5)), {"given": grasp})


def test_grasp_file_round_trip(tmp_path):
    flask = gb.scenarios.whirling_flask("elliptical")
    path = save_grasp(flask.grasp, tmp_path / "flask.json")
    back = load_grasp(path)
    np.testing.assert_allclose(back.grasp_matrix(), flask.grasp.grasp_matrix())
    assert back.models == flask.grasp.models


def test_toml_grasps_with_default_and_per_contact_models(tmp_path):
    text = """
model = { type = "soft", mu = 0.5, mu_s = 0.1, friction = "elliptical" }

[[grasps]]
id = "pair"
[[grasps.contacts]]
position = [-1, 0, 0]
normal = [1, 0, 0]
[[grasps.contacts]]
position = [1, 0, 0]
normal = [-1, 0, 0]
tangent = [0, 0, 1]
model = { type = "hard", mu = 0.4 }
"""
    path = tmp_path / "g.toml"
    path.write_text(text)
    grasps = load_grasps(path)
    assert list(grasps) == ["pair"]
    models = grasps["pair"].models
    assert models[0] == gb.SoftFinger(0.5, 0.1, "elliptical")
    assert models[1] == gb.HardFinger(0.4)


def test_grasp_file_errors_are_input_errors(tmp_path):
    path = tmp_path / "g.json"
    path.write_text(json.dumps({"contacts": [{"position": [0, 0, 0], "normal": [1, 0, 0]}]}))
    with pytest.raises(gb.InputError, match="no model"):
        load_grasp(path)
    path.write_text(json.dumps({"contacts": [{"position": [0, 0, 0], "normal": [1, 0, 0],
                                              "model": {"type": "rubber"}}]}))
    with pytest.raises(gb.InputError, match="unknown contact model"):
        load_grasp(path)


def test_wrench_files(tmp_path):
    W = np.arange(18, dtype=float).reshape(3, 6) / 7
    np.save(tmp_path / "w.npy", W)
    np.testing.assert_array_equal(load_wrenches(tmp_path / "w.npy"), W)
    csv = tmp_path / "w.csv"
    body = "\n".join(",".join(repr(float(v)) for v in r) for r in W)
    csv.write_text("fx,fy,fz,tx,ty,tz\n" + body)
    np.testing.assert_array_equal(load_wrenches(csv), W)
    bad = tmp_path / "bad.csv"
    bad.write_text("1,2,3\n")
    with pytest.raises(gb.InputError):
        load_wrenches(bad)


def test_file_scenario(tmp_path):
    flask = gb.scenarios.whirling_flask()
    save_grasp(flask.grasp, tmp_path / "flask.json")
    _, W = flask.trajectory(5)
    np.save(tmp_path / "w.npy", W)
    (case,) = get_scenario("file", grasps=tmp_path / "flask.json", wrenches=tmp_path / "w.npy")
    assert case.models == ("given",)
    np.testing.assert_array_equal(case.wrenches, W)


def test_random_exact_scenario_keeps_grasps_the_coarse_linearization_refuses():
    cases = get_scenario("random-exact", m=[3], n_grasps=10, n_wrenches=1,
                         models=["linear"])
    grasps = [c.grasp("linear") for c in cases]
    assert all(gb.force_closure(g, exact=True) for g in grasps)
    refused = [g for g in grasps if not gb.force_closure(g, J=4, K=1)]
    assert refused  # drawn by the exact test only: some fail the linearized one
