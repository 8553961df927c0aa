"""The conformance kit: reference optima, check_backend on every backend, the pytest plugin."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import gripbench as gb
from _plugin_registry import isolated  # noqa: F401
from gripbench.testing import cases, check_backend
from gripbench.testing.cases import CLOSED_FORM

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"

BUILTIN = [f"{f}/{b}" for f in gb.formulations() for b in gb.backends(f)]
CASES = [c.name for c in cases()]

# Failures of built-in backends that check_backend found, left to the owners of the code
# (strict: the test fails once they are fixed, so the mark is removed then).
KNOWN: dict[tuple[str, str], str] = {}


def _total(sol) -> float:
    forces = sol.forces if sol.found else sol.extras.get("rejected_forces")
    return float(forces[:, 0].sum()) if forces is not None else np.nan


def test_reference_optima_agree_with_a_second_solver(gripbench_case):
    """Clarabel-direct exact optima against cvxpy; HiGHS primal LP optima against the polar LP.

    A closed-form case is checked against the solvers' forces whether or not they pass
    verification (see the torque round-off failure below).
    """
    c = gripbench_case
    exact, lp = c.exact_optima, c.lp_optima()
    closed = c.name in CLOSED_FORM
    cvx = [_total(s) if closed or s.found else np.nan
           for s in gb.compile(c.grasp, "socp", "cvxpy").solve_many(c.wrenches)]
    np.testing.assert_allclose(cvx, exact, rtol=1e-6)
    assert np.all(lp[np.isfinite(exact)] >= exact[np.isfinite(exact)] * (1 - 1e-9))
    assert not np.isfinite(lp[~np.isfinite(exact)]).any()
    if gb.force_closure(c.grasp, J=c.J, K=c.K):
        polar = [_total(s) for s in
                 gb.compile(c.grasp, "polar_lp", "highs", J=c.J, K=c.K).solve_many(c.wrenches)]
        np.testing.assert_allclose(polar, lp, rtol=1e-9)


def test_cases_cover_every_contact_type_degenerate_faces_and_unbalanceable_wrenches():
    kinds = {type(m).__name__ + getattr(m, "model", "") for c in cases() for m in c.grasp.models}
    assert kinds == {"Frictionless", "HardFinger", "SoftFingerlinear", "SoftFingerelliptical"}
    assert any(not c.balanceable.all() for c in cases())
    square = gb.testing.case("degenerate-square")
    paper = gb.compile(square.grasp, "polar_lp", J=square.J, recovery="pinv").solve_many(
        square.wrenches)
    assert any(s.extras["face_size"] > 6 and not s.found for s in paper)


@pytest.mark.parametrize("method, name", [
    pytest.param(m, c, id=f"{m}-{c}", marks=[pytest.mark.xfail(
        raises=AssertionError, strict=True, reason=KNOWN[m, c])] if (m, c) in KNOWN else [])
    for m in BUILTIN for c in CASES])
def test_every_builtin_backend_passes_check_backend(method, name):
    report = check_backend(*method.split("/"), cases=[gb.testing.case(name)])
    assert report.passed and {c.rule for c in report.checks} >= {"verified", "unbalanceable"}


@pytest.mark.slow
@pytest.mark.usefixtures("isolated")
def test_the_linprog_example_passes_and_the_wrong_one_is_caught():
    gb.load_plugin(EXAMPLES / "linprog_backend.py")
    assert check_backend("polar_lp", "linprog").passed
    gb.load_plugin(EXAMPLES / "wrong_backend.py")
    with pytest.raises(AssertionError) as info:
        check_backend("polar_lp", "nnls")
    text = str(info.value)
    assert "polar_lp/nnls (lp, rtol=1e-06) FAILS" in text
    failed = {line.split()[1] for line in text.splitlines()[2:] if " FAIL " in line}
    assert failed >= {"optimum", "unbalanceable"} and "verified" not in failed, text
    assert "differs from the LP optimum" in text and "solver_failed" in text


def test_check_backend_rejects_bad_arguments():
    with pytest.raises(gb.InputError, match="kind"):
        check_backend("polar_lp", kind="approximate")
    with pytest.raises(gb.InputError, match="unknown backend"):
        check_backend("polar_lp", "gurobi")


@pytest.mark.slow
def test_the_example_benchmark_file_runs_with_the_pytest_plugin():
    """Two of its cases (a soft grasp, and one the paper's DFD refuses), to keep it short."""
    run = subprocess.run(
        [sys.executable, "-m", "pytest", str(EXAMPLES / "bench_linprog.py"), "-v",
         "--benchmark-disable", "-p", "no:cacheprovider", "-W", "error::UserWarning",
         "-k", "flask-linear or unbalanceable-square"],
        cwd=ROOT, capture_output=True, text=True, timeout=300,
    )
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-2000:]
    assert "5 passed, 1 skipped" in run.stdout, run.stdout[-1000:]
    assert "test_solve_many[flask-linear-polar_lp/linprog] PASSED" in run.stdout
