"""The examples/ folder runs: the plugin sweep, and the installable plugin package."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from _plugin_registry import isolated  # noqa: F401
from gripbench.cli import main

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


@pytest.mark.slow
@pytest.mark.usefixtures("isolated")
def test_the_example_sweep_runs_with_its_plugin_and_its_report_renders(tmp_path, capsys):
    out = tmp_path / "linprog.csv"
    assert main(["bench", "--config", str(EXAMPLES / "sweep.toml"), "--no-progress",
                 "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    rows = pd.read_csv(out)
    assert set(rows.method) == {"polar_lp/linprog", "polar_lp/fast", "socp/clarabel"}
    assert rows.found.all(), rows[~rows.found].message.unique()
    lp = rows[rows.formulation == "polar_lp"]
    by = lp.pivot_table(index=["scenario", "case", "model", "wrench", "J", "K"],
                        columns="backend", values="optimum")
    assert (abs(by["linprog"] - by["fast"]) <= 1e-7 * by["fast"]).all()
    assert (lp.rel_error >= -1e-7).all()
    assert "polar_lp/linprog" in printed
    assert main(["report", "--from", str(out), "--out", str(tmp_path / "report")]) == 0
    report = (tmp_path / "report" / "report.md").read_text()
    assert "polar_lp/linprog" in report


INSTALLED = r'''
import sys
import gripbench as gb
assert "gripbench_linprog" not in sys.modules
assert "linprog" in gb.backends("polar_lp"), gb.backends("polar_lp")
assert "gripbench_linprog.backend" not in sys.modules  # listed by path, not imported
from gripbench.testing import check_backend
print(check_backend("polar_lp", "linprog"))
'''


@pytest.mark.slow
def test_the_example_package_is_found_through_its_entry_point_once_installed(tmp_path):
    target = tmp_path / "site"
    pip = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target",
         str(target), str(EXAMPLES / "gripbench_linprog")],
        capture_output=True, text=True, timeout=600,
    )
    assert pip.returncode == 0, pip.stderr[-3000:]
    assert list(target.glob("gripbench_linprog-0.1.0.dist-info/entry_points.txt"))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(target),
                                                       os.environ.get("PYTHONPATH", "")]))
    run = subprocess.run([sys.executable, "-c", INSTALLED], env=env, cwd=tmp_path,
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    assert "polar_lp/linprog (lp, rtol=1e-06) passes" in run.stdout


def _run_example(name: str, *args: str) -> str:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(ROOT / "src"), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.run([sys.executable, str(EXAMPLES / name), *args], capture_output=True,
                          text=True, timeout=600, env=env)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc.stdout


def _squeezes(printed: str) -> list[float]:
    return [float(line.split()[1]) for line in printed.splitlines()
            if line.startswith("squeeze ")]


@pytest.mark.slow
def test_the_mujoco_example_holds_checks_and_prints_the_squeeze():
    pytest.importorskip("mujoco")
    printed = _run_example("mujoco_hold.py", "2", "8")
    assert printed.count("ForceCheck  ok: balanced and inside every cone") == 2
    low, high = _squeezes(printed)
    assert 1 < low < high  # more grip, more squeeze over the least total normal force


@pytest.mark.slow
def test_the_pybullet_example_holds_and_its_pyramid_run_violates_the_cone():
    pytest.importorskip("pybullet")
    printed = _run_example("pybullet_hold.py", "3")
    checks = printed.split("ForceCheck  ")[1:]
    assert len(checks) == 2
    assert checks[0].startswith("ok") and "outside its cone" not in checks[0]
    assert checks[1].startswith("NOT ok") and checks[1].count("<- outside its cone") >= 1
    assert "enableConeFriction off" in checks[1]
