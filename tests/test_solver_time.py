"""``Solution.solver_time``: the numerical solver's own time, never more than the wall time.

Every built-in backend reports it (docs/solver_time.md says what each one measures), for
``solve`` and for ``solve_many``, found or not; a backend of outside code that does not set
``RawResult.solver_time`` gets None; the zero wrench, which no solver sees, gets 0.0. The
values a backend hands over reach the Solution unchanged through every builder.
"""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers

import gripbench as gb
from gripbench.programs import BUILTIN_BACKENDS
from gripbench.programs.base import CompiledProblem, RawBatch, RawResult

SOFT = gb.SoftFinger(0.5, 0.2)
BUILTIN = [(formulation, backend, {}) for formulation, backend in BUILTIN_BACKENDS
           if (formulation, backend) != ("qp", "qpsolvers")]  # qpsolvers: per solver below
QP_SOLVERS = sorted(set(qpsolvers.available_solvers) & {
    "clarabel", "daqp", "ecos", "highs", "osqp", "piqp", "proxqp", "quadprog", "scs"})
CASES = BUILTIN + [("qp", "qpsolvers", {"solver": name}) for name in QP_SOLVERS]


def _name(case: tuple[str, str, dict]) -> str:
    formulation, backend, options = case
    return "/".join([formulation, backend, *options.values()])


@pytest.fixture(scope="module")
def flask_wrenches():
    flask = gb.scenarios.whirling_flask("linear")
    _, wrenches = flask.trajectory(n_points=12)
    return flask.grasp, wrenches


@pytest.mark.parametrize("case", CASES, ids=_name)
def test_solver_time_is_reported_and_within_the_wall_time(flask_wrenches, case):
    formulation, backend, options = case
    grasp, wrenches = flask_wrenches
    problem = gb.compile(grasp, formulation, backend, **options)
    for mode, sols in (("single", [problem.solve(w) for w in wrenches]),
                       ("batch", problem.solve_many(wrenches))):
        assert all(s.found for s in sols), mode
        for sol in sols:
            assert sol.solver_time is not None, (mode, sol)
            assert 0.0 < sol.solver_time <= sol.solve_time, (mode, sol.solver_time,
                                                             sol.solve_time)
            assert sol.to_dict()["solver_time"] == sol.solver_time


@pytest.mark.parametrize("case", BUILTIN, ids=_name)
def test_the_zero_wrench_has_no_solver_time(flask_wrenches, case):
    formulation, backend, options = case
    grasp, wrenches = flask_wrenches
    problem = gb.compile(grasp, formulation, backend, **options)
    W = np.vstack([np.zeros(6), wrenches[:2]])
    for sols in ([problem.solve(np.zeros(6))], problem.solve_many(W)[:1]):
        assert sols[0].found and sols[0].solver_time == 0.0
    rest = problem.solve_many(W)[1:]  # the batch's other rows keep their solver's time
    assert all(s.solver_time is not None and 0.0 < s.solver_time <= s.solve_time
               for s in rest)


def test_an_unbalanceable_wrench_keeps_the_time_its_solver_took(square_grasp):
    grasp = square_grasp(gb.Frictionless())
    pull = np.array([0.0, 0.0, 5.0, 0.0, 0.0, 0.0])  # along z: no normal force resists it
    for formulation, backend in (("primal_lp", "highs"), ("socp", "clarabel"),
                                 ("socp", "cvxpy"), ("qp", "osqp"), ("qp", "qpsolvers")):
        sol = gb.compile(grasp, formulation, backend, J=6).solve(pull)
        assert sol.status is gb.Status.UNBALANCEABLE, (backend, sol)
        assert sol.solver_time is not None and 0.0 <= sol.solver_time <= sol.solve_time
        if formulation != "qp":  # the QPs see that no force has a z part before solving
            assert sol.solver_time > 0.0


class _Plain(CompiledProblem):
    """An outside backend that sets no solver time: the primal LP's forces, passed on."""

    formulation = "test"
    backend = "plain"

    def __init__(self, grasp: gb.Grasp, **kw) -> None:
        super().__init__(grasp, **kw)
        self.reference = gb.compile(grasp, "primal_lp", J=self.J, K=self.K)

    def _solve(self, w_ext: np.ndarray) -> RawResult:
        ref = self.reference.solve(w_ext)
        return RawResult(gb.Status.OPTIMAL, "ok", forces=ref.forces,
                         coefficients=ref.coefficients)


class _Stamped(_Plain):
    """A batch backend that hands over known solver times (row i: ``(i + 1) * 1e-9`` s)."""

    backend = "stamped"

    def _solve(self, w_ext: np.ndarray) -> RawResult:
        raw = super()._solve(w_ext)
        raw.solver_time = 5e-9
        return raw

    def _solve_batch(self, wrenches: np.ndarray) -> RawBatch:
        batch = RawBatch.from_results([_Plain._solve(self, w) for w in wrenches],
                                      self.grasp.m)
        batch.solver_time = [(i + 1) * 1e-9 for i in range(len(wrenches))]
        return batch


def test_a_backend_without_a_solver_time_gets_none(square_grasp, random_wrenches):
    W = random_wrenches(np.random.default_rng(3), 5)
    problem = _Plain(square_grasp(SOFT), J=6)
    sols = [problem.solve(w) for w in W] + problem.solve_many(W)
    assert all(s.found for s in sols)
    assert [s.solver_time for s in sols] == [None] * 10
    assert all(s.to_dict()["solver_time"] is None for s in sols)


@pytest.mark.parametrize("objective_scale", [1.0, 1e-150, 1e150])
def test_the_solver_times_a_backend_hands_over_reach_every_solution(square_grasp,
                                                                    random_wrenches,
                                                                    objective_scale):
    """Through the lean builder (verified rows) and the general one (scaled far out)."""
    W = objective_scale * random_wrenches(np.random.default_rng(5), 6)
    problem = _Stamped(square_grasp(SOFT), J=6)
    many = problem.solve_many(W)
    assert all(s.found for s in many)
    assert [s.solver_time for s in many] == [(i + 1) * 1e-9 for i in range(6)]
    assert all(problem.solve(w).solver_time == 5e-9 for w in W)


def test_solutions_frame_has_the_solver_time_column(flask_wrenches):
    from gripbench.analysis.export import solutions_frame

    grasp, wrenches = flask_wrenches
    sols = gb.compile(grasp, "polar_lp").solve_many(wrenches[:3])
    frame = solutions_frame(sols)
    np.testing.assert_array_equal(frame["solver_time"].to_numpy(),
                                  [s.solver_time for s in sols])


def test_a_batch_with_the_wrong_number_of_solver_times_is_a_solver_error(square_grasp,
                                                                          random_wrenches):
    class Short(_Stamped):
        def _solve_batch(self, wrenches: np.ndarray) -> RawBatch:
            batch = super()._solve_batch(wrenches)
            batch.solver_time = batch.solver_time[:-1]
            return batch

    problem = Short(square_grasp(SOFT), J=6)
    with pytest.raises(gb.SolverError, match="2 solver times for 3 wrenches"):
        problem.solve_many(random_wrenches(np.random.default_rng(6), 3))


def test_a_batch_wrench_that_goes_to_clarabel_keeps_its_solver_time_within_its_wall_time(
        square_grasp):
    """socp/batch: a Farkas verdict Clarabel confirms costs that wrench alone, not the batch.

    Clarabel's time was in the wrench's ``solver_time`` but only ``1/n`` of it in its
    ``solve_time`` (the batch's wall time over ``n``): 31 us of solver time in 9 us of wall.
    """
    grasp = square_grasp(gb.Frictionless())
    rng = np.random.default_rng(0)
    pushes = np.zeros((64, 6))
    pushes[:, :2] = rng.normal(size=(64, 2))  # in the contacts' plane: balanceable
    pull = np.array([[0.0, 0.0, 5.0, 0.0, 0.0, 0.0]])  # along z: no normal force resists it
    problem = gb.compile(grasp, "socp", "batch")
    for W in (np.vstack([pushes, pull, pushes]), np.vstack([pushes, pull, np.zeros((1, 6))])):
        for _ in range(3):  # the first batch also builds the kept Clarabel
            sols = problem.solve_many(W)
            assert sols[64].status is gb.Status.UNBALANCEABLE
            assert sols[64].extras.get("confirmed_by") == "clarabel"
            assert all(s.found for i, s in enumerate(sols) if i != 64)
            for sol in sols:
                assert sol.solver_time is not None
                assert 0.0 <= sol.solver_time <= sol.solve_time, (sol.status, sol.solver_time,
                                                                  sol.solve_time)


@pytest.mark.parametrize("case", BUILTIN, ids=_name)
def test_solver_time_within_the_wall_time_in_a_batch_of_mostly_zero_wrenches(flask_wrenches,
                                                                             case):
    """The batch hook sees only the nonzero rows: its solver time shared over those rows.

    The wall time was shared over all ``n``, so a batch hook with no per-row times
    (polar_lp/fast) gave its wrenches a solver time above their solve time.
    """
    formulation, backend, options = case
    grasp, wrenches = flask_wrenches
    problem = gb.compile(grasp, formulation, backend, **options)
    W = np.zeros((120, 6))
    W[::15] = wrenches[:8]
    for _ in range(2):
        sols = problem.solve_many(W)
        assert all(s.found for s in sols)
        for sol in sols:
            assert sol.solver_time is not None
            assert 0.0 <= sol.solver_time <= sol.solve_time, (sol.solver_time, sol.solve_time)
