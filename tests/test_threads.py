"""One compiled problem used from several threads: calls take turns, nothing is lost.

Each backend runs in a child process, so that a solver crashing under two threads (HiGHS
and OSQP segfaulted before the lock) fails the test instead of killing the test run.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

SCRIPT = r'''
import sys
import threading
import numpy as np
import gripbench as gb
from gripbench.scenarios import whirling_flask

formulation, backend = sys.argv[1], sys.argv[2]
grasp = whirling_flask(model="elliptical").grasp
problem = gb.compile(grasp, formulation, backend, J=8, K=2)
wrenches = np.random.default_rng(0).normal(size=(60, 6))
alone = problem.solve_many(wrenches)
assert all(s.found for s in alone), [s.status for s in alone]
reference = np.array([s.total_normal_force for s in alone])
answers = {}
errors = []


def single(k):
    try:
        answers[k] = [problem.solve(w) for w in wrenches]
    except BaseException as exc:
        errors.append(repr(exc))


def batch(k):
    try:
        answers[k] = [s for chunk in np.array_split(wrenches, 6)
                      for s in problem.solve_many(chunk)]
    except BaseException as exc:
        errors.append(repr(exc))


threads = [threading.Thread(target=single if k % 2 else batch, args=(k,)) for k in range(6)]
for t in threads:
    t.start()
for t in threads:
    t.join()
assert not errors, errors
assert sorted(answers) == list(range(6))
for k, sols in answers.items():
    assert len(sols) == len(wrenches)
    lost = [(i, s.status.value, s.message[:60]) for i, s in enumerate(sols) if not s.found]
    assert not lost, (k, lost)
    np.testing.assert_allclose([s.total_normal_force for s in sols], reference, rtol=1e-6)
print("ok")
'''


@pytest.mark.slow
@pytest.mark.parametrize(("formulation", "backend"), [
    ("polar_lp", "highs"), ("primal_lp", "highs"), ("qp", "osqp"), ("socp", "clarabel"),
    ("socp", "cvxpy"), ("polar_lp", "fast"), ("socp", "batch"), ("qp", "qpsolvers"),
    ("qp", "daqp"),
])
def test_one_problem_solved_from_six_threads_gives_the_single_threaded_answers(
        formulation, backend):
    run = subprocess.run([sys.executable, "-c", SCRIPT, formulation, backend],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, f"exit {run.returncode}\n{run.stdout[-2000:]}\n{run.stderr[-3000:]}"
    assert run.stdout.strip().endswith("ok")


def test_solve_and_solve_many_keep_their_names_and_docstrings():
    from gripbench.programs import CompiledProblem

    assert CompiledProblem.solve.__name__ == "solve"
    assert "one external wrench" in (CompiledProblem.solve.__doc__ or "")
    assert CompiledProblem.solve_many.__name__ == "solve_many"
