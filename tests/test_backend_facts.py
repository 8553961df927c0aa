"""A backend's facts and construction: class attributes asked in one place, never names.

``exact``, ``objectives`` and ``default_solver`` are attributes of the class, asked through
the registry (``is_exact``, ``takes_resolution``, ``takes_solver``, ``backend_facts``);
``objective`` and ``spin_scale`` are taken by the class's construction, so a backend need
not declare them; exact backends take no ``J, K``; the optional ``_solve_flat`` hook of any
backend is checked and verified like every other answer.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import gripbench as gb
from _plugin_registry import isolated  # noqa: F401
from gripbench.harness.columns import exact_methods, exact_rows
from gripbench.harness.tasks import Method
from gripbench.programs import (
    CompiledProblem,
    RawResult,
    backend_facts,
    options_of,
    takes_resolution,
    takes_solver,
)
from gripbench.programs.lp.primal_lp import PrimalLP
from gripbench.programs.raw_result import FlatAnswer
from gripbench.programs.socp.clarabel_backend import ClarabelSOCP

SOFT = gb.SoftFinger(0.5, 0.2)


class LinearPosingAsSOCP(PrimalLP):
    """The primal LP registered under ``socp``: its class, not its name, says what it is."""

    formulation = "socp"
    backend = "lp_in_disguise"


class TwoObjectives(CompiledProblem):
    """A plugin-style backend that never declares ``objective``: the class takes it."""

    formulation = "primal_lp"
    backend = "two_objectives"
    objectives = ("sum_normal", "max_normal")

    def __init__(self, grasp, *, J=10, K=1, tolerances=None):
        super().__init__(grasp, J=J, K=K, tolerances=tolerances)
        self.seen = (self.objective, self.spin_scale)  # set before __init__ ran
        self.reference = gb.compile(grasp, "primal_lp", J=self.J, K=self.K,
                                    objective=self.objective)

    def _solve(self, w_ext):
        ref = self.reference.solve(w_ext)
        return RawResult(gb.Status.OPTIMAL, "ok", forces=ref.forces,
                         coefficients=ref.coefficients)


class ExactTakingJ(CompiledProblem):
    """An exact backend that wrongly passes a resolution on: the base class refuses it."""

    formulation = "socp"
    backend = "exact_taking_j"
    exact = True

    def __init__(self, grasp, *, J=10):
        super().__init__(grasp, J=J)

    def _solve(self, w_ext):  # pragma: no cover - never reached: construction fails
        return RawResult(gb.Status.SOLVER_FAILED, "never")


class FlatFromPrimal(CompiledProblem):
    """Any backend may implement the lean hook: here from the primal LP's answer.

    ``shape`` breaks the answer on purpose: ``"short"`` (an array one entry short),
    ``"tuple"`` (a plain tuple), ``"frozen"`` (a read-only array), ``"skew"`` (forces
    doubled: verification fails), ``"none"`` (no lean answer: ``_solve`` answers).
    """

    formulation = "polar_lp"
    backend = "flat_from_primal"

    def __init__(self, grasp, *, J=10, K=1, tolerances=None, shape="good"):
        super().__init__(grasp, J=J, K=K, tolerances=tolerances)
        self.reference = gb.compile(grasp, "primal_lp", J=self.J, K=self.K)
        self.shape = shape
        self.calls = {"flat": 0, "solve": 0}

    def _solve_flat(self, w_ext):
        self.calls["flat"] += 1
        if self.shape == "none":
            return None
        ref = self.reference.solve(w_ext)
        lam = ref.coefficients
        out = np.concatenate([lam, ref.forces.reshape(-1) * (2.0 if self.shape == "skew"
                                                              else 1.0)])
        if self.shape == "short":
            out = out[:-1].copy()
        if self.shape == "frozen":
            out.flags.writeable = False
        flat = FlatAnswer(out, len(lam), {"route": "flat"}, solver_time=1e-6, iterations=3)
        return tuple(flat) if self.shape == "tuple" else flat

    def _solve(self, w_ext):
        self.calls["solve"] += 1
        ref = self.reference.solve(w_ext)
        return RawResult(gb.Status.OPTIMAL, "optimal", forces=ref.forces,
                         coefficients=ref.coefficients, iterations=3,
                         extras={"route": "flat"}, solver_time=1e-6)


@pytest.fixture(scope="module")
def wrenches(random_wrenches):
    return random_wrenches(np.random.default_rng(7), 6)


def test_the_builtin_backends_facts_come_from_their_classes():
    facts = {(f, b): backend_facts(f, b) for f in gb.formulations() for b in gb.backends(f)}
    exact = {key for key, fact in facts.items() if fact["exact"]}
    assert exact == {("socp", "batch"), ("socp", "clarabel"), ("socp", "cvxpy")}
    for key, fact in facts.items():
        assert fact["takes_resolution"] == (key not in exact) == takes_resolution(*key)
        assert fact["default_objective"] == fact["objectives"][0]
    chooser = {key for key, fact in facts.items() if fact["takes_solver"]}
    assert chooser == {("socp", "cvxpy"), ("qp", "qpsolvers")}
    assert facts[("socp", "cvxpy")]["default_solver"] == "CLARABEL"
    assert facts[("qp", "qpsolvers")]["default_solver"] == "clarabel"
    assert facts[("qp", "daqp")]["default_solver"] == "daqp" and not takes_solver("qp", "daqp")
    assert facts[("qp", "daqp")]["objectives"] == ("norm2",)


@pytest.mark.usefixtures("isolated")
def test_a_linearization_under_an_exact_formulations_name_is_a_linearization(square_grasp):
    gb.register_backend("socp", "lp_in_disguise")(LinearPosingAsSOCP)
    fact = backend_facts("socp", "lp_in_disguise")
    assert not fact["exact"] and fact["takes_resolution"] and not fact["takes_solver"]
    assert {"J", "K"} <= set(options_of("socp", "lp_in_disguise"))
    assert Method("socp", "lp_in_disguise").compile(square_grasp(SOFT), 6, 1).J == 6


def test_the_contract_options_are_listed_for_every_backend():
    for f in gb.formulations():
        for b in gb.backends(f):
            known = options_of(f, b)
            assert {"tolerances", "objective", "spin_scale"} <= set(known)
            assert ({"J", "K"} <= set(known)) == takes_resolution(f, b)
            assert ("solver" in known) == takes_solver(f, b), (f, b)


def test_exact_backends_take_no_resolution(square_grasp, wrenches):
    grasp = square_grasp(SOFT)
    with pytest.raises(gb.InputError, match="exact: it takes no J, K"):
        ExactTakingJ(grasp, J=6)
    problem = gb.compile(grasp, "socp", "clarabel", J=6, K=1)  # checked, then ignored
    assert (problem.J, problem.K) == (0, 0)
    plain = gb.compile(grasp, "socp", "clarabel")
    assert problem.solve(wrenches[0]).total_normal_force == pytest.approx(
        plain.solve(wrenches[0]).total_normal_force, rel=1e-12)
    with pytest.raises(gb.InputError):
        gb.compile(grasp, "socp", "clarabel", J=0)
    assert Method("socp", "clarabel").compile(grasp, 6, 1).J == 0


@pytest.mark.usefixtures("isolated")
def test_objective_and_spin_scale_are_taken_by_the_class(square_grasp, wrenches):
    grasp = square_grasp(SOFT)
    default = TwoObjectives(grasp, J=6)
    assert default.seen == ("sum_normal", 1.0) and default.objective == "sum_normal"
    assert gb.register_backend("primal_lp", "two_objectives")(TwoObjectives) is TwoObjectives
    problem = gb.compile(grasp, "primal_lp", "two_objectives", J=6, objective="max_normal")
    assert problem.seen == ("max_normal", 1.0)
    sol = problem.solve(wrenches[0])
    assert sol.found and sol.objective == pytest.approx(sol.forces[:, 0].max())
    with pytest.raises(gb.InputError, match="has no objective 'norm2'"):
        gb.compile(grasp, "primal_lp", "two_objectives", objective="norm2")
    with pytest.raises(gb.InputError, match="has no objective 'norm2'"):
        TwoObjectives(grasp, objective="norm2")
    with pytest.raises(gb.InputError):
        ClarabelSOCP(grasp, objective="norm2", spin_scale=-1.0)
    norm2 = ClarabelSOCP(grasp, objective="norm2", spin_scale=0.5)
    assert (norm2.objective, norm2.spin_scale) == ("norm2", 0.5)
    assert norm2.scaled_extras["backend_objective"] == 2


def test_any_backends_lean_hook_gives_the_solution_of_its_general_path(square_grasp,
                                                                        wrenches):
    grasp = square_grasp(SOFT)
    lean = FlatFromPrimal(grasp, J=6)
    general = FlatFromPrimal(grasp, J=6, shape="none")
    for w in [*wrenches, 1e-200 * wrenches[0], 1e200 * wrenches[1]]:
        a, b = lean.solve(w), general.solve(w)
        assert a.found and b.found
        for name in ("status", "backend_status", "iterations", "message", "solver_time"):
            assert getattr(a, name) == getattr(b, name), name
        assert a.total_normal_force == pytest.approx(b.total_normal_force, rel=1e-12)
        np.testing.assert_allclose(a.forces, b.forces, rtol=1e-12, atol=1e-300)
        np.testing.assert_allclose(a.coefficients, b.coefficients, rtol=1e-12, atol=1e-300)
        assert a.extras == b.extras
    assert lean.calls["solve"] == 0 and general.calls["solve"] == general.calls["flat"]
    skew = FlatFromPrimal(grasp, J=6, shape="skew").solve(wrenches[0])
    assert skew.status is gb.Status.VERIFICATION_FAILED and skew.forces is None
    assert "equilibrium residual" in skew.message
    assert skew.extras["rejected_forces"].shape == (grasp.m, 4)


@pytest.mark.parametrize("shape", ["short", "tuple", "frozen"])
def test_a_malformed_lean_answer_is_a_solver_error(square_grasp, wrenches, shape):
    problem = FlatFromPrimal(square_grasp(SOFT), J=6, shape=shape)
    with pytest.raises(gb.SolverError, match=r"flat_from_primal.*_solve_flat"):
        problem.solve(wrenches[0])


def test_exact_methods_of_stored_rows_are_read_from_the_rows():
    rows = pd.DataFrame({
        "method": ["socp/clarabel", "socp/lp_in_disguise", "polar_lp/highs",
                   "polar_lp/highs", "qp/daqp"],
        "formulation": ["socp", "socp", "polar_lp", "polar_lp", "qp"],
        "J": [0, 6, 6, 0, 0],
        "wrench": [0, 0, 1, -1, -1],  # failed tasks' rows carry J = 0 for any method
    })
    assert exact_methods(rows) == {"socp/clarabel"}
    assert exact_rows(rows).tolist() == [True, False, False, False, False]

