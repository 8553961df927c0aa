"""Group 5 of the hostile-input review: the sweep is validated before work starts.

A misspelled model, a model list given as a string, values of the wrong type, a method
listed twice and models for file grasps were silently no-ops or misread; a sweep whose tasks
fail exited 0.
"""

from __future__ import annotations

import pytest

import gripbench as gb
from gripbench import cli
from gripbench.harness.sweep import ScenarioSpec, SweepConfig, build_tasks, config_from_dict

FLASK = {"scenarios": [{"name": "flask", "n_points": 2}], "J": [4], "K": [1]}


@pytest.mark.parametrize(("change", "words"), [
    ({"models": ["linaer"]}, "'linaer'; known: elliptical, linear"),
    ({"models": "linear"}, "models must be a list"),
    ({"timing": "no"}, "'timing' must be true or false"),
    ({"seed": 1.7}, "'seed' must be an integer"),
    ({"methods": ["polar_lp/highs", "polar_lp/highs"]}, "listed twice: polar_lp/highs"),
])
def test_bad_sweep_settings_are_input_errors(change, words):
    with pytest.raises(gb.InputError, match=words):
        build_tasks(config_from_dict({**FLASK, **change}))


def test_models_for_file_grasps_are_refused(tmp_path):
    grasps = tmp_path / "g.json"
    grasps.write_text('{"model": {"type": "hard", "mu": 0.5}, "contacts": ['
                      '{"position": [1, 0, 0], "normal": [-1, 0, 0]},'
                      '{"position": [-1, 0, 0], "normal": [1, 0, 0]}]}')
    wrenches = tmp_path / "w.csv"
    wrenches.write_text("1,0,0,0,0,0\n")
    spec = ScenarioSpec.make("file", grasps=str(grasps), wrenches=str(wrenches))
    with pytest.raises(gb.InputError, match="models do not apply"):
        build_tasks(SweepConfig((spec,), models=("linear",), J=(4,), K=(1,)))


def test_a_sweep_with_failed_tasks_exits_nonzero(tmp_path, capsys):
    config = tmp_path / "sweep.toml"  # a misspelled option: every task fails
    config.write_text('J = [4]\nK = [1]\ntiming = false\nmodels = ["linear"]\n'
                      'methods = [{method = "polar_lp/highs", recovry = "nnls"}]\n'
                      '[[scenarios]]\nname = "flask"\nn_points = 2\n')
    code = cli.main(["bench", "--config", str(config), "--out", str(tmp_path / "r.csv"),
                     "--no-progress"])
    assert code == 1
    err = capsys.readouterr().err
    assert "1 of 1 tasks failed" in err and "recovry" in err
