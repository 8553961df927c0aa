"""The backend contract of CompiledProblem: verification, statuses, the batch hook, times."""

from __future__ import annotations

import numpy as np
import pytest

import gripbench as gb
from gripbench.programs.base import CompiledProblem, RawBatch, RawResult
from gripbench.programs.fast_polar.backend import FastPolarLP

SOFT = gb.SoftFinger(0.5, 0.2)


class ScriptedBackend(CompiledProblem):
    """Answers each wrench from the primal LP, then applies a scripted change (a test double).

    ``script[i % len(script)]`` says what happens to wrench i: ``"good"`` (the LP's answer),
    ``"skew"`` (forces scaled by 2: equilibrium fails), ``"none"`` (claims success, no
    forces), ``"fail"`` (a solver failure), ``"nan"`` (non-finite forces).
    """

    formulation = "test"
    backend = "scripted"

    def __init__(self, grasp: gb.Grasp, script: tuple[str, ...], **kw) -> None:
        super().__init__(grasp, **kw)
        self.reference = gb.compile(grasp, "primal_lp", J=self.J, K=self.K)
        self.script = script
        self.calls = 0

    def _solve(self, w_ext: np.ndarray) -> RawResult:
        action = self.script[self.calls % len(self.script)]
        self.calls += 1
        if action == "fail":
            return RawResult(gb.Status.SOLVER_FAILED, "boom", message="scripted failure")
        ref = self.reference.solve(w_ext)
        forces = ref.forces * {"good": 1.0, "skew": 2.0, "nan": np.nan}.get(action, 1.0)
        if action == "none":
            return RawResult(gb.Status.OPTIMAL, "ok")
        return RawResult(gb.Status.OPTIMAL, "ok", forces=forces, coefficients=ref.coefficients)


EXPECTED = {
    "good": gb.Status.OPTIMAL,
    "skew": gb.Status.VERIFICATION_FAILED,
    "none": gb.Status.SOLVER_FAILED,
    "fail": gb.Status.SOLVER_FAILED,
    "nan": gb.Status.VERIFICATION_FAILED,
}


@pytest.fixture(scope="module")
def wrenches(random_wrenches):
    return random_wrenches(np.random.default_rng(4), 10)


@pytest.mark.parametrize("many", [False, True])
def test_every_claim_is_verified_and_found_follows_the_status(square_grasp, wrenches, many):
    script = ("good", "skew", "none", "fail", "nan")
    problem = ScriptedBackend(square_grasp(SOFT), script, J=6)
    sols = problem.solve_many(wrenches) if many else [problem.solve(w) for w in wrenches]
    assert [s.status for s in sols] == [EXPECTED[script[i % 5]] for i in range(len(wrenches))]
    for i, sol in enumerate(sols):
        assert sol.found == (sol.status is gb.Status.OPTIMAL)
        assert sol.extras["batch_size"] == (len(wrenches) if many else 1)
        action = script[i % 5]
        if action == "good":
            check = gb.verify_forces(problem.grasp, wrenches[i], sol.forces, sol.coefficients)
            assert check.ok and sol.total_normal_force == pytest.approx(
                check.total_normal_force, rel=1e-12)
        else:
            assert sol.forces is None and sol.message
        if action == "skew":
            assert "equilibrium residual" in sol.message
            assert sol.extras["rejected_forces"].shape == (4, 4)
        if action == "nan":
            assert "non-finite" in sol.message and sol.residual == np.inf


def test_a_batch_hook_gets_the_whole_array_verified_at_once(square_grasp, wrenches):
    seen = []

    class Halved(ScriptedBackend):
        def _solve_batch(self, W: np.ndarray) -> RawBatch:
            seen.append(len(W))
            batch = super()._solve_batch(W)
            batch.forces[1::2] *= 0.5  # every other answer breaks equilibrium
            return batch

    problem = Halved(square_grasp(SOFT), ("good",), J=6)
    sols = problem.solve_many(wrenches)
    assert seen == [len(wrenches)]
    assert [s.found for s in sols] == [i % 2 == 0 for i in range(len(wrenches))]
    assert all("equilibrium residual" in s.message for s in sols[1::2])


def test_build_time_is_measured_by_the_class_and_times_add_up(square_grasp, wrenches):
    fast = FastPolarLP(square_grasp(SOFT), J=6)  # built directly, not through compile
    assert fast.build_time > 0
    assert gb.compile(square_grasp(SOFT), "socp").build_time > 0
    problem = ScriptedBackend(square_grasp(SOFT), ("good",), J=6)
    for sol in [problem.solve(wrenches[0]), *problem.solve_many(wrenches)]:
        assert sol.build_time == problem.build_time
        assert 0 < sol.backend_time and 0 < sol.verification_time
        assert sol.backend_time + sol.verification_time <= sol.solve_time


def test_no_backend_overrides_the_public_solve_methods():
    from gripbench.programs import BUILTIN_BACKENDS, backend_class

    classes = [backend_class(*names) for names in BUILTIN_BACKENDS]
    assert FastPolarLP in classes
    for cls in classes:
        assert cls.solve is CompiledProblem.solve, cls
        assert cls.solve_many is CompiledProblem.solve_many, cls


def test_raw_batch_from_results_stacks_rows_and_marks_missing_forces():
    forces = np.arange(8.0).reshape(2, 4)
    rows = [RawResult(gb.Status.OPTIMAL, "ok", forces=forces, coefficients=np.ones(3)),
            RawResult(gb.Status.SOLVER_FAILED, "no")]
    batch = RawBatch.from_results(rows, m=2)
    assert batch.has_forces.tolist() == [True, False]
    np.testing.assert_array_equal(batch.forces[0], forces)
    np.testing.assert_array_equal(batch.coefficients, [[1, 1, 1], [0, 0, 0]])
    assert batch.status == [gb.Status.OPTIMAL, gb.Status.SOLVER_FAILED]


@pytest.mark.parametrize("formulation, backend", [("socp", "batch"), ("socp", "clarabel"),
                                                  ("polar_lp", "fast"), ("primal_lp", "highs")])
def test_batch_rows_give_the_solutions_of_single_solves(square_grasp, wrenches, formulation,
                                                        backend):
    """solve_many's rows and solve's answers (the lean hook where a backend has one) agree.

    Both reach the one builder (build_solution) from different paths: a batch scaled per
    row, the single path with its scalar force unit; tiny and huge wrenches included.
    """
    W = np.vstack([wrenches, 1e-150 * wrenches[:2], 1e150 * wrenches[2:4]])
    grasp = square_grasp(SOFT)
    batch = gb.compile(grasp, formulation, backend, J=6, K=1)
    single = gb.compile(grasp, formulation, backend, J=6, K=1)
    got, want = batch.solve_many(W), [single.solve(w) for w in W]
    assert all(s.found for s in want)
    for a, b in zip(got, want):
        for name in ("formulation", "backend", "solver", "status", "backend_status",
                     "message"):
            assert getattr(a, name) == getattr(b, name)
        assert (a.solver_time is None) == (b.solver_time is None)  # both paths keep it
        for name in ("total_normal_force", "objective"):
            assert getattr(a, name) == pytest.approx(getattr(b, name), rel=1e-6, abs=1e-300)
        assert a.residual <= batch.tolerances.residual and a.cone_violation <= 1e-6
        np.testing.assert_allclose(a.forces, b.forces, rtol=1e-6, atol=1e-6 * np.abs(
            b.forces).max())
        assert (a.coefficients is None) == (b.coefficients is None)
        assert a.extras.keys() >= {"batch_size", "wrench_scale"} <= b.extras.keys()
        assert a.extras["batch_size"] == len(W) and b.extras["batch_size"] == 1
        assert a.extras["wrench_scale"] == b.extras["wrench_scale"]


def test_the_one_builder_builds_what_solution_by_keyword_builds(square_grasp, wrenches):
    """build_solution's positional construction puts every value in its named field.

    Forces and coefficients come in the caller's units; the total normal force and the
    homogeneous extras are scaled back by the force unit.
    """
    from dataclasses import fields

    from gripbench.programs.solution import Solution
    from gripbench.programs.solution_builder import build_solution

    problem = gb.compile(square_grasp(SOFT), "primal_lp", J=6, K=1)
    sol = problem.solve(wrenches[0])
    forces, lam = sol.forces, sol.coefficients
    verdict = (True, sol.total_normal_force / 4.0, 1e-13, 2e-14)
    built = build_solution(
        problem, verdict=verdict, unit=4.0, status=gb.Status.OPTIMAL,
        backend_status="said optimal", forces=forces, coefficients=lam, iterations=7,
        message="", extras={"polar_value": 2.0}, backend_time=1e-5,
        verification_time=2e-6, batch_size=3, solver="other", solver_time=5e-6)
    want = Solution(
        formulation="primal_lp", backend="highs", solver="other", status=gb.Status.OPTIMAL,
        backend_status="said optimal", forces=forces, coefficients=lam,
        total_normal_force=sol.total_normal_force, residual=1e-13, cone_violation=2e-14,
        build_time=problem.build_time, solve_time=0.0, backend_time=1e-5,
        verification_time=2e-6, iterations=7, message="",
        extras={"polar_value": 8.0, "batch_size": 3, "wrench_scale": 4.0},
        objective=sol.total_normal_force, solver_time=5e-6)
    for field in fields(Solution):
        a, b = getattr(built, field.name), getattr(want, field.name)
        if isinstance(b, np.ndarray):
            np.testing.assert_array_equal(a, b)
        else:
            assert a == b, field.name
    failed = build_solution(
        problem, verdict=(False, 1.0, 0.5, 0.25), unit=1.0, status=gb.Status.OPTIMAL,
        backend_status="ok", forces=forces, coefficients=None, iterations=None, message="",
        extras={}, backend_time=0.0, verification_time=0.0, batch_size=1,
        reasons=lambda: ("scripted reason",))
    assert failed.status is gb.Status.VERIFICATION_FAILED and failed.forces is None
    assert failed.message == "scripted reason" and (failed.residual, failed.cone_violation) \
        == (0.5, 0.25)
    np.testing.assert_array_equal(failed.extras["rejected_forces"], forces)
    none = build_solution(
        problem, verdict=None, unit=1.0, status=gb.Status.OPTIMAL, backend_status="ok",
        forces=None, coefficients=None, iterations=None, message="", extras={},
        backend_time=0.0, verification_time=0.0, batch_size=1)
    assert none.status is gb.Status.SOLVER_FAILED and "no forces" in none.message


@pytest.mark.parametrize("formulation, backend", [("socp", "batch"), ("socp", "clarabel"),
                                                  ("polar_lp", "fast"), ("primal_lp", "highs"),
                                                  ("polar_lp", "highs")])
def test_read_only_wrenches_are_answered_like_writable_ones(square_grasp, wrenches,
                                                            formulation, backend):
    """A read-only wrench (a frozen array, a view of one) is no error, zero or not."""
    problem = gb.compile(square_grasp(SOFT), formulation, backend, J=6, K=1)
    W = np.vstack([wrenches[:3], np.zeros(6)])
    frozen = W.copy()
    frozen.flags.writeable = False
    for w, w_frozen in zip(W, frozen):
        a, b = problem.solve(w), problem.solve(w_frozen)
        assert a.found and b.found
        assert b.total_normal_force == pytest.approx(a.total_normal_force, rel=1e-9, abs=0.0)
    many = problem.solve_many(frozen)
    assert all(s.found for s in many)
    np.testing.assert_allclose([s.total_normal_force for s in many],
                               [problem.solve(w).total_normal_force for w in W], rtol=1e-7)
