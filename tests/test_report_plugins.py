"""``gripbench report --plugin FILE``: a user's backend runs in every sweep of the report."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import gripbench as gb
from _plugin_registry import isolated  # noqa: F401
from gripbench.harness.tasks import Method
from gripbench.studies.plugin_backends import plugin_methods
from gripbench.studies.sweeps import default_sweeps

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "linprog_backend.py"
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join(
    [str(Path(__file__).resolve().parent.parent / "src"), os.environ.get("PYTHONPATH", "")])}


def test_without_plugins_the_sweeps_are_gripbenchs_own():
    assert all(not cfg.plugins for cfg in default_sweeps(quick=False))


@pytest.mark.usefixtures("isolated")
@pytest.mark.parametrize("quick", [True, False])
def test_a_plugin_backend_joins_every_sweep(quick):
    spec = gb.load_plugin(EXAMPLE)
    mine = Method("polar_lp", "linprog")
    assert plugin_methods() == (mine,)
    for cfg in default_sweeps(quick=quick):
        assert mine in cfg.resolved_methods(), cfg.label
        assert cfg.plugins == (spec,)
        assert "polar_lp/linprog" in cfg.describe()["methods"]  # so a resume is refused


@pytest.mark.slow
def test_the_report_command_loads_the_plugin(tmp_path):
    out = tmp_path / "r"
    done = subprocess.run(
        [sys.executable, "-m", "gripbench.cli", "report", "--plugin", str(EXAMPLE), "--quick",
         "--only", "comparison", "--out", str(out), "--no-progress"],
        capture_output=True, text=True, env=ENV, timeout=900)
    assert done.returncode == 0, done.stderr
    table = pd.read_csv(out / "flask_comparison.csv")
    mine = table[table["backend"] == "linprog"]
    assert len(mine) == 2 and (mine["n_found"] == mine["n"]).all()
    assert "linprog" in (out / "report.md").read_text()


def _study_configs(quick: bool = True) -> dict[str, dict]:
    from gripbench.report.study import studies

    return {s.name: s.config(quick) for s in studies()}


RECORDING = ("comparison", "speed", "solver_matrix")
"""The studies whose tables hold a plugin's backends (docs/report.md says which do not)."""


def test_without_plugins_no_study_config_names_plugins():
    configs = _study_configs()
    assert all("plugins" not in configs[name] for name in RECORDING)


@pytest.mark.usefixtures("isolated")
def test_the_studies_with_a_plugins_backend_record_the_plugin():
    spec = gb.load_plugin(EXAMPLE)
    configs = _study_configs()
    for name in RECORDING:
        assert configs[name]["plugins"] == [spec], name
    assert "plugins" not in configs["routes"]  # the fast backend's own routes


@pytest.mark.slow
@pytest.mark.usefixtures("isolated")
def test_a_plugin_backend_joins_the_real_objects_timing_table():
    pytest.importorskip("trimesh")
    from gripbench.studies import real_objects

    assert "plugins" not in _study_configs()["real_objects"]
    spec = gb.load_plugin(EXAMPLE)
    cfg = _study_configs()["real_objects"]
    assert cfg["plugins"] == [spec] and "polar_lp/linprog" in cfg["timing"]["methods"]
    small = {**cfg, "timing": {**cfg["timing"], "m": [3], "n_wrenches": 4}}
    timing = real_objects._timing(small, progress=False)
    assert set(timing["method"]) == set(cfg["timing"]["methods"])
    assert (timing["wrenches"] == 4).all()


@pytest.mark.slow
@pytest.mark.usefixtures("isolated")
def test_a_plugin_backend_joins_the_speed_study_and_the_solver_matrix():
    from gripbench.harness.path_timing import measure_paths, summarize
    from gripbench.studies.solver_matrix import matrix_entries
    from gripbench.studies.speed import flask_paths
    from gripbench.studies.speed_scaling import linearized_paths

    gb.load_plugin(EXAMPLE)
    mine = [(m, mode) for m, mode in flask_paths() if m.backend == "linprog"]
    assert sorted(mode for _, mode in mine) == ["batch", "single"]
    assert [mode for m, mode in linearized_paths() if m.backend == "linprog"] == ["batch"]
    assert [(e.formulation, e.objective) for e in matrix_entries()
            if e.backend == "linprog"] == [("polar_lp", "sum_normal")]
    flask = gb.scenarios.whirling_flask("linear")
    _, wrenches = flask.trajectory(n_points=6)
    reference = [(m, mode) for m, mode in flask_paths() if m.label == "primal_lp/highs"]
    samples = measure_paths(flask.grasp, wrenches, J=6, K=1, repeats=1,
                            paths=[*mine, *reference], warmup=False)
    table = summarize(samples).set_index(["path", "mode"])
    for mode in ("single", "batch"):
        row = table.loc[("polar_lp/linprog", mode)]
        assert row["median_us"] > 0
    got = samples[samples.path == "polar_lp/linprog"]
    assert got.found.all() and len(got) == 2 * len(wrenches)
    primal = samples[samples.path == "primal_lp/highs"].set_index("wrench").objective
    for _, rows in got.groupby("mode"):  # the same optimum as the primal LP
        assert np.allclose(rows.set_index("wrench").objective, primal, rtol=1e-6)


@pytest.mark.slow
def test_resuming_a_folder_made_with_a_plugin_without_it_is_refused(tmp_path):
    out = tmp_path / "r"
    args = [sys.executable, "-m", "gripbench.cli", "report", "--quick", "--only",
            "comparison", "--out", str(out), "--no-progress"]
    made = subprocess.run([*args[:4], "--plugin", str(EXAMPLE), *args[4:]],
                          capture_output=True, text=True, env=ENV, timeout=900)
    assert made.returncode == 0, made.stderr
    again = subprocess.run([*args, "--resume"], capture_output=True, text=True, env=ENV,
                           timeout=900)
    assert again.returncode != 0
    assert "another configuration" in again.stderr and "linprog_backend" in again.stderr
