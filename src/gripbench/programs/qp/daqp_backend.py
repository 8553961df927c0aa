"""The norm2 QP over the linearized cones on a kept DAQP model, hot started per wrench.

The same problem as the other QP backends (:mod:`.model`), in DAQP's form

    minimize 1/2 x^T H x   subject to   blower <= [A_eq; A_cone] x <= bupper

with the equilibrium rows equalities (DAQP's sense 5, active and immutable), ``bupper =
[b(w_ext); 0]`` and ``blower = [b(w_ext); -inf]``. DAQP is a dual active-set method for
dense problems: one ``daqp.Model`` per grasp is set up once (the Hessian's factor, the
constraint rows in its metric), and per wrench only the equality's bounds change
(``Model.update(bupper=..., blower=...)``). DAQP then starts from the working set of the
last solve and its factorization, as online active-set methods do along MPC trajectories,
so along a trajectory a wrench typically costs one or two iterations (``iterations``) where
a cold start (``warm_start=False``) costs about twenty on the flask at J = 16, K = 4 (the
table of ``benchmarks/test_bench_qp_daqp.py``); ``qp/qpsolvers`` with ``solver="daqp"``
sets DAQP up afresh on every call.

An active-set method ends on the active set: its answer is the exact optimum of the QP on
that set (no polish, no repair), verified like every other answer. A warm-started solve
that does not end optimal is solved once more from the empty working set
(``extras["cold_retry"]``) before its status counts; DAQP's "infeasible" is
``unbalanceable`` only when HiGHS confirms it (:meth:`.model.NormQPBackend._decided`).
DAQP's own time for each wrench (its update and solve) is ``solver_time``.

Each wrench is divided by its largest force or torque about the contacts' centroid (over
the largest lever arm) before the solve, as in ``qp/qpsolvers``: DAQP's tolerances are
absolute, and the QP is homogeneous, so the scaling is exact. The torques about the
centroid are computed with error-free products and sums, one wrench at a time in the
verification's compiled kernel, a batch at once with
:func:`gripbench.programs.socp.cone_blocks.map_wrenches`.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from gripbench.errors import InputError
from gripbench.model.grasp import Grasp
from gripbench.programs.base import RawBatch, RawResult
from gripbench.programs.contract import checked_result
from gripbench.programs.qp.model import NormQPBackend, unreachable_result
from gripbench.programs.socp.cone_blocks import map_wrenches, torque_arm
from gripbench.programs.solution import Status
from gripbench.validation import as_flag, as_option_dict
from gripbench.verify import Tolerances

__all__ = ["EXITFLAGS", "LOOSEST", "KeptDAQP", "default_settings"]

EXITFLAGS = {
    1: "optimal",
    2: "soft optimal",
    4: "optimal inexact",
    -1: "infeasible",
    -2: "cycling",
    -3: "unbounded",
    -4: "iteration limit",
    -5: "nonconvex",
    -6: "overdetermined initial working set",
    -7: "time limit",
    -8: "unsupported",
}
"""DAQP's exit flags by name (its ``constants.h``)."""

_STATUS = {1: Status.OPTIMAL, 4: Status.INACCURATE, -1: Status.UNBALANCEABLE}
"""gripbench's status of each exit flag; any other is a solver failure."""

_INF = 1e30
"""DAQP's infinity (``DAQP_INF``): the facet rows' lower bound."""

_EQUALITY = 5
"""DAQP's sense of an equality row: active (1) and immutable (4)."""


def default_settings() -> dict[str, float]:
    """DAQP settings gripbench uses unless overridden: tolerances of 1e-10 and 1e-16.

    A primal tolerance of 1e-10: DAQP's own is 1e-6, and a facet violated by less may stay
    out of the working set; on the normalized wrench that is the size of the
    verification's own cone tolerance. A singularity tolerance of 1e-16 (DAQP's own is
    3.7e-11, absolute): DAQP works with the constraint rows in the Hessian's metric, whose
    size follows the spin moment's weight ``mu_s / spin_scale``; with that weight near
    1e-6 (the paper's flask at ``spin_scale=1e5``, a grasp of 1e-4 with its ``mu_s``) DAQP
    took regular working sets for singular and called most balanceable wrenches infeasible
    or cycled.
    """
    return {"primal_tol": 1e-10, "sing_tol": 1e-16}


LOOSEST = {"primal_tol": 1e-3, "dual_tol": 1e-3}
"""The loosest DAQP tolerances accepted: beyond them DAQP stops on a working set whose
multipliers are not those of an optimum (a dual tolerance of 1e300 accepted forces 27 %
off the optimum on the flask, verified feasible)."""


def _center(shift: np.ndarray) -> tuple[float, float, float] | None:
    """Return the point a :func:`~gripbench.model.grasp.centroid_shift` moves torques to, or None.

    As :func:`gripbench.programs.socp.cone_blocks.map_wrenches` reads it (None when ``shift`` is not
    such a map).
    """
    eye = np.eye(3)
    if not (np.array_equal(shift[:3, :3], eye) and np.array_equal(shift[3:, 3:], eye)
            and not shift[:3, 3:].any()):
        return None
    skew = -shift[3:, :3]
    if not np.array_equal(skew, -skew.T):
        return None
    return float(skew[2, 1]), float(skew[0, 2]), float(skew[1, 0])


class KeptDAQP(NormQPBackend):
    """The norm2 QP on one ``daqp.Model`` per grasp: bounds updated, working set kept.

    Parameters
    ----------
    grasp : Grasp
    J, K : int
        Linearization resolution.
    settings : dict, optional
        DAQP settings (``primal_tol``, ``iter_limit``, ...: the keys of
        ``daqp.Model().settings``), merged over :func:`default_settings`.
    tolerances : Tolerances, optional
    objective : {"norm2"}
        The only objective of the QP (:mod:`gripbench.programs.objectives`).
    spin_scale : float
        Length dividing the spin moment.
    warm_start : bool
        Start each solve from the last solve's working set (the default); False: from the
        empty one (each wrench cold, the setup still kept).
    fallback : bool
        Solve a wrench DAQP does not finish (neither optimal nor confirmed unbalanceable)
        with ``qp/qpsolvers`` on Clarabel (the default); False: report DAQP's failure.

    Raises
    ------
    InputError
        For a setting DAQP does not have or rejects, a tolerance looser than
        :data:`LOOSEST`, or a ``warm_start`` or ``fallback`` that is not a bool.
    """

    backend = "daqp"

    def __init__(
        self,
        grasp: Grasp,
        *,
        J: int = 10,
        K: int = 1,
        settings: dict | None = None,
        tolerances: Tolerances | None = None,
        warm_start: bool = True,
        fallback: bool = True,
    ) -> None:
        import daqp

        super().__init__(grasp, J=J, K=K, tolerances=tolerances)
        self.warm_start = as_flag(warm_start, "warm_start")
        self.fallback = as_flag(fallback, "fallback")
        self._fallback_qp: Any = None  # qp/qpsolvers on Clarabel, built at the first use
        self._build_qp()
        qp = self.qp
        r, c = qp.n_equilibrium, qp.n_cone
        self._arm = torque_arm(grasp, qp.shift)  # the QP's torques are about the centroid
        self._center = _center(qp.shift)
        self._bupper = np.zeros(r + c)
        self._blower = np.r_[np.zeros(r), np.full(c, -_INF)]
        self._sense = np.r_[np.full(r, _EQUALITY), np.zeros(c)].astype(np.intc)
        A = np.ascontiguousarray(np.vstack([qp.A_eq.toarray(), qp.A_cone.toarray()]))
        self._model = daqp.Model()
        flag, _ = self._model.setup(np.ascontiguousarray(qp.P.toarray()), np.zeros(qp.n), A,
                                    self._bupper, self._blower, self._sense.copy())
        if flag < 0:
            raise InputError(f"DAQP could not set up the QP: exit flag {flag} "
                             f"({EXITFLAGS.get(flag, 'unknown')})")
        given = as_option_dict(settings, "settings")
        known = set(self._model.settings)
        unknown = sorted(set(given) - known)
        if unknown:
            raise InputError(f"DAQP has no setting(s) {', '.join(map(repr, unknown))}; "
                             f"known: {', '.join(sorted(known))}")
        for key in LOOSEST:
            value = given.get(key)
            if value is not None and not (isinstance(value, int | float) and
                                          not isinstance(value, bool) and
                                          0 < value <= LOOSEST[key]):
                raise InputError(
                    f"DAQP setting {key!r} must be a number in (0, {LOOSEST[key]:g}], got "
                    f"{value!r}: a looser one ends on working sets that are not optimal "
                    "(feasible forces reported as the optimum)")
        limit = given.get("iter_limit")
        if limit is not None and (isinstance(limit, bool) or not isinstance(
                limit, int | np.integer) or limit < 1):
            raise InputError(f"DAQP setting 'iter_limit' must be a positive integer, got "
                             f"{limit!r}")
        self.settings = {**default_settings(), **given}
        try:
            self._model.settings = self.settings
        except (TypeError, ValueError, OverflowError) as exc:
            raise InputError(f"DAQP rejected the settings {given!r}: {exc}") from exc
        self._cold_next = True  # the first wrench starts from the empty working set

    @classmethod
    def installed_solvers(cls) -> list[str]:
        """Return the one solver, DAQP itself."""
        return ["daqp"]

    @property
    def solver(self) -> str:
        """The solver that runs: always ``"daqp"``."""
        return "daqp"

    def _centered_one(self, w_ext: np.ndarray) -> np.ndarray:
        """Return ``w_ext`` (6,) with its torques about the centroid (error-free, compiled)."""
        if self._center is None:
            return map_wrenches(self.qp.shift, w_ext[None])[0]
        from gripbench.verify.kernel import torque_component

        cx, cy, cz = self._center
        w = [float(v) for v in w_ext]
        return np.array([w[0], w[1], w[2],
                         torque_component(w[3], cy, w[2], cz, w[1]),
                         torque_component(w[4], cz, w[0], cx, w[2]),
                         torque_component(w[5], cx, w[1], cy, w[0])])

    def _solve(self, w_ext: np.ndarray) -> RawResult:
        if self.qp.unreachable(w_ext):
            return unreachable_result()
        return self._solve_centered(w_ext, self._centered_one(w_ext))

    def _solve_batch(self, wrenches: np.ndarray) -> RawBatch:
        """Solve the rows in order (each hot started from the last), centered at once."""
        centered = map_wrenches(self.qp.shift, wrenches)
        results, times = [], np.empty(len(wrenches))
        clock = time.perf_counter
        for i, w in enumerate(wrenches):
            start = clock()
            raw = unreachable_result() if self.qp.unreachable(w) else \
                self._solve_centered(w, centered[i])
            results.append(checked_result(self, raw))
            times[i] = clock() - start
        return RawBatch.from_results(results, self.grasp.m, backend_time=times)

    def _run(self, b: np.ndarray, cold: bool) -> tuple[Any, float, int, dict, float]:
        """Set the equality's bounds to ``b`` and solve; ``cold``: from the empty working set.

        Returns DAQP's ``x, fval, exitflag, info`` and the wall time of the update and solve.
        """
        r = self.qp.n_equilibrium
        self._bupper[:r] = b
        self._blower[:r] = b
        start = time.perf_counter()
        if cold:  # the sense given explicitly resets the working set
            self._model.update(bupper=self._bupper, blower=self._blower,
                               sense=self._sense.copy())
        else:
            self._model.update(bupper=self._bupper, blower=self._blower)
        x, fval, flag, info = self._model.solve()
        return x, fval, int(flag), info, time.perf_counter() - start

    def _solve_centered(self, w_ext: np.ndarray, v: np.ndarray) -> RawResult:
        """Solve for ``w_ext`` (6,), given as ``v``: its torques about the centroid."""
        qp = self.qp
        force = float(np.abs(v[:3]).max())
        torque = float(np.abs(v[3:]).max()) / self._arm if self._arm > 0 else 0.0
        scale = max(force, torque)
        if not (np.isfinite(scale) and scale > 0):
            scale = 1.0
        b = (-v[qp.rows] / scale) * qp.row_scale
        try:
            cold = self._cold_next or not self.warm_start
            x, fval, flag, info, elapsed = self._run(b, cold)
            iterations = int(info["iterations"])
            daqp_time = float(info["solve_time"]) + float(info["setup_time"])
            retried = False
            if flag != 1 and not cold:  # a working set carried over may mislead it
                x, fval, flag, info, more = self._run(b, cold=True)
                elapsed += more
                iterations += int(info["iterations"])
                daqp_time += float(info["solve_time"]) + float(info["setup_time"])
                retried = True
        except Exception as exc:  # never let a backend exception escape solve()
            self._cold_next = True
            return RawResult(Status.SOLVER_FAILED, "exception",
                             message=f"DAQP raised {type(exc).__name__}: {exc}")
        text = EXITFLAGS.get(flag, f"exit flag {flag}")
        status = _STATUS.get(flag, Status.SOLVER_FAILED)
        extras: dict[str, Any] = {"backend_solve_time": elapsed, "daqp_time": daqp_time,
                                  "cold_retry": retried, "exitflag": flag, "fallback": False}
        self._cold_next = status is not Status.OPTIMAL
        if status is not Status.OPTIMAL:
            status, message = self._decided(w_ext, status, text,
                                            f"DAQP stopped with exit flag {text!r}")
            if status in (Status.SOLVER_FAILED, Status.INACCURATE) and self.fallback:
                return self._fell_back(w_ext, text, extras, iterations, daqp_time)
            return RawResult(status, text, iterations=iterations, extras=extras,
                             message=message, solver_time=daqp_time)
        extras["backend_objective"] = float(fval) * scale**2
        return RawResult(status, text, forces=qp.forces(x) * scale, iterations=iterations,
                         extras=extras, solver_time=daqp_time)

    def _fell_back(self, w_ext: np.ndarray, text: str, extras: dict[str, Any],
                   iterations: int, daqp_time: float) -> RawResult:
        """Solve a wrench DAQP did not finish with ``qp/qpsolvers`` on Clarabel.

        The same QP (Clarabel, an interior-point method, does not depend on the working set
        or on DAQP's absolute singularity tolerance: a spin weight ``mu_s / spin_scale``
        far from 1 can stall DAQP); ``extras["fallback"]`` says so, ``solver`` names it and
        ``solver_time`` adds both solvers' times.
        """
        if self._fallback_qp is None:
            from gripbench.programs.qp.qpsolvers_backend import MinNormQP

            self._fallback_qp = MinNormQP.build(self.grasp, J=self.J, K=self.K,
                                                solver="clarabel", tolerances=self.tolerances,
                                                spin_scale=self.spin_scale)
        raw = self._fallback_qp._solve(w_ext)
        more = raw.solver_time
        return RawResult(
            raw.status, raw.backend_status, forces=raw.forces, iterations=iterations,
            message=f"DAQP stopped with exit flag {text!r}; solved by the fallback "
                    f"(qpsolvers, Clarabel): {raw.message}".rstrip(": "),
            extras={**raw.extras, **extras, "fallback": True,
                    "fallback_iterations": raw.iterations},
            solver="daqp+clarabel",
            solver_time=daqp_time + (0.0 if more is None else more))
