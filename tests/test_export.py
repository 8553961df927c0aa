"""Answers exported (``Solution.to_dict``, ``gb.solutions_frame``), grasps saved and read back.

Grasps go to JSON or TOML by the file's suffix.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

import gripbench as gb
from gripbench.harness.sweep import build_tasks, config_from_dict
from gripbench.scenarios.files import load_grasp, save_grasp


def _pair() -> gb.Grasp:
    hard = gb.HardFinger(0.5)
    return gb.Grasp([gb.Contact((1, 0, 0), (-1, 0, 0), model=hard),
                     gb.Contact((-1, 0, 0), (1, 0, 0), model=hard)])


@pytest.fixture(scope="module")
def solutions():
    problem = gb.compile(_pair(), "socp")
    # the last: a torque about the line through both point contacts, which they cannot resist
    wrenches = np.array([[0.0, 0.0, -9.81, 0.0, 0.0, 0.0], [0.1, 0.0, -0.98, 0.0, -0.65, 0.0],
                         [0.0, 0.0, 0.0, 1.0, 0.0, 0.0]])
    return problem.solve_many(wrenches)


def test_to_dict_is_json_and_holds_the_answer(solutions):
    sol = solutions[0]
    data = json.loads(json.dumps(sol.to_dict()))
    assert data["found"] is True and data["status"] == "optimal"
    assert data["formulation"] == "socp" and data["backend"] == sol.backend
    np.testing.assert_array_equal(np.array(data["forces"]), sol.forces)
    assert data["total_normal_force"] == sol.total_normal_force
    assert data["residual"] == sol.residual and data["iterations"] == sol.iterations
    assert isinstance(data["extras"], dict)


def test_to_dict_of_an_unfound_solution(solutions):
    data = solutions[2].to_dict()
    assert data["found"] is False and data["forces"] is None
    assert data["status"] == solutions[2].status.value != "optimal"
    json.dumps(data)


def test_solutions_frame_has_one_row_per_solution(solutions):
    frame = gb.solutions_frame(solutions)
    assert isinstance(frame, pd.DataFrame) and len(frame) == 3
    assert list(frame["found"]) == [s.found for s in solutions]
    assert list(frame["status"]) == [s.status.value for s in solutions]
    np.testing.assert_array_equal(frame["total_normal_force"].to_numpy()[:2],
                                  [s.total_normal_force for s in solutions[:2]])
    m = solutions[0].forces.shape[0]
    for i in range(m):
        for j, part in enumerate(("f_n", "f_o", "f_t", "f_s")):
            column = frame[f"{part}_{i + 1}"].to_numpy()
            assert column[0] == solutions[0].forces[i, j]
            assert np.isnan(column[2])
    # the normal forces add up to the total
    normals = frame[[f"f_n_{i + 1}" for i in range(m)]].sum(axis=1)
    np.testing.assert_allclose(normals[:2], frame["total_normal_force"][:2], rtol=1e-12)


def test_solutions_frame_refuses_mixed_grasps_and_other_objects(solutions):
    flask = gb.scenarios.whirling_flask("linear").grasp
    other = gb.solve(flask, [0, 0, -9.81, 0, 0, 0], "primal_lp", J=4, K=1)
    assert other.found
    with pytest.raises(gb.InputError, match="contacts"):
        gb.solutions_frame([*solutions, other])
    with pytest.raises(gb.InputError, match="Solutions, got a dict"):
        gb.solutions_frame([{"found": True}])
    assert len(gb.solutions_frame([])) == 0


@pytest.mark.parametrize("suffix", [".json", ".toml"])
def test_save_and_load_a_grasp_round_trip(tmp_path, suffix):
    soft = gb.SoftFinger(0.2, 0.4, model="elliptical")
    grasp = gb.Grasp([
        gb.Contact((16, 0, 105), (-1, 0, 0), (0, 0, 1), model=soft),
        gb.Contact((-8, -8 * np.sqrt(3), 105), (0.5, np.sqrt(3) / 2, 0), model=gb.HardFinger(1e-3)),
        gb.Contact((-8, 8 * np.sqrt(3), 105), (0.5, -np.sqrt(3) / 2, 0), model=gb.Frictionless()),
    ])
    path = save_grasp(grasp, tmp_path / f"g{suffix}")
    if suffix == ".toml":
        assert path.read_text().startswith("[[contacts]]")
    back = load_grasp(path)
    for a, b in zip(grasp.contacts, back.contacts):
        np.testing.assert_array_equal(a.position, b.position)
        np.testing.assert_array_equal(a.normal, b.normal)
        np.testing.assert_array_equal(a.tangent, b.tangent)
        assert a.model == b.model
    np.testing.assert_array_equal(grasp.primitive_wrenches(8, 2), back.primitive_wrenches(8, 2))


def test_save_grasp_refuses_other_suffixes(tmp_path):
    grasp = gb.scenarios.whirling_flask("linear").grasp
    with pytest.raises(gb.InputError, match=r"\.json or \.toml"):
        save_grasp(grasp, tmp_path / "g.yaml")
    assert not (tmp_path / "g.yaml").exists()


def test_a_sweep_filter_may_not_drop_a_scenarios_own_models():
    config = config_from_dict({"models": ["linear", "elliptical"], "J": [4], "K": [1],
                               "scenarios": [{"name": "random", "m": [3], "n_grasps": 1,
                                              "n_wrenches": 1,
                                              "models": ["linear", "mixed"]}]})
    with pytest.raises(gb.InputError, match=r"drop \['mixed'\] from the 'random' scenario"):
        build_tasks(config)
    same = config_from_dict({"models": ["linear"], "J": [4], "K": [1],
                             "scenarios": [{"name": "random", "m": [3], "n_grasps": 1,
                                            "n_wrenches": 1, "models": ["linear"]}]})
    assert {t.model for t in build_tasks(same)} == {"linear"}
