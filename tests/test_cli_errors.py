"""Bad command lines and sweep configurations are errors before any work starts.

A misspelled model, a model list given as a string, values of the wrong type, a method
listed twice and models for file grasps were silently no-ops or misread; a sweep whose tasks
fail exited 0; bad ``speed`` flags are usage errors before any timing.
"""

from __future__ import annotations

import pandas as pd
import pytest

import gripbench as gb
from gripbench import cli
from gripbench.harness.store import ResultStore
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


def test_methods_that_cannot_be_built_are_an_error_before_any_work(tmp_path, capsys):
    config = tmp_path / "sweep.toml"  # a misspelled option and a misspelled solver
    config.write_text('J = [4]\nK = [1]\ntiming = false\nmodels = ["linear"]\n'
                      'methods = [{method = "polar_lp/highs", recovry = "nnls"}, '
                      '"qp/qpsolvers/osqpp", "primal_lp"]\n'
                      '[[scenarios]]\nname = "flask"\nn_points = 2\n'
                      '[[scenarios]]\nname = "random"\nm = [3]\nn_grasps = 1\n'
                      'n_wrenches = 1\n')
    out = tmp_path / "r.csv"
    code = cli.main(["bench", "--config", str(config), "--out", str(out), "--no-progress"])
    assert code == 2
    err = capsys.readouterr().err
    assert "cannot be built, nothing was run" in err
    assert "'recovry' for polar_lp/highs; known: J, K, recovery" in err
    assert "'osqpp' is not available" in err and "osqp" in err.split("'osqpp'")[1]
    assert "primal_lp" not in err  # the good method is not blamed
    assert not out.exists()  # no task ran


@pytest.mark.slow
def test_a_sweep_with_failed_tasks_exits_nonzero(tmp_path, capsys):
    import _sweep_funcs  # registers a scenario whose grasps make their tasks crash

    out = tmp_path / "r.csv"
    code = cli.main(["bench", "--scenario", _sweep_funcs.POISON_SCENARIO, "--J", "4", "--K",
                     "1", "--methods", "primal_lp", "--no-timing", "--no-progress", "--out",
                     str(out)])
    assert code == 1
    err = capsys.readouterr().err
    assert "2 of 5 tasks failed" in err and "injected failure" in err
    assert len(ResultStore(out).done_keys()) == 3  # the other tasks are kept

@pytest.mark.parametrize(("change", "words"), [
    ({"J": 4}, "'J' must be a list"),
    ({"methods": "polar_lp"}, "'methods' must be a list of methods"),
    ({"reference": 3}, "'reference' must be a method name"),
    ({"modes": "single"}, "'modes' must be a list"),
    ({"label": 3}, "'label' must be a string"),
    ({"scenarios": [{"n_points": 2}]}, r"scenario 1 .* needs a name"),
    ({"scenarios": [3]}, "scenario 1 must be a name or a table"),
    ({"scenarios": [{"name": "flask", "npoints": 2}]},
     "has no parameter.* 'npoints'; known: seed, n_points"),
    ({"scenarios": [{"name": "flask", "n_points": "x"}]}, "scenario 'flask': invalid literal"),
])
def test_toml_values_of_the_wrong_type_are_input_errors(change, words):
    with pytest.raises(gb.InputError, match=words):
        build_tasks(config_from_dict({**FLASK, **change}))


def test_a_file_scenario_without_its_files_is_an_input_error(tmp_path, capsys):
    code = cli.main(["bench", "--scenario", "file", "--out", str(tmp_path / "r.csv")])
    assert code == 2
    assert "'grasps', 'wrenches' (--grasps and --wrenches" in capsys.readouterr().err


def _models_help() -> str:
    bench = next(a for a in cli.build_parser()._actions if a.dest == "command").choices["bench"]
    return next(a for a in bench._actions if a.dest == "models").help


@pytest.mark.slow
def test_the_models_the_help_lists_are_accepted(tmp_path):
    known = ("linear", "elliptical", "hard", "mixed")
    flags, *config_clauses = _models_help().split(";")
    on_the_command_line = [m for m in known if m in flags]
    assert on_the_command_line
    for model in on_the_command_line:  # as the help says: --scenario flask/random --models m
        assert cli.main(["bench", "--scenario", "flask", "--n-points", "2", "--scenario",
                         "random", "--m", "3", "--n-grasps", "1", "--n-wrenches", "1",
                         "--models", model, "--J", "4", "--K", "1", "--methods", "polar_lp",
                         "--no-timing", "--no-progress", "--out",
                         str(tmp_path / f"{model}.csv")]) == 0
    for model in (m for m in known if any(m in clause for clause in config_clauses)):
        random = {"name": "random", "m": [3], "n_grasps": 1, "n_wrenches": 1,
                  "models": [model]}
        tasks = build_tasks(config_from_dict({**FLASK, "scenarios": [random],
                                              "models": [model]}))
        assert [t.model for t in tasks] == [model]


def _bench(out, *flags):
    return cli.main(["bench", "--scenario", "flask", "--n-points", "2", "--K", "1",
                     "--methods", "polar_lp/highs", "--no-timing", "--no-progress", "--out",
                     str(out), *flags])


@pytest.mark.slow
@pytest.mark.parametrize("name", ["r.csv", "r.parquet"])
def test_a_sweep_of_another_configuration_does_not_mix_into_a_store(name, tmp_path, capsys):
    out = tmp_path / name
    assert _bench(out, "--J", "4") == 0
    before = ResultStore(out).read()
    assert _bench(out, "--J", "4") == 0  # the same sweep resumes (nothing to do)
    capsys.readouterr()
    assert _bench(out, "--J", "4", "8") == 2
    err = capsys.readouterr().err
    assert "holds rows of the sweep 'sweep' with another configuration (J [4] there, [4, 8] " \
           "now)" in err and "another --out" in err
    pd.testing.assert_frame_equal(ResultStore(out).read(), before)  # nothing was added
    assert _bench(tmp_path / ("new" + out.suffix), "--J", "4", "8") == 0  # a new file is fine


@pytest.mark.parametrize(("flags", "words"), [
    (["-J", "2"], "J must be >= 3, got 2"),
    (["--repeats", "-1"], "--repeats must be at least 1, got -1"),
    (["--n-points", "0"], "--n-points must be at least 1, got 0"),
])
def test_bad_speed_flags_are_errors_before_any_timing(flags, words, monkeypatch, capsys):
    from gripbench import cli

    monkeypatch.setattr("gripbench.studies.speed.flask_speed_ratio",
                        lambda *a, **k: pytest.fail("timing began"))
    assert cli.main(["speed", *flags]) == 2
    assert words in capsys.readouterr().err
