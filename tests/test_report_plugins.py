"""``gripbench report --plugin FILE``: a user's backend runs in every sweep of the report."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

import gripbench as gb
from _plugin_registry import isolated  # noqa: F401
from gripbench.harness.tasks import Method
from gripbench.report.runs import default_sweeps, plugin_methods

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
