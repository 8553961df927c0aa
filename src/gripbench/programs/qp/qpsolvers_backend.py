"""The minimum-norm force distribution over the linearized cones, via qpsolvers.

    minimize sum_i ||S f_i||^2   subject to   G f = -w_ext,  A_i f_i <= 0

(the ``norm2`` objective of :mod:`gripbench.programs.objectives` on the contact forces, the spin
moment divided by ``spin_scale``; ``A_i f_i <= 0`` are the facets of contact i's polyhedral
cone, the model is :mod:`.model`). A QP baseline: its forces lie in the inscribed
polyhedral cones (so in the exact ones), and its norm2 value is never below the exact conic
QP's (``socp`` with ``objective="norm2"``). The solver is chosen by name among
``qpsolvers.available_solvers``: Clarabel by default, with tolerances tight enough for
gripbench's verification (OSQP and SCS get tight ones too; other solvers run on their own
defaults). ``P``, ``A`` and ``G`` are built once per grasp; qpsolvers sets the solver up
again on every call, and that setup is part of the per-wrench time
(``extras["backend_setup_time"]``; ``extras["backend_solve_time"]`` is the solve alone).
``Solution.solver_time`` is the solver's own time over its calls for the wrench
(:func:`_solver_seconds`: OSQP's and Clarabel's reports, qpsolvers' clock around the solve
call for the others); gripbench's active-set repair and HiGHS's feasibility check of a
failed wrench are not in it.
The kept-model alternatives are the ``osqp`` backend (:mod:`.osqp_backend`) and ``daqp``
(:mod:`.daqp_backend`, the QP's default: one DAQP model per grasp, hot started).

When a solver finds no solution without saying why (qpsolvers' ``found`` is False and the
solver has no status of its own here: DAQP, ECOS, HiGHS, PIQP, ProxQP, quadprog...), HiGHS
checks the QP's constraints (:meth:`~.model.LinearizedQP.infeasible`): an unbalanceable
wrench is then ``unbalanceable``, not a solver failure.
"""

from __future__ import annotations

import dataclasses
import time
import warnings
from typing import Any

import numpy as np
import qpsolvers
import scipy.sparse as sp

from gripbench.errors import InputError, SolverNotFoundError
from gripbench.model.grasp import Grasp
from gripbench.programs.base import RawResult
from gripbench.programs.qp.model import (
    UNFINISHED,
    NormQPBackend,
    centroid_shift,
    osqp_ladder,
    unreachable_result,
)
from gripbench.programs.socp.clarabel_backend import map_clarabel_status
from gripbench.programs.socp.cone_blocks import rhs_scale, torque_arm
from gripbench.programs.solution import Status
from gripbench.validation import as_option_dict
from gripbench.verify import Tolerances

__all__ = ["DEFAULT_FALLBACK", "MinNormQP", "centroid_shift", "default_solver_options"]

_OSQP_STATUS = {
    "solved": Status.OPTIMAL,
    "solved inaccurate": Status.INACCURATE,
    "primal infeasible": Status.UNBALANCEABLE,
    "primal infeasible inaccurate": Status.INACCURATE,
}
_SCS_STATUS = {
    "solved": Status.OPTIMAL,
    "solved_inaccurate": Status.INACCURATE,
    "infeasible": Status.UNBALANCEABLE,
    "infeasible_inaccurate": Status.INACCURATE,
}


DEFAULT_FALLBACK = "highs"
"""The fallback of ``qp/qpsolvers`` when no solver is named: HiGHS's QP solver (an active-set
method, installed with gripbench). Clarabel, the default solver, fails some QPs of extreme
friction (two elliptical soft fingers of mu 1 to 10, mu_s 1e-5 to 1e-4, 1e4 apart: 15 of 30
wrenches) that HiGHS, DAQP, quadprog and the exact SOCP solve."""


def _available_solver(name: Any, what: str) -> str:
    """Return ``name`` lower-cased if qpsolvers has it, else raise SolverNotFoundError."""
    available = list(qpsolvers.available_solvers)
    lowered = name.lower() if isinstance(name, str) else name  # as socp/cvxpy
    if lowered not in available:
        raise SolverNotFoundError(
            f"{what} {name!r} is not available; qpsolvers.available_solvers: "
            f"{', '.join(sorted(available))}"
        )
    return str(lowered)


def default_solver_options(solver: str) -> dict[str, Any]:
    """Return the settings gripbench uses for ``solver`` unless overridden (tight for OSQP)."""
    if solver == "osqp":
        from gripbench.programs.qp.osqp_backend import tight_settings

        return tight_settings()
    if solver == "scs":
        return {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iters": 200_000}
    if solver == "clarabel":  # a quadratic objective: force errors ~ sqrt(objective gap)
        return {"tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12, "tol_feas": 1e-11}
    if solver == "proxqp":
        return {"eps_abs": 1e-10, "eps_rel": 0.0}
    return {}


def _probe_options(solver: str, options: dict[str, Any], given: dict[str, Any]) -> None:
    """Solve a one-variable QP with ``options``; a solver that rejects them is an InputError.

    qpsolvers hands the options to the solver as keyword arguments or settings, and most
    solvers raise on a key they do not know (OSQP ``ValueError``, DAQP, quadprog, ECOS, SCS
    ``TypeError``, Clarabel ``AttributeError``): at compile, not as a failure of every
    wrench. A solver that ignores unknown keys (PIQP, HiGHS) cannot be checked this way.
    ``given`` are the caller's options (the message names them); the probe runs quietly.
    """
    dense = solver in qpsolvers.dense_solvers and solver not in qpsolvers.sparse_solvers
    matrix = np.eye(1) if dense else sp.csc_matrix(np.eye(1))
    problem = qpsolvers.Problem(P=matrix, q=np.zeros(1), G=matrix, h=np.full(1, 2.0),
                                A=matrix, b=np.ones(1))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            qpsolvers.solve_problem(problem, solver=solver, **{**options, "verbose": False})
    except (TypeError, ValueError, AttributeError, KeyError) as exc:
        raise InputError(f"{solver} rejected the solver_options {given!r}: "
                         f"{type(exc).__name__}: {exc}") from exc


def _status(solver: str, solution: qpsolvers.Solution) -> tuple[Status, str]:
    """Map a qpsolvers solution to (gripbench status, backend status text)."""
    extras = solution.extras or {}
    if solver == "osqp" and "info" in extras:
        text = str(extras["info"].status)
        status = _OSQP_STATUS.get(text, Status.SOLVER_FAILED)
    elif solver == "clarabel" and "status" in extras:
        text = str(extras["status"])
        status = map_clarabel_status(extras["status"])
    elif solver == "scs" and "status" in extras:
        text = str(extras["status"])
        status = _SCS_STATUS.get(text, Status.SOLVER_FAILED)
    else:
        text = "found" if solution.found else "not found"
        status = Status.OPTIMAL if solution.found else Status.SOLVER_FAILED
    if status is Status.OPTIMAL and not solution.found:
        status = Status.SOLVER_FAILED
    return status, text


def _times(solution: qpsolvers.Solution) -> list[float | None]:
    """Return qpsolvers' [setup, solve] seconds of one call (None where it did not say)."""
    return [getattr(solution, "build_time", None), getattr(solution, "solve_time", None)]


def _solver_seconds(solver: str, solution: qpsolvers.Solution) -> float | None:
    """Return the seconds the solver itself took in one qpsolvers call (None: not said).

    The solver's own report where qpsolvers passes it on: OSQP's ``info.run_time`` (its
    setup, solve and polish of the problem set up afresh), Clarabel's ``solve_time`` (its
    setup and solve); for the others qpsolvers' own clock around exactly the solver's
    solve call (``solution.solve_time``).
    """
    extras = solution.extras or {}
    if solver == "osqp" and "info" in extras:
        return float(extras["info"].run_time)
    if solver == "clarabel" and extras.get("solve_time") is not None:
        return float(extras["solve_time"])
    seconds = getattr(solution, "solve_time", None)
    return None if seconds is None else float(seconds)


def _plus(a: float | None, b: float | None) -> float | None:
    """Add two solver times; None once either is unknown."""
    return None if a is None or b is None else a + b


def _add(total: list[float | None], more: list[float | None]) -> list[float | None]:
    """Add the times of one more call (a time is None once a call did not say it)."""
    return [None if a is None or b is None else a + b for a, b in zip(total, more)]


def _iterations(solver: str, solution: qpsolvers.Solution) -> int | None:
    extras = solution.extras or {}
    if solver == "osqp" and "info" in extras:
        return int(extras["info"].iter)
    for key in ("iter", "iterations", "num_iters"):
        if key in extras:
            return int(np.asarray(extras[key]).ravel()[0])  # quadprog: [iterations, ...]
    return None


class MinNormQP(NormQPBackend):
    """Minimum-norm contact forces over the linearized cones through ``qpsolvers``.

    Parameters
    ----------
    grasp : Grasp
    J, K : int
        Linearization resolution.
    solver : str, optional
        A name in ``qpsolvers.available_solvers``; Clarabel when not given.
    solver_options : dict, optional
        Backend settings, merged over :func:`default_solver_options`.
    tolerances : Tolerances, optional
    objective : {"norm2"}
        The only objective of the QP (:mod:`gripbench.programs.objectives`).
    spin_scale : float
        Length dividing the spin moment.
    repair : bool
        With OSQP at a loose tolerance, an answer that is not polished or not verified is
        first solved exactly on OSQP's active-set guess
        (:class:`~.repair.ActiveSetRepair`, ``extras["repaired"]``),
        and solved again tighter only when that fails; False: solved again at once.
    fallback : str or None
        A second qpsolvers solver for the wrenches the first does not solve (not
        ``unbalanceable``, no verified answer); its answers have ``extras["fallback"]``
        (its name). ``"auto"`` (the default): :data:`DEFAULT_FALLBACK` (HiGHS) when
        ``solver`` is not given, none when a solver is named (so that a named solver is
        measured on its own, as the solver matrix does); None: none.

    Raises
    ------
    SolverNotFoundError
        If ``solver`` or ``fallback`` is not installed (the message lists the available
        ones).
    """

    backend = "qpsolvers"
    default_solver = "clarabel"  # solver= picks any of qpsolvers.available_solvers

    def __init__(
        self,
        grasp: Grasp,
        *,
        J: int = 10,
        K: int = 1,
        solver: str | None = None,
        solver_options: dict | None = None,
        tolerances: Tolerances | None = None,
        repair: bool = True,
        fallback: str | None = "auto",
    ) -> None:
        super().__init__(grasp, J=J, K=K, tolerances=tolerances)
        named = solver is not None
        solver = _available_solver(self.default_solver if solver is None else solver,
                                   "QP solver")
        if fallback == "auto":
            fallback = DEFAULT_FALLBACK if not named and solver != DEFAULT_FALLBACK and (
                DEFAULT_FALLBACK in qpsolvers.available_solvers) else None
        elif fallback is not None:
            fallback = _available_solver(fallback, "fallback QP solver")
            if fallback == solver:
                raise InputError(f"the fallback solver must differ from the solver {solver!r}")
        self.fallback = fallback
        self.qp_solver = solver
        if solver == "highs":  # its banner goes to stdout on the process's first Highs()
            from gripbench.programs.lp.highs_model import silent_highs

            silent_highs()
        options = as_option_dict(solver_options, "solver_options")
        self.options = {**default_solver_options(solver), **options}
        if options:
            _probe_options(solver, self.options, options)
        self._ladder: list[float] = []  # OSQP at a loose tolerance: tighter rungs on failure
        if solver == "osqp":
            self._ladder = osqp_ladder(self.options)
        self._build_qp(repair)
        self._arm = torque_arm(grasp, self.qp.shift)  # the QP's torques are about the centroid
        self._q = np.zeros(self.qp.n)
        self._h = np.zeros(self.qp.n_cone)
        self._P, self._A, self._G = self._matrices(solver)

    def _matrices(self, solver: str) -> tuple[Any, Any, Any]:
        """``P``, ``A_eq`` and ``A_cone`` as ``solver`` takes them (dense for quadprog)."""
        dense = solver in qpsolvers.dense_solvers and solver not in qpsolvers.sparse_solvers
        convert = (lambda M: M.toarray()) if dense else (lambda M: M)  # quadprog: no sparse
        return convert(self.qp.P), convert(self.qp.A_eq), convert(self.qp.A_cone)

    @classmethod
    def installed_solvers(cls) -> list[str]:
        """Return the solvers ``solver=`` accepts on this machine."""
        return sorted(qpsolvers.available_solvers)

    @property
    def solver(self) -> str:
        """The solver that runs (see :attr:`~gripbench.programs.base.CompiledProblem.solver`)."""
        return self.qp_solver

    def _call(self, w_ext: np.ndarray, options: dict[str, Any],
              solver: str | None = None) -> qpsolvers.Solution:
        """One qpsolvers call (the solver set up afresh) for the normalized ``w_ext``.

        ``solver``: the chosen one by default. A Ctrl-C that OSQP's own handler caught is
        passed on as KeyboardInterrupt.
        """
        P, A, G = (self._P, self._A, self._G) if solver is None else self._matrices(solver)
        solver = self.qp_solver if solver is None else solver
        problem = qpsolvers.Problem(
            P=P, q=self._q, G=G, h=self._h, A=A, b=self.qp.equilibrium_rhs(w_ext),
        )
        with warnings.catch_warnings():  # the status is reported, not warned
            warnings.simplefilter("ignore")
            result = qpsolvers.solve_problem(problem, solver=solver, **options)
        if _status(solver, result)[1] == "interrupted":  # OSQP's SIGINT handler
            raise KeyboardInterrupt(f"{solver} was interrupted")  # caught a Ctrl-C
        return result

    def _fall_back(self, w_ext: np.ndarray, why: str) -> RawResult | None:
        """Solve with :attr:`fallback`; its verified answer, or None."""
        if self.fallback is None:
            return None
        try:
            result = self._call(w_ext, default_solver_options(self.fallback), self.fallback)
        except Exception:  # a fallback that raises leaves the first solver's verdict
            return None
        status, text = _status(self.fallback, result)
        if status is not Status.OPTIMAL or result.x is None:
            return None
        x = np.asarray(result.x, dtype=float)
        forces = self.qp.forces(x)
        if not self._passes(w_ext, forces):
            return None
        times = _times(result)
        extras: dict[str, Any] = {
            "backend_solve_time": times[1], "backend_setup_time": times[0],
            "backend_objective": 0.5 * float(x @ (self.qp.P @ x)),
            "fallback": self.fallback, "fallback_reason": why,
        }
        return RawResult(status, text, forces=forces,
                         iterations=_iterations(self.fallback, result), extras=extras,
                         solver=f"{self.qp_solver}+{self.fallback}",
                         solver_time=_solver_seconds(self.fallback, result))

    def _accepted(self, result: qpsolvers.Solution, w_ext: np.ndarray, first: bool) -> bool:
        """Tell whether a rung's answer stands (else: the next, tighter rung).

        As in the kept model (:meth:`.KeptOSQP._accepted`): solved, verified and, on the
        first rung, polished.
        """
        info = (result.extras or {}).get("info")
        if first and int(getattr(info, "status_polish", 0)) != 1:
            return False
        status, _ = _status(self.qp_solver, result)
        return (status is Status.OPTIMAL and result.x is not None
                and self._passes(w_ext, self.qp.forces(np.asarray(result.x, dtype=float))))

    def _solve(self, w_ext: np.ndarray) -> RawResult:
        """Solve for ``w_ext`` of unit size about the centroid, scale back (``rhs_scale``).

        The base class divides a wrench by its largest force or torque over the length
        scale, which far from the frame's origin is the origin's distance: the rows about
        the centroid then held torques 1e5 times the forces and Clarabel failed the QP
        (40 hard fingers on a 1 cm sphere 1e6 away). The QP is homogeneous (the cones
        are cones, the objective of degree 2), so the scaling is exact.
        """
        scale = rhs_scale(w_ext, self.qp.shift, self._arm)
        raw = self._solve_unit(w_ext / scale)
        if raw.forces is None or scale == 1.0:
            return raw
        extras = dict(raw.extras)
        if "backend_objective" in extras:
            extras["backend_objective"] *= scale**2
        return dataclasses.replace(raw, forces=np.asarray(raw.forces) * scale, extras=extras)

    def _solve_unit(self, w_ext: np.ndarray) -> RawResult:
        """Solve on the chosen solver, repaired or solved again as the module says."""
        if self.qp.unreachable(w_ext):
            return unreachable_result()
        resolves = 0
        repaired = None
        took: float | None = None  # the solver's own seconds over its calls
        try:
            result = self._call(w_ext, self.options)
            took = _solver_seconds(self.qp_solver, result)
            times = _times(result)
            iters = _iterations(self.qp_solver, result)
            solved = _status(self.qp_solver, result)[0] is Status.OPTIMAL
            stopped = str(getattr((result.extras or {}).get("info"), "status", "")) in UNFINISHED
            if self._ladder and (stopped or (solved and not self._accepted(result, w_ext,
                                                                           first=True))):
                start = time.perf_counter()  # a stopped run's iterate may name the active set
                repaired = self._repaired(w_ext, result.x, result.z)
                times = _add(times, [0.0, time.perf_counter() - start])  # as the kept model's
                for eps in self._ladder if repaired is None and solved else ():  # set up again
                    result = self._call(w_ext, {**self.options, "eps_abs": eps, "eps_rel": eps})
                    resolves += 1
                    took = _plus(took, _solver_seconds(self.qp_solver, result))
                    times = _add(times, _times(result))
                    iters = (iters or 0) + (_iterations(self.qp_solver, result) or 0)
                    if self._accepted(result, w_ext, first=False):
                        break
        except Exception as exc:  # never let a backend exception escape solve()
            return RawResult(Status.SOLVER_FAILED, "exception",
                             message=f"{self.qp_solver} raised {type(exc).__name__}: {exc}",
                             solver_time=took)
        status, text = _status(self.qp_solver, result)
        if repaired is not None:
            status = Status.OPTIMAL
        extras: dict[str, Any] = {"backend_solve_time": times[1], "backend_setup_time": times[0]}
        if self._ladder:
            extras["resolves"] = resolves
            extras["repaired"] = repaired is not None
        if status is not Status.OPTIMAL or result.x is None:
            status, message = self._decided(w_ext, status, text,
                                            f"{self.qp_solver} stopped with status {text!r}")
            rescued = None if status is Status.UNBALANCEABLE else self._fall_back(w_ext,
                                                                                  message)
            if rescued is not None:
                return dataclasses.replace(rescued,
                                           solver_time=_plus(took, rescued.solver_time))
            return RawResult(status, text, iterations=iters, extras=extras, message=message,
                             solver_time=took)
        x = np.asarray(result.x if repaired is None else repaired[0], dtype=float)
        extras["backend_objective"] = 0.5 * float(x @ (self.qp.P @ x))
        return RawResult(
            status, text, forces=self.qp.forces(x), iterations=iters, extras=extras,
            solver_time=took,
        )
