"""Solver failures are Solutions that say why (HiGHS, a cvxpy exception); HiGHS prints nothing."""

from __future__ import annotations

import subprocess
import sys

import pytest

import gripbench as gb

W = [0.1, 0.0, -0.98, 0.0, -0.65, 0.0]


@pytest.mark.slow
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


def test_cvxpy_backend_exception_becomes_a_failed_solution(flask_grasp, monkeypatch):
    g = flask_grasp()
    prob = gb.compile(g, "socp", "cvxpy")

    def broken(*args, **kwargs):
        raise ArithmeticError("backend blew up")

    monkeypatch.setattr(prob.problem, "solve", broken)
    sol = prob.solve([0.1, 0, -0.98, 0, -0.65, 0])
    assert not sol.found
    assert sol.status is gb.Status.SOLVER_FAILED
    assert "backend blew up" in sol.message
