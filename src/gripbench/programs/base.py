"""The compile-once / solve-many contract every backend implements.

A backend subclasses :class:`CompiledProblem`, does its per-grasp work in ``__init__``
(edges, primitive wrenches, the solver model; the class measures it as ``build_time``) and
implements :meth:`~CompiledProblem._solve` for one wrench, which returns a
:class:`RawResult`. A backend that solves many wrenches at once also overrides
:meth:`~CompiledProblem._solve_batch`, which returns a :class:`RawBatch`; by default it
loops over ``_solve``.

The public :meth:`~CompiledProblem.solve` and :meth:`~CompiledProblem.solve_many` belong to
the base class and are not overridden: they validate the wrenches, call the backend, verify
all its forces in one compiled pass (:class:`~gripbench.verify.Verifier`) and build every
:class:`~.solution.Solution` in one place (:meth:`~CompiledProblem._solution`), so
no backend can hand back unchecked forces. Times are ``time.perf_counter``: each Solution
records the backend's and the verification's parts of its ``solve_time`` apart.

Force units. Every formulation's optimum is homogeneous of degree one in the wrench, but
solvers have absolute tolerances and floating point has a range. So a backend never sees
the wrench as given: :meth:`CompiledProblem.wrench_scale` (the largest force component, or
torque component over the grasp's length scale) divides it out before the solve, the forces
are verified in those normalized units, and only the verified answer is scaled back. The
backend gets its own copy of the wrenches: one it changes in place is still verified
against the caller's. The
zero wrench is balanced by zero forces (the unique optimum of every formulation: normal
forces are non-negative and a cone's only point with ``f_n = 0`` is zero); no backend is
called for it.
"""

from __future__ import annotations

import functools
import math
import threading
import time
from abc import ABCMeta, abstractmethod
from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np

from gripbench.errors import InputError
from gripbench.model.grasp import Grasp
from gripbench.programs.contract import (
    backend_error,
    call_hook,
    checked_batch,
    checked_result,
    one_at_a_time,
)
from gripbench.programs.objectives import check_spin_scale, objective_value, require_objective
from gripbench.programs.raw_result import FlatAnswer, RawBatch, RawResult
from gripbench.programs.solution import Solution, Status
from gripbench.validation import as_wrench, as_wrench_array, check_resolution
from gripbench.verify import BatchVerification, Tolerances, Verifier
from gripbench.verify import compiled_kernel as _verify_kernel

__all__ = ["CompiledProblem", "RawBatch", "RawResult"]

_NO_FORCES = "backend reported success but returned no forces"


class _TimedBuild(ABCMeta):
    """Measures the construction of every :class:`CompiledProblem` as its ``build_time``."""

    def __call__(cls, *args: Any, **kwargs: Any) -> Any:
        start = time.perf_counter()
        problem = super().__call__(*args, **kwargs)
        problem.build_time = time.perf_counter() - start
        problem._calls = threading.RLock()  # one solve at a time: see contract.one_at_a_time
        return problem


class CompiledProblem(metaclass=_TimedBuild):
    """A grasp compiled into one formulation and backend, ready to solve many wrenches.

    Parameters
    ----------
    grasp : Grasp
    J, K : int
        Linearization resolution (ignored by the exact formulations but recorded).
    tolerances : Tolerances, optional
        Verification tolerances.

    Attributes
    ----------
    build_time : float
        Seconds the construction took (``time.perf_counter``), set by the class.
    verifier : Verifier
        The verification every returned force passes.
    """

    formulation: ClassVar[str]
    backend: ClassVar[str]
    scaled_extras: dict[str, int] = {  # noqa: RUF012 (an instance may extend it)
        "objective": 1, "backend_objective": 1, "polar_value": 1,
    }
    """Extras that are homogeneous in the wrench, with their degree (scaled back per solve;
    ``backend_objective`` is of degree 2 for ``norm2``: see :meth:`_set_objective`)."""
    objectives: ClassVar[tuple[str, ...]] = ("sum_normal",)
    """The objectives this backend can optimize (:mod:`~.objectives`).

    The first is the default.
    """
    exact: ClassVar[bool] = False
    """Whether the backend optimizes over the exact cones (its optimum is the true one), so
    that it may serve as a sweep's exact reference; False for any linearization. Asked
    through :func:`.is_exact`."""
    _calls: threading.RLock
    """Taken by :meth:`solve` and :meth:`solve_many`: one call on a problem at a time."""

    def __init__(
        self, grasp: Grasp, *, J: int = 10, K: int = 1, tolerances: Tolerances | None = None
    ) -> None:
        self.grasp = grasp
        self.J, self.K = check_resolution(J, K)
        if tolerances is not None and not isinstance(tolerances, Tolerances):
            raise InputError(
                f"tolerances must be a gripbench.Tolerances, got {tolerances!r}; "
                "write tolerances=gb.Tolerances(residual=...)"
            )
        self.tolerances = tolerances or Tolerances()
        self.verifier = Verifier(grasp, self.tolerances)
        # the torque unit of wrench_scale: the largest distance of a contact from the frame's
        # origin (the lever arm of the torques the backends see)
        self.length_scale = max(float(np.linalg.norm(c.position))
                                for c in grasp.contacts) or 1.0
        self._shape = (grasp.m, 4)  # forces of one wrench
        self.build_time = 0.0
        self.objective = type(self).objectives[0]
        self.spin_scale = 1.0

    def _set_objective(self, objective: str | None, spin_scale: float = 1.0) -> None:
        """Check and keep the objective (one of :attr:`objectives`) and ``spin_scale``."""
        self.objective = require_objective(
            self.formulation, self.backend, self.objectives, objective
        )
        norm2 = self.objective == "norm2"
        size = float(self.verifier.radius.max()) or 1.0  # the grasp's own size (about c)
        self.spin_scale = check_spin_scale(spin_scale, size if norm2 else None)
        if norm2:  # the backends' own value is quadratic in the wrench
            self.scaled_extras = {**type(self).scaled_extras, "backend_objective": 2}

    @property
    def solver(self) -> str:
        """Name of the underlying numerical solver."""
        return self.backend

    def wrench_scale(self, wrenches: np.ndarray) -> np.ndarray:
        """Return the force unit of each wrench, shape (n,): a power of two.

        The largest power of two not above ``max(max_k |F_k|, max_k |T_k| / L)``, so that
        dividing by it is exact (a grasp ``1e8`` from its origin has torques whose rounding
        would otherwise move the wrench by ``1e-6`` of its own scale about the contacts).

        ``L`` is the largest distance of a contact from the object origin (1 if all sit at
        it), so the scale does not depend on the length unit; maxima of absolute values
        neither overflow nor underflow. Zero for the zero wrench.
        """
        w = np.abs(np.atleast_2d(wrenches))
        scale = np.maximum(w[:, :3].max(axis=1), w[:, 3:].max(axis=1) / self.length_scale)
        mantissa, exponent = np.frexp(scale)  # a power of two: dividing by it is exact
        return np.where((mantissa > 0.0) & np.isfinite(scale), np.ldexp(0.5, exponent), scale)

    def unit_wrenches(self, wrenches: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Wrenches (n, 6) divided by :meth:`wrench_scale`, and the scales (n,).

        For the batch paths of backends that override ``solve_many``: the zero wrench keeps
        the scale 1 (it stays zero). Solve and verify the divided wrenches, then multiply
        forces, coefficients and total normal force of row ``i`` by ``scales[i]``.
        """
        units = self.wrench_scale(wrenches)
        units[units == 0.0] = 1.0
        return wrenches / units[:, None], units

    def _zero_result(self) -> RawResult:
        """Return the zero wrench's answer: zero forces (and zero coefficients where there are)."""
        lin = getattr(self, "lin", None)
        return RawResult(
            Status.OPTIMAL,
            "zero wrench",
            forces=np.zeros((self.grasp.m, 4)),
            coefficients=None if lin is None else np.zeros(lin.n_primitives),
            iterations=0,
            solver_time=0.0,  # no solver sees the zero wrench
        )

    # ------------------------------------------------------------ backend hooks
    @abstractmethod
    def _solve(self, w_ext: np.ndarray) -> RawResult:
        """Solve for one validated wrench (6,); must not raise on solver failure."""

    def _solve_flat(self, w_ext: np.ndarray) -> FlatAnswer | None:
        """Answer one wrench on a lean path (a :class:`~.raw_result.FlatAnswer`), or None.

        The documented hook for a backend with a fast path for one wrench: it returns a
        :class:`~.raw_result.FlatAnswer` (a fresh flat array of the coefficients and the
        forces, its extras, the solver's own time and iterations) for a backend status
        ``"optimal"``. None (the default) sends the wrench to :meth:`_solve`. The forces are
        verified like every other backend's.
        """
        return None

    def _solve_batch(self, wrenches: np.ndarray) -> RawBatch:
        """Solve for validated wrenches (n, 6); by default one :meth:`_solve` per row."""
        results, times = [], np.empty(len(wrenches))
        clock = time.perf_counter
        for i, w in enumerate(wrenches):
            start = clock()
            results.append(checked_result(self, self._solve(w)))
            times[i] = clock() - start
        return RawBatch.from_results(results, self.grasp.m, backend_time=times)

    def _solve_some(self, wrenches: np.ndarray, zero: np.ndarray) -> RawBatch:
        """Run the batch hook on the nonzero wrenches; give zero forces for the zero ones."""
        rows = np.flatnonzero(~zero)
        results = [self._zero_result() for _ in range(len(wrenches))]
        if not rows.size:
            return RawBatch.from_results(results, self.grasp.m)
        start = time.perf_counter()
        sub = self._solve_batch(wrenches[rows])
        elapsed = time.perf_counter() - start
        for k, i in enumerate(rows.tolist()):
            results[i] = sub.row(k)
        # the batch hook's time is the nonzero rows' alone: a solver time it shares over
        # those rows must not exceed the solve time of a share over all n
        times = np.zeros(len(wrenches))
        times[rows] = elapsed / rows.size if sub.backend_time is None else sub.backend_time
        return RawBatch.from_results(results, self.grasp.m, backend_time=times)

    # ------------------------------------------------------------ public API
    @one_at_a_time
    def solve(self, w_ext: Any) -> Solution:
        """Solve the force distribution for one external wrench (6,).

        ``solve_time`` is this call's wall time: validation, backend, verification and the
        Solution. One wrench takes a lean path (scalar force unit, :meth:`Verifier.check_one
        <gripbench.verify.Verifier.check_one>`), with the criteria of :meth:`solve_many`.
        """
        clock = time.perf_counter
        start = clock()
        w, unit = self._unit_free(w_ext)
        if unit == 0.0:
            unit, raw = 1.0, self._zero_result()
        else:  # the backend gets a copy: the forces are verified against the caller's wrench
            try:  # a backend's exception is a SolverError (contract.py)
                flat = self._solve_flat(w.copy())
            except Exception as exc:
                raise backend_error(self, exc, "_solve_flat") from exc
            if flat is not None:
                return self._solution_flat(w, unit, flat, start)
            raw = checked_result(self, call_hook(self, "_solve", w.copy()))
        backend_done = clock()
        status, forces, verdict, reasons = raw.status, None, None, None
        if status is Status.OPTIMAL and raw.forces is not None:
            forces = raw.forces
            if type(forces) is not np.ndarray or forces.dtype != np.float64:
                forces = np.asarray(forces, dtype=float)
            forces = forces.reshape(self._shape)
            verdict = self.verifier.check_one(w, forces, raw.coefficients)
            if not verdict[0]:
                reasons = functools.partial(self._reasons_one, w, forces, raw.coefficients)
        verified = clock()
        sol = self._solution(
            verdict, unit, status=status, backend_status=raw.backend_status, forces=forces,
            coefficients=raw.coefficients, iterations=raw.iterations, message=raw.message,
            extras=raw.extras, backend_time=backend_done - start,
            verification_time=verified - backend_done, batch_size=1, reasons=reasons,
            solver=raw.solver, solver_time=raw.solver_time,
        )
        sol.solve_time = clock() - start
        return sol

    def _unit_free(self, w_ext: Any) -> tuple[np.ndarray, float]:
        """Validate one wrench; return it divided by its force unit, and the unit.

        The unit is :meth:`wrench_scale`'s; 0 for the zero wrench (returned as given). Every
        wrench takes one compiled call (:func:`gripbench.verify.kernel.normalize_one`),
        which is compiled for writable C-contiguous float64 arrays: a read-only or strided
        float64 wrench (``np.load(mmap_mode=...)``, ``DataFrame.to_numpy()``, a column of a
        larger array) is first copied into a fresh buffer, anything else (a list, another
        dtype) is validated by :func:`as_wrench` first. A wrench the kernel finds not
        finite gets :func:`as_wrench`'s error.
        """
        normalize = _normalizer()
        if normalize:
            src = _kernel_wrench(w_ext)
            out = np.empty(6)
            unit = normalize(src, self.length_scale, out)
            if unit > 0.0:
                return out, unit
            if unit == 0.0:
                return src, 0.0
        w, _ = _one_wrench(w_ext)  # raises InputError for the wrench normalize refused
        unit = float(self.wrench_scale(w)[0])  # a power of two, as normalize_one's
        return (w / unit if unit else w), unit

    def _solution_flat(
        self, w: np.ndarray, unit: float, flat: FlatAnswer, start: float,
    ) -> Solution:
        """Verify and wrap the answer of :meth:`_solve_flat` for the wrench ``w`` (unit-free)."""
        clock = time.perf_counter
        backend_done = clock()
        out, n, extras, solver_time, iterations = flat
        verdict = self.verifier.check_and_scale(w, out, n, unit)  # scales out when it passes
        verified = clock()
        forces = out[n:].reshape(self._shape)
        coefficients = out[:n] if n else None
        ok = verdict[0]
        if ok and self.objective == "sum_normal":
            sol = self._verified_row(verdict, unit, "optimal", forces, coefficients,
                                     iterations, "", extras, backend_done - start,
                                     verified - backend_done, 1, None, solver_time)
        else:
            reasons = None if ok else functools.partial(self._reasons_one, w, forces,
                                                         coefficients)
            sol = self._solution(
                verdict, unit, status=Status.OPTIMAL, backend_status="optimal", forces=forces,
                coefficients=coefficients, iterations=iterations, message="", extras=extras,
                backend_time=backend_done - start, verification_time=verified - backend_done,
                batch_size=1, reasons=reasons, scaled=ok, solver_time=solver_time,
            )
        sol.solve_time = clock() - start
        return sol

    def _reasons_one(
        self, w: np.ndarray, forces: np.ndarray, coefficients: np.ndarray | None
    ) -> tuple[str, ...]:
        """Say why one wrench's forces were rejected (the batch verification's reasons)."""
        lam = None if coefficients is None else coefficients.reshape(1, -1)
        check = self.verifier.check_many(w.reshape(1, 6), forces.reshape(1, self.grasp.m, 4), lam)
        return self.verifier.reasons(check, 0)

    @one_at_a_time
    def solve_many(self, wrenches: Any) -> list[Solution]:
        """Solve for each row of an (n, 6) array of external wrenches.

        The backend's :meth:`_solve_batch` gets the whole array and gripbench verifies all
        its forces at once. Each Solution's ``solve_time`` is its own backend time (when the
        backend measured wrenches one by one; else the batch's backend time over ``n``)
        plus ``1/n`` of the shared rest: validation, verification and the Solutions.
        """
        clock = time.perf_counter
        start = clock()
        W = as_wrench_array(wrenches)
        n = len(W)
        if n == 0:
            return []
        units = self.wrench_scale(W)
        zero = units == 0.0
        units[zero] = 1.0
        W = W / units[:, None]  # normalized wrenches: see wrench_scale
        given = W.copy()  # the backend may scribble on its wrenches; verify against these
        raw = checked_batch(self, call_hook(self, "_solve_batch", W) if not zero.any()  # see
                            else call_hook(self, "_solve_some", W, zero), n)  # contract.py
        W = given
        backend_done = clock()
        claimed = np.array([s is Status.OPTIMAL for s in raw.status]) & raw.has_forces
        check = None
        if claimed.any():
            lam = raw.coefficients
            if claimed.all():
                check = self.verifier.check_many(W, raw.forces, lam)
            else:  # verify the claimed rows only, scattered back to the batch's rows
                rows = np.flatnonzero(claimed)
                sub = self.verifier.check_many(W[rows], raw.forces[rows],
                                               None if lam is None else lam[rows])
                check = _scatter(sub, rows, n)
        verified = clock()
        if raw.backend_time is None:
            backend = np.full(n, (backend_done - start) / n)
        else:
            backend = raw.backend_time
        verification = (verified - backend_done) / n
        iterations = raw.iterations or [None] * n
        messages = raw.messages or [""] * n
        extras = raw.extras or [{} for _ in range(n)]
        solvers = raw.solvers or [None] * n
        solver_times = raw.solver_time or [None] * n
        lam = raw.coefficients
        has, times, unit = raw.has_forces.tolist(), backend.tolist(), units.tolist()
        with np.errstate(over="ignore", invalid="ignore"):  # rows without forces may be nan
            forces_all = raw.forces * units[:, None, None]  # back to the caller's units
            lam_all = None if lam is None else lam * units[:, None]
        verdicts: list = [None] * n
        if check is not None:
            verdicts = list(zip(check.ok.tolist(), check.total_normal_force.tolist(),
                                check.residual.tolist(), check.cone_violation.tolist()))
        sols = []
        lean = self.objective == "sum_normal"
        for i in range(n):
            verdict = verdicts[i]
            if lean and verdict is not None and verdict[0] and has[i] \
                    and raw.status[i] is Status.OPTIMAL:
                sols.append(self._verified_row(
                    verdict, unit[i], raw.backend_status[i], forces_all[i],
                    None if lam_all is None else lam_all[i], iterations[i], messages[i],
                    extras[i], times[i], verification, n, solvers[i], solver_times[i]))
                continue
            sols.append(self._solution(
                verdict, unit[i], status=raw.status[i], backend_status=raw.backend_status[i],
                forces=forces_all[i] if has[i] else None,
                coefficients=None if lam_all is None else lam_all[i],
                iterations=iterations[i], message=messages[i], extras=extras[i],
                backend_time=times[i], verification_time=verification, batch_size=n,
                reasons=None if check is None else functools.partial(self.verifier.reasons,
                                                                      check, i),
                solver=solvers[i], scaled=True, solver_time=solver_times[i],
            ))
        shared = (clock() - start - float(backend.sum())) / n  # validation, checks, Solutions
        for sol in sols:
            sol.solve_time = sol.backend_time + shared
        return sols

    def _verified_row(
        self, verdict: tuple[bool, float, float, float], unit: float, backend_status: str,
        forces: np.ndarray, coefficients: np.ndarray | None, iterations: int | None,
        message: str, extras: dict[str, Any], backend_time: float,
        verification_time: float, batch_size: int, solver: str | None,
        solver_time: float | None = None,
    ) -> Solution:
        """Build the Solution of a verified optimal answer for ``sum_normal``.

        What :meth:`_solution` builds for it (forces and coefficients already in the
        caller's units), without its general branches: the lean single path and every
        verified row of a batch come here.
        """
        total = verdict[1] * unit
        why = self._out_of_range(forces, unit, total)
        if why:
            return self._solution(
                (False, *verdict[1:]), unit, status=Status.OPTIMAL,
                backend_status=backend_status, forces=forces, coefficients=coefficients,
                iterations=iterations, message=message, extras=extras,
                backend_time=backend_time, verification_time=verification_time,
                batch_size=batch_size, reasons=lambda: (why,), solver=solver, scaled=True,
                solver_time=solver_time)
        extras["batch_size"] = batch_size
        extras["wrench_scale"] = unit  # a power of two, often 1: said whatever it is
        if unit != 1.0:
            self._scale_extras(extras, unit)
        # positional, in the order of Solution's fields (a call with 18 keywords costs
        # about three times as much); the tests compare it with _solution field by field.
        # solver_time by name: it does not depend on where the field sits
        return Solution(
            self.formulation, self.backend, solver or self.solver, Status.OPTIMAL,
            backend_status, forces, coefficients, total, verdict[2], verdict[3],
            self.build_time, 0.0, backend_time, verification_time, iterations, message,
            extras, total, solver_time=solver_time,
        )

    def _out_of_range(self, forces: np.ndarray, unit: float, total: float) -> str:
        """Say why verified forces, scaled back to the caller's units, cannot stand; or "".

        The verification works on the wrench divided by its force unit; scaled back, forces
        can overflow float64 (a wrench near 1e308, or a tiny friction coefficient) or fall so
        deep into the subnormal numbers that their rounding alone breaks the equilibrium
        (a wrench near 5e-324). ``forces`` and ``total`` are in the caller's units, ``unit``
        the force unit they were scaled back by. Checked only when ``unit`` or ``total`` lies
        outside ``[_SAFE_LOW, _SAFE_HIGH]`` (a force can only overflow or underflow then:
        tangential forces are at most ``MAX_FRICTION`` times the normal ones).
        """
        if _SAFE_LOW <= unit <= _SAFE_HIGH and _SAFE_LOW <= abs(total) <= _SAFE_HIGH:
            return ""
        if not math.isfinite(total) or not np.isfinite(forces).all():
            return (f"the forces overflow float64 in the caller's units (total normal force "
                    f"{total:.3g}); express the wrench in larger units")
        biggest = float(np.abs(forces).max())
        floor = _SUBNORMAL_STEP / (_ROUNDING_SHARE * self.tolerances.residual)
        if 0.0 < biggest < floor:
            return (f"the forces underflow float64 in the caller's units (largest "
                    f"{biggest:.3g}, below {floor:.3g} their rounding breaks the equilibrium); "
                    f"express the wrench in smaller units")
        return ""

    # ------------------------------------------------------------ the one builder
    def _scale_extras(self, extras: dict[str, Any], unit: float) -> None:
        """Scale the homogeneous extras (:attr:`scaled_extras`) back by ``unit``, in place."""
        extras["wrench_scale"] = unit
        for key, degree in self.scaled_extras.items():
            value = extras.get(key)
            if isinstance(value, float):
                for _ in range(degree):  # float products overflow to inf, honestly
                    value *= unit
                extras[key] = value

    def _solution(
        self,
        verdict: tuple[bool, float, float, float] | None,
        unit: float,
        *,
        status: Status,
        backend_status: str,
        forces: np.ndarray | None,
        coefficients: np.ndarray | None,
        iterations: int | None,
        message: str,
        extras: dict[str, Any],
        backend_time: float,
        verification_time: float,
        batch_size: int,
        reasons: Callable[[], tuple[str, ...]] | None = None,
        solver: str | None = None,
        scaled: bool = False,
        solver_time: float | None = None,
    ) -> Solution:
        """Build a Solution: found only if the backend succeeded and passed verification.

        Solutions are made here only, but for verified ``sum_normal`` answers, which
        :meth:`_verified_row` builds with the same fields.

        ``verdict`` is ``(ok, total_normal_force, residual, cone_violation)`` of the forces
        (None when there are none to check), ``reasons`` says why they were rejected;
        ``solver`` replaces the problem's solver name (a fallback solver). The backend
        worked on the wrench divided by ``unit``: forces, coefficients, the total normal
        force and the homogeneous extras are scaled back to the caller's units (``scaled``:
        the caller has already multiplied forces and coefficients by ``unit``).
        ``solver_time`` is the backend's :attr:`RawResult.solver_time`, kept as it is.
        """
        extras["batch_size"] = batch_size
        extras["wrench_scale"] = unit
        solver = solver or self.solver
        if unit != 1.0:
            self._scale_extras(extras, unit)
            with np.errstate(over="ignore", under="ignore"):  # see _out_of_range
                if forces is not None and not scaled:
                    forces = forces * unit
                if coefficients is not None and not scaled:
                    coefficients = np.asarray(coefficients) * unit
        if status is Status.OPTIMAL and forces is not None and verdict is not None:
            ok, total, residual, cone = verdict
            total = total * unit
            why = self._out_of_range(forces, unit, total) if ok else ""
            if why:
                ok, reasons = False, lambda: (why,)
            if ok:
                value = total if self.objective == "sum_normal" else objective_value(
                    forces, self.objective, self.spin_scale)
                return Solution(
                    formulation=self.formulation, backend=self.backend, solver=solver,
                    status=status, backend_status=backend_status, forces=forces,
                    coefficients=coefficients, total_normal_force=total, residual=residual,
                    cone_violation=cone, build_time=self.build_time,
                    backend_time=backend_time, verification_time=verification_time,
                    iterations=iterations, message=message, extras=extras, objective=value,
                    solver_time=solver_time,
                )
            extras["rejected_forces"] = forces
            if coefficients is not None:
                extras["rejected_coefficients"] = np.asarray(coefficients)
            status = Status.VERIFICATION_FAILED
            message = "; ".join(reasons()) if reasons is not None else "verification failed"
        elif status is Status.OPTIMAL:
            status, message, residual, cone = Status.SOLVER_FAILED, message or _NO_FORCES, \
                np.inf, np.inf
        else:
            residual = cone = np.inf
        return Solution(
            formulation=self.formulation, backend=self.backend, solver=solver,
            status=status, backend_status=backend_status, residual=residual,
            cone_violation=cone, build_time=self.build_time, backend_time=backend_time,
            verification_time=verification_time, iterations=iterations, message=message,
            extras=extras, solver_time=solver_time,
        )

    def sensitivity(self, w_ext: Any, wrt: Any = ("wrench", "positions", "normals", "friction"),
                    *, solution: Solution | None = None) -> Any:
        """Differentiate the answer for ``w_ext``: gradient of the optimum, Jacobian of the forces.

        Delegates to :func:`gripbench.analysis.sensitivity.compute_sensitivity` (see there);
        returns a :class:`~gripbench.analysis.sensitivity.Sensitivity`. ``solution`` is this
        problem's answer for ``w_ext`` when already solved.
        """
        from gripbench.analysis.sensitivity import compute_sensitivity

        return compute_sensitivity(self, w_ext, wrt, solution)

    def __repr__(self) -> str:
        """Show the backend class, its grasp, J, K and build time."""
        return (
            f"{type(self).__name__}(grasp={self.grasp!r}, J={self.J}, K={self.K}, "
            f"build_time={self.build_time:.3g}s)"
        )


_NORMALIZE: Any = None
_SAFE_LOW, _SAFE_HIGH = 1e-280, 1e280
"""Force units and total normal forces between these leave scaled-back forces inside float64's
normal range (friction coefficients are at most 1e12)."""
_SUBNORMAL_STEP = float(np.finfo(np.float64).smallest_subnormal)
"""Spacing of the subnormal float64 numbers (the rounding step of a scaled-back force)."""
_ROUNDING_SHARE = 1e-2
"""Rounding of scaled-back forces may take this share of the residual tolerance."""


def _normalizer() -> Any:
    """Return the compiled :func:`~gripbench.verify.kernel.normalize_one` (False: no numba)."""
    global _NORMALIZE
    if _NORMALIZE is None:
        kernel = _verify_kernel()
        _NORMALIZE = kernel.normalize_one if kernel else False
    return _NORMALIZE


def _kernel_wrench(w_ext: Any) -> np.ndarray:
    """Return ``w_ext`` as the writable C-contiguous float64 (6,) array the kernels take.

    A writable C-contiguous float64 (6,) array is returned as it is; a read-only or strided
    one is copied; anything else is validated by :func:`as_wrench` (its InputError) and
    copied when the result is not such an array.
    """
    if type(w_ext) is np.ndarray and w_ext.dtype == np.float64 and w_ext.shape == (6,):
        flags = w_ext.flags
        if flags.writeable and flags.c_contiguous:
            return w_ext
        return np.array(w_ext)  # a fresh writable C-contiguous copy
    w = as_wrench(w_ext)
    flags = w.flags
    if w.dtype != np.float64 or not (flags.writeable and flags.c_contiguous):
        w = np.array(w, dtype=np.float64)
    return w


def _one_wrench(w_ext: Any) -> tuple[np.ndarray, list[float]]:
    """Return one validated wrench (6,) and its entries as floats (:func:`as_wrench`'s checks)."""
    if type(w_ext) is np.ndarray and w_ext.shape == (6,) and w_ext.dtype == np.float64:
        wl = w_ext.tolist()
        if all(map(math.isfinite, wl)):
            return w_ext, wl
    w = as_wrench(w_ext)
    return w, w.tolist()


def _scatter(sub: BatchVerification, rows: np.ndarray, n: int) -> BatchVerification:
    """Place a verification of some rows of a batch at those rows of an n-row batch."""

    def put(values: np.ndarray, fill: float | bool) -> np.ndarray:
        out = np.full(n, fill, dtype=values.dtype)
        out[rows] = values
        return out

    return BatchVerification(
        ok=put(sub.ok, False), residual=put(sub.residual, np.inf),
        cone_violation=put(sub.cone_violation, np.inf),
        min_coefficient=put(sub.min_coefficient, np.nan),
        total_normal_force=put(sub.total_normal_force, np.nan),
        allowance=put(sub.allowance, np.inf),
    )
