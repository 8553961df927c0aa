"""Exact DFD for many wrenches at once: an interior-point method built for its structure.

``compile(grasp, "socp", backend="batch")`` solves the same exact SOCP as the Clarabel
backend (the cones of :mod:`gripbench.programs.socp.cone_blocks)`: six equality rows and ``m`` small
cones per wrench, so each Newton step is a 6 x 6 Schur complement per wrench, which no general
sparse solver exploits (:mod:`.batch_ipm`). ``engine="compiled"`` (the default) runs the method as
one compiled loop over :data:`~.ipm_kernel.LANES` wrenches side by side in ``solve_many``
(:mod:`.ipm_kernel`, numba, compiled once per install and cached), and one wrench without
the lanes in ``solve`` (:mod:`.ipm_single`: the same method and stopping tests, one
compiled call that also maps the wrench and returns the forces); ``engine="numpy"`` takes
the steps of all wrenches together as numpy array operations (the reference the compiled
ones are tested against). The numpy engine takes the padded conic form, every ``nonneg`` row
(the soft-linear spin pair, a frictionless contact's normal force) a cone of dimension 1
padded like the friction cones; the compiled kernels take those rows as orthant entries
beside the cones (:class:`.conic_form.ConeSplit`): the same problem and the same steps, up to
rounding, with less work per step.

Every answer carries its own certificate: ``extras`` holds the relative primal and dual
residuals and the duality gap at the stop (all ``<= tol``, 1e-9 by default), and the
forces are verified like every backend's. A wrench the method does not finish within
``max_iter`` steps, or whose forces fail verification, is solved again by a kept Clarabel
solver (:class:`~gripbench.programs.socp.clarabel_backend.ClarabelSOCP`): its solution has
``extras["fallback"]`` True, and every solution of a batch has ``extras["fallbacks"]``, the number
of wrenches of that batch that fell back (``problem.fallbacks`` counts them over the problem's
life). A wrench the grasp cannot balance is recognized by a Farkas certificate, which the kept
Clarabel confirms before it stands (a certificate computed from badly conditioned rows once
called balanceable wrenches unbalanceable, 1e7 contact spreads from the frame's origin):
the wrench is then ``unbalanceable``, not a failure; where Clarabel solves it, its answer
stands.

Timing. The backend implements the batch hook of :class:`~.base.CompiledProblem`, which
verifies and times ``solve_many`` like every backend's: every solution gets the batch's wall
time divided by ``n`` (``extras["batch_size"]`` is ``n``), plus the wall time of its own
Clarabel calls, which the others do not share; ``extras["backend_solve_time"]``
is the interior-point part of it (also per wrench). ``Solution.solver_time`` is the clock
around exactly the batch interior-point call over ``n``, plus, for a wrench that went to the
kept Clarabel (to confirm a certificate, as fallback, or near the cone's edge), Clarabel's
own calls (:class:`~gripbench.programs.socp.clarabel_backend.ClarabelSOCP`). A single ``solve``
whose kernel answer is a verified optimum away from the edge takes the base class's lean path
(:meth:`_solve_flat`); every other outcome goes through the batch path's rules
(:meth:`_settle`): Farkas confirmation, fallback, edge check.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from gripbench.errors import InputError
from gripbench.model.grasp import Grasp
from gripbench.programs.base import CompiledProblem, RawBatch, RawResult
from gripbench.programs.raw_result import FlatAnswer
from gripbench.programs.socp.clarabel_backend import ClarabelSOCP
from gripbench.programs.socp.clarabel_data import clarabel_settings
from gripbench.programs.socp.cone_blocks import build_socp_model, map_wrenches
from gripbench.programs.socp.within import near_edge, near_edges
from gripbench.programs.socp_batch.batch_ipm import (
    ENGINES,
    IPM_FAILED,
    IPM_OPTIMAL,
    IPM_UNBALANCEABLE,
    BatchResult,
    conic_data,
    one_pack,
    one_result,
    one_row_size,
    solve_conic_batch,
)
from gripbench.programs.socp_batch.ipm_columns import (
    OUT_CODE,
    OUT_DRES,
    OUT_GAP,
    OUT_ITER,
    OUT_OBJ,
    OUT_PRES,
)
from gripbench.programs.solution import Status
from gripbench.validation import as_scalar
from gripbench.verify import Tolerances

__all__ = ["MAX_ITER", "MAX_TOL", "BatchSOCP"]

MAX_TOL = 1e-3
"""Largest ``tol`` accepted: a certificate looser than this certifies nothing useful (the
residuals and the duality gap are relative)."""


MAX_ITER = 2**31 - 1
"""Largest ``max_iter`` accepted: the compiled kernels take it as a machine integer (a larger
Python int failed in the kernel at the first solve, after compile had accepted it)."""


class BatchSOCP(CompiledProblem):
    """Exact SOCP for many wrenches by a vectorized primal-dual interior-point method.

    Parameters
    ----------
    grasp : Grasp
    tolerances : Tolerances, optional
        Verification tolerances.
    tol : float
        Relative tolerance of the certificate (residuals, duality gap, infeasibility), in
        ``(0, MAX_TOL]``.
    max_iter : int
        Newton steps before a wrench falls back to Clarabel, in ``[1, MAX_ITER]``.
    fallback_settings : dict, optional
        Clarabel settings of the fallback solver (see
        :class:`~gripbench.programs.socp.clarabel_backend.ClarabelSOCP`), checked here (an unknown
        or invalid one is an :class:`~gripbench.InputError`).
    engine : {"compiled", "numpy"}
        How the interior-point method runs (the same method and certificates either way).
    """

    formulation = "socp"
    exact = True  # the exact cones: may serve as the exact reference
    backend = "batch"

    def __init__(
        self,
        grasp: Grasp,
        *,
        tolerances: Tolerances | None = None,
        tol: float = 1e-9,
        max_iter: int = 50,
        fallback_settings: dict | None = None,
        engine: str = "compiled",
    ) -> None:
        super().__init__(grasp, tolerances=tolerances)
        self.tol = as_scalar(tol, "tol", lower=0.0, upper=MAX_TOL)
        if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or not (
            1 <= max_iter <= MAX_ITER
        ):
            raise InputError(f"max_iter must be an integer in [1, {MAX_ITER}], got {max_iter!r}")
        self.max_iter = int(max_iter)
        if engine not in ENGINES:
            raise InputError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
        self.engine = engine
        self.model = build_socp_model(grasp)
        self.data = conic_data(self.model, grasp)
        self._identity_map = bool(np.array_equal(self.data.wrench_map, np.eye(6)))
        self._pack = one_pack(self.data)  # the single solve's constants, in one array
        self._row_size = one_row_size(self.data)
        self._pending: tuple | None = None  # the kernel's answer _solve_flat left to _solve
        self.fallbacks = 0
        clarabel_settings(fallback_settings)  # an InputError now, not at the first fallback
        self._fallback_settings = fallback_settings
        self._clarabel: ClarabelSOCP | None = None
        self._clarabel_raw: dict[int, RawResult] = {}  # Clarabel's answers to refuted verdicts
        self._confirm_time: dict[int, float | None] = {}  # Clarabel's time per confirmed row
        self._own_wall = np.zeros(0)  # wall time of each batch row's Clarabel calls

    @property
    def solver(self) -> str:
        """The solver that runs (see :attr:`CompiledProblem.solver`)."""
        return f"{self.engine}-ipm"

    def fallback_solver(self) -> ClarabelSOCP:
        """Return the kept Clarabel solver of the fallback (built on first use)."""
        if self._clarabel is None:
            self._clarabel = ClarabelSOCP(self.grasp, tolerances=self.tolerances,
                                          settings=self._fallback_settings)
            self._clarabel.build_time = self.build_time
        return self._clarabel

    def _kernel_one(self, w_ext: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, float]:
        """Run the lane-free kernel on one wrench (:func:`.ipm_single.solve_packed`).

        Returns its output row, the forces (m, 4), ``sum |f|`` and the seconds it took.
        """
        from gripbench.programs.socp_batch.ipm_single import solve_packed

        start = time.perf_counter()
        data = self.data
        mapped = w_ext if self._identity_map else np.ascontiguousarray(
            map_wrenches(data.wrench_map, w_ext[None])[0])
        row = np.empty(self._row_size)
        forces = np.empty(self._shape[0] * 4)
        size = solve_packed(self._pack, data.rank, mapped, self.tol, self.max_iter, row,
                            forces)
        return row, forces.reshape(self._shape), size, time.perf_counter() - start

    def _extras_one(self, row: np.ndarray, ipm_time: float) -> dict[str, Any]:
        """Return the certificate of one wrench's kernel answer, as :meth:`_settle` words it."""
        return {"primal_residual": float(row[OUT_PRES]), "dual_residual": float(row[OUT_DRES]),
                "gap": float(row[OUT_GAP]), "objective": float(row[OUT_OBJ]),
                "backend_solve_time": ipm_time, "fallback": False, "fallbacks": 0}

    def _solve_flat(self, w_ext: np.ndarray) -> FlatAnswer | None:
        """Answer one wrench on the lean path: a verified kernel optimum not near the edge.

        Any other outcome (a Farkas certificate, no convergence, forces that fail
        verification or lie near the edge) returns None, keeping the kernel's answer for
        :meth:`_solve`, which the base class calls next with the same wrench.
        """
        if self.engine != "compiled":
            return None
        row, forces, size, ipm_time = self._kernel_one(w_ext)
        passed = row[OUT_CODE] == IPM_OPTIMAL and self.verifier.accepts(w_ext, forces)
        if passed and not near_edge(self.verifier, w_ext, forces, size):
            return FlatAnswer(forces.reshape(-1), 0, self._extras_one(row, ipm_time),
                              ipm_time, int(row[OUT_ITER]))  # solver_time, iterations
        self._pending = (w_ext.copy(), row, forces, ipm_time, passed)
        return None

    def _solve(self, w_ext: np.ndarray) -> RawResult:
        """One wrench by the lane-free kernel (engine ``"compiled"``); the batch path's rules.

        The method, certificates, verification, fallback and edge check of
        :meth:`_solve_batch`, for one wrench: a verified optimum that is not near the edge
        stands; any other outcome takes :meth:`_settle`, as a batch's wrench does. The
        kernel's answer that :meth:`_solve_flat` kept for this wrench is used, not solved
        again.
        """
        if self.engine != "compiled":
            return self._solve_batch(w_ext[None, :]).row(0)
        pending, self._pending = self._pending, None
        if pending is not None and np.array_equal(pending[0], w_ext):
            _, row, forces, ipm_time, passed = pending
        else:
            row, forces, size, ipm_time = self._kernel_one(w_ext)
            passed = row[OUT_CODE] == IPM_OPTIMAL and self.verifier.accepts(w_ext, forces)
            if passed and not near_edge(self.verifier, w_ext, forces, size):
                return RawResult(Status.OPTIMAL, "optimal", forces=forces,
                                 iterations=int(row[OUT_ITER]),
                                 extras=self._extras_one(row, ipm_time), solver_time=ipm_time)
        return self._settle(w_ext[None, :], one_result(row, forces.reshape(-1)), ipm_time,
                            [passed]).row(0)

    def _confirmed(self, w_ext: np.ndarray, extras: dict, messages: list[str], i: int) -> bool:
        """Tell whether the kept Clarabel confirms the Farkas verdict on wrench ``i``.

        A confirmed verdict stands (``extras["confirmed_by"]``, no fallback); otherwise
        Clarabel's answer replaces it (kept for the fallback loop, not solved twice).
        """
        start = time.perf_counter()
        raw = self.fallback_solver()._solve(w_ext)
        self._own_wall[i] += time.perf_counter() - start
        self._confirm_time[i] = raw.solver_time
        if raw.status is Status.UNBALANCEABLE:
            extras["confirmed_by"] = "clarabel"
            messages[i] = f"{_UNBALANCEABLE}, confirmed by Clarabel"
            return True
        self._clarabel_raw[i] = raw
        return False

    def _solve_batch(self, wrenches: np.ndarray) -> RawBatch:
        """All wrenches by the interior-point method; Clarabel for the ones it does not finish.

        The forces are checked here too, to send the wrenches whose interior-point forces
        fail verification to the fallback; the base class verifies every answer again.
        """
        n = len(wrenches)
        start = time.perf_counter()
        res = solve_conic_batch(self.data, wrenches, tol=self.tol, max_iter=self.max_iter,
                                engine=self.engine)
        ipm_each = (time.perf_counter() - start) / n
        passed = self.verifier.check_many(wrenches, res.forces).ok
        raw = self._settle(wrenches, res, ipm_each, passed)
        # each wrench's backend time: its share of the batch, plus its own Clarabel calls
        # (so that no wrench's solver_time, which counts them, exceeds its solve_time)
        own = self._own_wall
        raw.backend_time = (time.perf_counter() - start - own.sum()) / n + own
        return raw

    def _settle(self, wrenches: np.ndarray, res: BatchResult, ipm_each: float,
                passed: Any) -> RawBatch:
        """Turn the interior-point results into answers: certificates, fallback, edge check.

        ``passed`` says, per wrench, whether the interior-point forces pass verification;
        ``ipm_each`` is the interior-point time per wrench.
        """
        n = len(wrenches)
        passed = np.asarray(passed, dtype=bool).tolist()
        codes = res.code.tolist()
        iterations: list[int | None] = list(res.iterations.tolist())
        forces = np.array(res.forces, dtype=float)
        has = np.array([c == IPM_OPTIMAL for c in codes])
        status = [Status.OPTIMAL if c == IPM_OPTIMAL else Status.UNBALANCEABLE for c in codes]
        backend_status = ["optimal" if c == IPM_OPTIMAL else "infeasible" for c in codes]
        messages = ["" if c == IPM_OPTIMAL else _UNBALANCEABLE for c in codes]
        solvers: list[str | None] = [None] * n
        self._confirm_time = {}
        self._own_wall = np.zeros(n)  # wall seconds of each wrench's own Clarabel calls
        clock = time.perf_counter
        extras = [
            {"primal_residual": p, "dual_residual": d, "gap": g, "objective": o,
             "backend_solve_time": ipm_each, "fallback": False}
            for p, d, g, o in zip(res.primal_residual.tolist(), res.dual_residual.tolist(),
                                  res.gap.tolist(), res.objective.tolist())
        ]
        retry = [i for i, c in enumerate(codes)
                 if not (c == IPM_OPTIMAL and passed[i]) and not (
                     c == IPM_UNBALANCEABLE and self._confirmed(wrenches[i], extras[i],
                                                                 messages, i))]
        solver_time: list[float | None] = [ipm_each] * n  # the batch kernel's call over n
        for i, more in self._confirm_time.items():
            solver_time[i] = _plus(solver_time[i], more)
        for i in retry:
            reason = _fallback_reason(codes[i], iterations[i], self.max_iter)
            kept = self._clarabel_raw.pop(i, None)  # its time is counted already
            begun = clock()
            raw = kept or self.fallback_solver()._solve(wrenches[i])
            self._own_wall[i] += clock() - begun
            if kept is None:
                solver_time[i] = _plus(solver_time[i], raw.solver_time)
            status[i], backend_status[i], messages[i] = raw.status, raw.backend_status, \
                raw.message
            has[i] = raw.forces is not None
            if has[i]:
                forces[i] = np.asarray(raw.forces, dtype=float).reshape(self.grasp.m, 4)
            extras[i] = dict(raw.extras)  # Clarabel's own objective, not the certificate
            extras[i].update(
                fallback=True, fallback_reason=reason, ipm_iterations=iterations[i],
                backend_solve_time=ipm_each + raw.extras.get("backend_solve_time", 0.0),
            )
            iterations[i] = raw.iterations
            solvers[i] = f"{self.solver}+clarabel"
        self._clarabel_raw.clear()
        edge = near_edges(self.verifier, wrenches, forces)
        for i in range(n):  # verified interior-point forces near the edge: settle_edge
            if solvers[i] is None and has[i] and passed[i] and edge[i]:
                begun = clock()
                raw = self.fallback_solver().settle_edge(
                    wrenches[i], RawResult(Status.OPTIMAL, "optimal", forces=forces[i],
                                           solver_time=0.0))
                self._own_wall[i] += clock() - begun
                solver_time[i] = _plus(solver_time[i], raw.solver_time)
                if raw.extras.get("within_tolerance"):
                    forces[i], backend_status[i], messages[i] = raw.forces, \
                        raw.backend_status, raw.message
                    extras[i].update(raw.extras)
                    iterations[i] = raw.iterations
                    solvers[i] = f"{self.solver}+clarabel"
        for ex in extras:
            ex["fallbacks"] = len(retry)
        self.fallbacks += len(retry)
        return RawBatch(status=status, backend_status=backend_status, forces=forces,
                        has_forces=has, iterations=iterations, messages=messages,
                        extras=extras, solvers=solvers, solver_time=solver_time)


def _plus(a: float | None, b: float | None) -> float | None:
    """Add two solver times; None once either is unknown (a solver call that raised)."""
    return None if a is None or b is None else a + b


_UNBALANCEABLE = "the grasp cannot balance this wrench (Farkas certificate)"

_FALLBACK_REASON = {
    IPM_OPTIMAL: "verification of the interior-point forces failed",
    IPM_UNBALANCEABLE: "Clarabel did not confirm the interior-point method's Farkas "
                       "certificate",
    IPM_FAILED: "the interior-point method did not converge in {max_iter} steps",
}
"""Why a wrench goes to the fallback, by the interior-point method's code."""

_BREAKDOWN = ("the interior-point method broke down after {steps} steps (a Newton step not "
              "finite, or no Cholesky factor of its Schur complement)")
"""The reason of an ``IPM_FAILED`` that stopped before ``max_iter`` steps."""


def _fallback_reason(code: int, steps: int | None, max_iter: int) -> str:
    """Why a wrench goes to the fallback: a breakdown before the step limit is not the limit."""
    if code == IPM_FAILED and steps is not None and steps < max_iter:
        return _BREAKDOWN.format(steps=steps)
    return _FALLBACK_REASON[code].format(max_iter=max_iter)
