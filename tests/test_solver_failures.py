"""Group 8 of the hostile-input review: messages, the HiGHS banner, CSV diagnostics."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import gripbench as gb
from gripbench.scenarios.files import load_wrenches

W = [0.1, 0.0, -0.98, 0.0, -0.65, 0.0]


def test_highs_prints_nothing_to_stdout():
    script = ("import gripbench as gb, numpy as np\n"
              "from gripbench.programs.lp import primal_lp, polar_lp\n"
              "g = gb.Grasp([gb.Contact((1, 0, 0), (-1, 0, 0), model=gb.HardFinger(0.5))])\n"
              "gb.solve(g, [1, 0, 0, 0, 0, 0], 'primal_lp')\n")
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == ""


@pytest.mark.parametrize("formulation", ["polar_lp", "primal_lp"])
def test_highs_failure_says_what_happened(flask_grasp, formulation):
    sol = gb.solve(flask_grasp(), W, formulation, highs_options={"simplex_iteration_limit": 0})
    assert not sol.found
    assert sol.status is gb.Status.SOLVER_FAILED
    assert "HiGHS stopped with model status" in sol.message
    assert sol.backend_status in sol.message


@pytest.mark.parametrize(("text", "words"), [
    ("fx,fy,fz,tx,ty\n1,2,3,4,5,6\n", "header has 5 column"),
    ("1 2 3 4 5 6\n", "separate the six numbers with commas"),
    ("1;2;3;4;5;6\n", "separate the six numbers with commas"),
    ("1,2,3,4,5,6,\n", "trailing comma"),
    ("1,2,3,4,5\n", "expected 6 comma-separated numbers, got 5"),
])
def test_wrench_csv_diagnostics_name_the_problem(tmp_path, text, words):
    path = tmp_path / "w.csv"
    path.write_text(text)
    with pytest.raises(gb.InputError, match=words):
        load_wrenches(path)


def test_npy_of_objects_is_refused(tmp_path):
    path = tmp_path / "w.npy"
    np.save(path, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    with pytest.raises(gb.InputError, match="numeric"):
        load_wrenches(path)
