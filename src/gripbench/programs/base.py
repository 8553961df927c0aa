"""The compile-once / solve-many contract every backend implements (``docs/backends.md``).

A backend subclasses :class:`CompiledProblem` and declares its facts as class attributes
(``formulation``, ``backend``, ``exact``, ``objectives``, ``default_solver``: the registry
asks them, never a name). Its ``__init__`` does the per-grasp work (the class measures it as
``build_time``); :meth:`~CompiledProblem._solve` answers one wrench with a
:class:`RawResult`. Optional hooks: ``_solve_batch`` (many wrenches, a :class:`RawBatch`;
by default one ``_solve`` per row) and ``_solve_flat`` (a lean path for one wrench, a
:class:`~.raw_result.FlatAnswer`; by default None: the wrench goes to ``_solve``).

Construction: ``objective`` and ``spin_scale`` are the contract's, not a backend's
parameters: the class takes them (``Backend(grasp, objective="norm2", ...)``), checks them
against ``objectives`` and sets :attr:`~CompiledProblem.objective` and
:attr:`~CompiledProblem.spin_scale` before the backend's ``__init__`` runs. A linearized
backend takes ``J, K`` (passed on to ``super().__init__``); an exact one takes none.

The public :meth:`~CompiledProblem.solve` and :meth:`~CompiledProblem.solve_many` are the
base class's: they validate the wrenches, call the hooks, verify every force
(:class:`~gripbench.verify.Verifier`) and build every :class:`~.solution.Solution` with
:func:`~.solution_builder.build_solution`, so no backend hands back unchecked forces. Each
Solution records the backend's and the verification's parts of its ``solve_time``.

A backend sees each wrench divided by its force unit (:mod:`.wrench_units`), as its own copy;
forces are verified in those units against the caller's wrench, then scaled back. The zero
wrench is balanced by zero forces (every formulation's unique optimum); no backend sees it.
"""

from __future__ import annotations

import functools
import threading
import time
from abc import abstractmethod
from typing import Any, ClassVar, TypeVar, cast

import numpy as np

from gripbench.errors import InputError
from gripbench.model.grasp import Grasp
from gripbench.programs.contract import (
    Construction,
    backend_error,
    call_hook,
    checked_batch,
    checked_flat,
    checked_result,
    one_at_a_time,
)
from gripbench.programs.objectives import check_spin_scale
from gripbench.programs.raw_result import FlatAnswer, RawBatch, RawResult
from gripbench.programs.solution import Solution, Status
from gripbench.programs.solution_builder import build_solution, in_caller_units
from gripbench.programs.wrench_units import unit_free, wrench_scale
from gripbench.validation import as_wrench_array, check_resolution
from gripbench.verify import BatchVerification, Tolerances, Verifier

__all__ = ["CompiledProblem", "RawBatch", "RawResult"]

_Problem = TypeVar("_Problem", bound="CompiledProblem")
_FLOAT64 = np.dtype(np.float64)  # a singleton: ``is`` tells it


class CompiledProblem(metaclass=Construction):
    """A grasp compiled into one formulation and backend, ready to solve many wrenches.

    Parameters
    ----------
    grasp : Grasp
    J, K : int, optional
        Linearization resolution: for a linearized backend only (10 and 1 when omitted);
        an exact backend (:attr:`exact`) takes none and records ``J = K = 0``.
    tolerances : Tolerances, optional
        Verification tolerances.

    Attributes
    ----------
    build_time : float
        Seconds the construction took (``time.perf_counter``), set by the class.
    verifier : Verifier
        The verification every returned force passes.
    objective : str
        The objective optimized, one of :attr:`objectives` (set by the class from the
        ``objective=`` of the construction; the first of :attr:`objectives` by default).
    spin_scale : float
        The length dividing the spin moment in ``norm2`` (set by the class; 1 by default).
    """

    formulation: ClassVar[str]
    """The formulation's name in the registry (``polar_lp``, ``socp``, ...)."""
    backend: ClassVar[str]
    """The backend's name in the registry (``highs``, ``fast``, ...)."""
    exact: ClassVar[bool] = False
    """Whether the backend optimizes over the exact cones (its optimum is the true one), so
    that it may serve as a sweep's exact reference and takes no ``J, K``; False for any
    linearization. Asked through :func:`~.registry.is_exact`."""
    objectives: ClassVar[tuple[str, ...]] = ("sum_normal",)
    """The objectives this backend can optimize (:mod:`~.objectives`); the first is the
    default."""
    default_solver: ClassVar[str | None] = None
    """The numerical solver run when ``solver=`` is not given, for a backend that takes
    ``solver=`` (picks a solver by name: ``socp/cvxpy``, ``qp/qpsolvers``); None for a
    backend with its one solver, which takes no ``solver=``. Asked through
    :func:`~.registry.takes_solver`."""
    scaled_extras: dict[str, int] = {  # noqa: RUF012 (an instance may extend it)
        "objective": 1, "backend_objective": 1, "polar_value": 1,
    }
    """Extras that are homogeneous in the wrench, with their degree (scaled back per solve;
    ``backend_objective`` is of degree 2 for ``norm2``)."""
    objective: str
    spin_scale: float
    _calls: threading.RLock
    """Taken by :meth:`solve` and :meth:`solve_many`: one call on a problem at a time."""

    def __init__(
        self, grasp: Grasp, *, J: int | None = None, K: int | None = None,
        tolerances: Tolerances | None = None,
    ) -> None:
        self.grasp = grasp
        cls = type(self)
        if cls.exact:
            if J is not None or K is not None:
                raise InputError(f"{cls.formulation}/{cls.backend} is exact: it takes no "
                                 f"J, K (got J={J!r}, K={K!r})")
            self.J = self.K = 0
        else:
            self.J, self.K = check_resolution(10 if J is None else J, 1 if K is None else K)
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
        self._flat_forces = 4 * grasp.m  # their entries in a FlatAnswer
        self.build_time = 0.0
        self._check_objective()

    @classmethod
    def build(cls: type[_Problem], grasp: Grasp, *, objective: str | None = None,
              spin_scale: float = 1.0, **options: Any) -> _Problem:
        """Construct a problem with the contract's options (what :func:`.compile` calls).

        The same as ``cls(grasp, objective=..., spin_scale=..., **options)``, typed: the
        class's construction takes ``objective`` and ``spin_scale``, whatever the backend's
        ``__init__`` declares.
        """
        return cls(grasp, objective=objective, spin_scale=spin_scale,  # type: ignore[call-arg]
                   **options)  # (taken by Construction.__call__, which mypy does not read)

    def _check_objective(self) -> None:
        """Check :attr:`objective` and :attr:`spin_scale` (set by the class) against the grasp.

        A problem built without the class's construction gets the defaults. ``spin_scale``
        must be at least :data:`~.objectives.SPIN_SCALE_FLOOR` times the grasp's size for
        ``norm2``, whose backend objective is then quadratic in the wrench.
        """
        cls = type(self)
        self.objective = getattr(self, "objective", None) or cls.objectives[0]
        norm2 = self.objective == "norm2"
        size = float(self.verifier.radius.max()) or 1.0  # the grasp's own size (about c)
        self.spin_scale = check_spin_scale(getattr(self, "spin_scale", 1.0),
                                           size if norm2 else None)
        if norm2:  # the backends' own value is quadratic in the wrench
            self.scaled_extras = {**cls.scaled_extras, "backend_objective": 2}

    @classmethod
    def installed_solvers(cls) -> list[str]:
        """Return the numerical solvers this backend can run here (its own name by default)."""
        return [cls.backend]

    @property
    def solver(self) -> str:
        """Name of the underlying numerical solver."""
        return self.backend

    def wrench_scale(self, wrenches: np.ndarray) -> np.ndarray:
        """Return the force unit of each wrench, shape (n,) (:func:`.wrench_units.wrench_scale`)."""
        return wrench_scale(wrenches, self.length_scale)

    def unit_wrenches(self, wrenches: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Wrenches (n, 6) divided by :meth:`wrench_scale`, and the scales (n,).

        The zero wrench keeps the scale 1 (it stays zero). Solve and verify the divided
        wrenches, then multiply forces, coefficients and total normal force of row ``i``
        by ``scales[i]``.
        """
        units = self.wrench_scale(wrenches)
        units[units == 0.0] = 1.0
        return wrenches / units[:, None], units

    def _unit_free(self, w_ext: Any) -> tuple[np.ndarray, float]:
        """One wrench validated and divided by its force unit, and the unit (:func:`.unit_free`)."""
        return unit_free(w_ext, self.length_scale)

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

        An optional hook of the contract, for any backend with a fast path for one wrench
        (``polar_lp/fast`` and ``socp/batch`` have one): it returns a
        :class:`~.raw_result.FlatAnswer` (a fresh flat float64 array of the coefficients and
        the forces, its extras, the solver's own time and iterations) for an answer the
        backend calls optimal (backend status ``"optimal"``), or None for anything else,
        which sends the wrench to :meth:`_solve`. :meth:`solve` asks it first; the forces
        are checked (:func:`.contract.checked_flat`) and verified like every other answer.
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
        <gripbench.verify.Verifier.check_one>`, the backend's :meth:`_solve_flat` where it has
        one), with the criteria of :meth:`solve_many`.
        """
        clock = time.perf_counter
        start = clock()
        w, unit = unit_free(w_ext, self.length_scale)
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
        sol = build_solution(
            self, verdict=verdict, unit=unit, status=status,
            backend_status=raw.backend_status, forces=in_caller_units(forces, unit),
            coefficients=in_caller_units(raw.coefficients, unit),
            iterations=raw.iterations, message=raw.message, extras=raw.extras,
            backend_time=backend_done - start, verification_time=verified - backend_done,
            batch_size=1, reasons=reasons, solver=raw.solver, solver_time=raw.solver_time,
        )
        sol.solve_time = clock() - start
        return sol

    def _solution_flat(
        self, w: np.ndarray, unit: float, flat: FlatAnswer, start: float,
    ) -> Solution:
        """Verify and wrap the answer of :meth:`_solve_flat` for the wrench ``w`` (unit-free)."""
        clock = time.perf_counter
        backend_done = clock()
        if type(flat) is not FlatAnswer:
            checked_flat(self, flat)  # raises the contract's SolverError
        out, n, extras, solver_time, iterations = flat
        if not (type(out) is np.ndarray and type(n) is int and out.dtype is _FLOAT64
                and out.ndim == 1 and out.size == n + self._flat_forces and n >= 0
                and type(extras) is dict and out.flags.writeable):  # checked_flat's test,
            checked_flat(self, flat)  # inline on the hot path; it raises the SolverError
        verdict = self.verifier.check_and_scale(w, out, n, unit)  # scales out when it passes
        verified = clock()
        forces = out[n:].reshape(self._shape)
        coefficients = out[:n] if n else None
        reasons = None
        if not verdict[0]:  # out is still unit-free: the reasons, then the caller's units
            reasons = functools.partial(self._reasons_one, w, forces, coefficients)
            with np.errstate(over="ignore", under="ignore"):
                forces = forces * unit
                coefficients = None if coefficients is None else coefficients * unit
        sol = build_solution(
            self, verdict=verdict, unit=unit, status=Status.OPTIMAL, backend_status="optimal",
            forces=forces, coefficients=coefficients, iterations=iterations, message="",
            extras=extras, backend_time=backend_done - start,
            verification_time=verified - backend_done, batch_size=1, reasons=reasons,
            solver_time=solver_time,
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
        W = W / units[:, None]  # normalized wrenches: see wrench_units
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
        lams = [None] * n if lam_all is None else list(lam_all)
        reasons, checked = self.verifier.reasons, cast(BatchVerification, check)  # if verdicts
        own = self.solver  # asked once per batch
        sols = [build_solution(
            self, verdict=verdict, unit=u, status=status, backend_status=said,
            forces=f if h else None, coefficients=c, iterations=it, message=text, extras=ex,
            backend_time=t, verification_time=verification, batch_size=n,
            reasons=None if verdict is None or verdict[0] else functools.partial(reasons,
                                                                                 checked, i),
            solver=solver or own, solver_time=took,
        ) for i, verdict, u, status, said, h, f, c, it, text, ex, t, solver, took in zip(
            range(n), verdicts, unit, raw.status, raw.backend_status, has, forces_all, lams,
            iterations, messages, extras, times, solvers, solver_times)]
        shared = (clock() - start - float(backend.sum())) / n  # validation, checks, Solutions
        for sol in sols:
            sol.solve_time = sol.backend_time + shared
        return sols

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
