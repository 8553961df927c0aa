"""Plugins checked before a sweep runs: a metric that breaks, a scenario that returns non-cases."""

from __future__ import annotations

import numpy as np
import pytest

import gripbench as gb
from _plugin_registry import isolated  # noqa: F401
from gripbench.cli import main
from gripbench.harness import row_metrics
from gripbench.harness.sweep import ScenarioSpec, SweepConfig, parse_methods, run_sweep

BENCH = ["bench", "--scenario", "flask", "--n-points", "3", "--J", "6", "--K", "1",
         "--methods", "polar_lp/highs", "--no-timing", "--no-progress"]


def _flask_config() -> SweepConfig:
    return SweepConfig((ScenarioSpec.make("flask", n_points=3),), J=(6,), K=(1,),
                       methods=parse_methods(["polar_lp/highs"]), timing=False)


@pytest.mark.slow
@pytest.mark.usefixtures("isolated")
def test_a_metric_that_raises_stops_the_sweep_before_it_runs(tmp_path, capsys):
    @gb.register_metric("broken_share")
    def broken(rows):
        return rows["no_such_column"] / rows["optimum"]

    out = tmp_path / "rows.csv"
    with pytest.raises(gb.PluginError, match=r"(?s)nothing was run.*broken_share: metric "
                                             r"'broken_share' raised KeyError: 'no_such_"):
        run_sweep(_flask_config(), out, progress=False)
    assert not out.exists()
    assert main([*BENCH, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "gripbench: error: per-row metric(s) fail" in err and "Traceback" not in err
    assert not out.exists()


@pytest.mark.slow
@pytest.mark.usefixtures("isolated")
def test_a_metric_returning_words_stops_the_sweep(tmp_path):
    @gb.register_metric("wordy")
    def wordy(rows):
        return ["high"] * len(rows)

    with pytest.raises(gb.PluginError, match="wordy: metric 'wordy' returned non-numeric"):
        run_sweep(_flask_config(), tmp_path / "rows.csv", progress=False)


@pytest.mark.slow
@pytest.mark.usefixtures("isolated")
def test_good_metrics_pass_the_preflight_and_are_computed():
    @gb.register_metric("excess")
    def excess(rows):
        return rows["optimum"] - rows["exact_optimum"]

    rows = row_metrics.add_metrics(run_sweep(_flask_config(), progress=False))
    assert len(rows) == 6 and rows.found.all()  # 3 wrenches, both soft-finger models
    np.testing.assert_allclose(rows.excess, rows.optimum - rows.exact_optimum)
    assert (rows.excess >= -1e-9).all()


@pytest.mark.slow
@pytest.mark.usefixtures("isolated")
def test_a_metric_raising_on_stored_rows_is_a_plugin_error_naming_it():
    rows = run_sweep(_flask_config(), progress=False)  # the metric comes after the sweep

    @gb.register_metric("late")
    def late(rows):
        raise ZeroDivisionError("no rows like these")

    with pytest.raises(gb.PluginError, match="metric 'late' raised ZeroDivisionError") as info:
        row_metrics.add_metrics(rows)
    assert isinstance(info.value.__cause__, ZeroDivisionError)


NOT_CASES = {
    "strings": lambda **_: ["a", "b"],
    "none": lambda **_: None,
    "one_case_not_a_list": None,  # filled below: a bare Case
    "dicts": lambda **_: [{"id": "x"}],
}


@pytest.mark.usefixtures("isolated")
@pytest.mark.parametrize("kind", sorted(NOT_CASES))
def test_a_scenario_returning_non_cases_is_an_input_error(tmp_path, capsys, kind):
    flask = gb.scenarios.get_scenario("flask", n_points=2)[0]
    factory = NOT_CASES[kind] or (lambda **_: flask)
    gb.register_scenario(f"odd-{kind}")(factory)
    with pytest.raises(gb.InputError, match=rf"scenario 'odd-{kind}' returned .*"
                                            r"not a (list of Cases|Case)"):
        gb.scenarios.get_scenario(f"odd-{kind}")
    out = tmp_path / "rows.csv"
    code = main(["bench", "--scenario", f"odd-{kind}", "--methods", "polar_lp/highs",
                 "--no-timing", "--no-progress", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and f"scenario 'odd-{kind}' returned" in err and "Traceback" not in err
    assert not out.exists()


@pytest.mark.usefixtures("isolated")
def test_a_scenario_factory_that_raises_is_a_plugin_error_naming_it():
    @gb.register_scenario("crashing")
    def crashing(*, seed=0):
        raise RuntimeError("the mesh file is gone")

    with pytest.raises(gb.PluginError, match="scenario 'crashing' raised RuntimeError: the mesh"):
        gb.scenarios.get_scenario("crashing")
