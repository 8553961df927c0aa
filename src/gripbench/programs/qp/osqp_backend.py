"""The norm2 QP over the linearized cones on a kept OSQP model (OSQP's own API).

The same problem as the ``qpsolvers`` backend (:mod:`.model`), in OSQP's form

    minimize 1/2 g^T P g   subject to   l <= [A_eq; A_cone] g <= u

with ``l = [b(w_ext); -inf]`` and ``u = [b(w_ext); 0]`` (the form qpsolvers hands OSQP too).
The solver is set up once per grasp (``OSQP.setup``: scaling, the KKT factorization); per
wrench only the equality's bounds change (``OSQP.update(l=..., u=...)``) and the solve is
warm started. qpsolvers instead sets OSQP up again on every call; this backend measures what
that costs.

The warm start. On a fixed active set the QP's primal solution ``x`` and (when the active
rows are independent) its multipliers ``y`` are affine in the equality's right-hand side,
here linear (the facet rows are homogeneous, ``A_cone x <= 0``), so along a straight line of
wrenches the pair extrapolated from the last two answers is the new optimum until the active
set changes. When the new wrench continues the last step (:func:`extrapolated_start`: ahead
of the last answer on the line through the last two, and near that line) the solve starts
from that extrapolation (``extras["extrapolated"]``); otherwise from OSQP's own last
iterate. It does not extrapolate after a wrench that OSQP's own warm start solved at its
first termination check (``check_termination`` iterations, polished: no repair, no
re-solve): that start is as good as a start gets, and an extrapolation would only add its
cost. A repaired answer is remembered with the repair's multipliers. On the flask's
trajectories this cuts the mean OSQP iterations per wrench (the report's kept-OSQP table
has both, ``osqp`` and ``osqp_previous``); it is not a gain on every sequence (OSQP's
adaptive rho follows another path from other starts, and can settle worse).
``extrapolate=False`` keeps OSQP's own warm start only. Polishing is on, so the
returned forces are the active set's exact solution whenever polishing succeeds
(``extras["polished"]``, OSQP's own verdict: a polished answer that fails the verification
is repaired too, and then both are True).

At a loose tolerance (:func:`accuracy_settings`, OSQP's own 1e-3) an answer that is not
polished or fails gripbench's verification is first solved exactly on OSQP's active-set
guess (:class:`~.repair.ActiveSetRepair`, ``extras["repaired"]``: OSQP's polish fails at
degenerate vertices of the cones' sections). When that fails too it is solved again at
tighter tolerances (:func:`~.model.eps_ladder`): the model runs ADMM on from where it
stopped and polishes again (``extras["resolves"]`` counts the rungs, ``iterations`` sums
them). So every answer is verified; at 1e-10 (the default) there is no further rung.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import osqp
import scipy.sparse as sp

from gripbench.errors import InputError
from gripbench.model.grasp import Grasp
from gripbench.programs.base import RawResult
from gripbench.programs.qp.model import (
    TIGHT_EPS,
    UNFINISHED,
    NormQPBackend,
    osqp_ladder,
    unreachable_result,
)
from gripbench.programs.solution import Status
from gripbench.validation import as_flag, as_option_dict
from gripbench.verify import Tolerances

__all__ = ["KeptOSQP", "accuracy_settings", "cold_settings", "default_settings",
           "extrapolated_start", "tight_settings"]

_STATUS = {
    "solved": Status.OPTIMAL,
    "solved inaccurate": Status.INACCURATE,
    "primal infeasible": Status.UNBALANCEABLE,
    "primal infeasible inaccurate": Status.INACCURATE,
}
_MAJOR = int(str(getattr(osqp, "__version__", "1")).split(".")[0])
_WARM_KEY = "warm_starting" if _MAJOR >= 1 else "warm_start"

REACH = 2.0
"""Largest multiple of the last step :func:`extrapolated_start` extrapolates along."""

SPREAD = 0.5
"""Largest distance of the new wrench from the last step's line, as a share of its step."""

Answer = tuple[np.ndarray, np.ndarray, np.ndarray]
"""A solved answer the warm start remembers: the (normalized) wrench, ``x`` and ``y`` (it
only seeds a warm start: it need not have passed the verification)."""


def extrapolated_start(
    before: Answer, last: Answer, w_ext: np.ndarray, equalities: int
) -> tuple[np.ndarray, np.ndarray] | None:
    """Return the warm start ``(x, y)`` extrapolated along the last step, or None.

    With the last two answers ``(w0, x0, y0)`` and ``(w1, x1, y1)``, the new wrench ``w``
    is ``w1 + a (w1 - w0)`` plus an offset ``r`` orthogonal to the step. If ``0 < a <=``
    :data:`REACH` and ``|r| <=`` :data:`SPREAD` ``|w - w1|`` (the new wrench continues the
    last step), the start is ``x1 + a (x1 - x0)`` and ``y1 + a (y1 - y0)`` with the facet
    rows' multipliers kept ``>= 0`` (an active upper bound's sign in OSQP). That is the
    exact optimum when ``r = 0`` and the active set stays (its multipliers stay positive,
    the others zero); else None (a jump, a turn back, a repeat).

    Parameters
    ----------
    before, last : tuple of ndarray
        The answers before the last and the last (:data:`Answer`).
    w_ext : ndarray, shape (6,)
        The new wrench, in the same (normalized) units.
    equalities : int
        The first ``equalities`` entries of ``y`` belong to equality rows (any sign); the
        others to the facet rows ``A_cone x <= 0``.
    """
    (w0, x0, y0), (w1, x1, y1) = before, last
    step = w1 - w0
    ahead = w_ext - w1
    length, along, reach = step.dot(step), ahead.dot(step), ahead.dot(ahead)
    if not 0.0 < along <= REACH * length:  # also a repeat (length 0)
        return None
    a = along / length
    if reach - a * along > SPREAD**2 * reach:  # |off|^2 = |ahead|^2 - a (ahead . step)
        return None
    y = (1.0 + a) * y1 - a * y0
    np.maximum(y[equalities:], 0.0, out=y[equalities:])
    return (1.0 + a) * x1 - a * x0, y


def tight_settings() -> dict[str, Any]:
    """OSQP tolerances tight enough for gripbench's verification, polishing on.

    Even in H-form (identity Hessian) OSQP needs hundreds of iterations on the flask and
    its polishing fails on some wrenches at OSQP's own 1e-3 (and, more rarely, at 1e-5);
    the unpolished forces then miss the exact cones by more than the verification
    tolerance, so both QP backends use these settings unless told otherwise (see
    :func:`accuracy_settings` for the loose tolerance with re-solves).
    """
    polish_key = "polishing" if _MAJOR >= 1 else "polish"
    return {"eps_abs": TIGHT_EPS, "eps_rel": TIGHT_EPS, polish_key: True, "max_iter": 200_000}


def accuracy_settings() -> dict[str, Any]:
    """OSQP's own default accuracy (``eps_abs = eps_rel = 1e-3``), polishing on.

    Pass them as ``settings`` (``qp/osqp``) or ``solver_options`` (``qp/qpsolvers`` with
    OSQP): most polished answers are the active set's exact solution; an answer that is not
    polished or fails gripbench's verification is repaired on OSQP's active-set guess
    (:class:`~.repair.ActiveSetRepair`) or else solved again at
    tighter tolerances (:func:`~.model.eps_ladder`;
    ``extras["resolves"]`` counts them), so every answer returned is still verified.
    """
    return {**tight_settings(), "eps_abs": 1e-3, "eps_rel": 1e-3}


def default_settings() -> dict[str, Any]:
    """Return the kept model's settings unless overridden: :func:`tight_settings`, quiet, warm."""
    return {**tight_settings(), "verbose": False, _WARM_KEY: True}


def cold_settings() -> dict[str, Any]:
    """Return the settings override that turns the warm start off (each solve starts cold)."""
    return {_WARM_KEY: False}


class KeptOSQP(NormQPBackend):
    """The norm2 QP on one ``osqp.OSQP`` object per grasp, updated and warm started per wrench.

    Parameters
    ----------
    grasp : Grasp
    J, K : int
        Linearization resolution.
    settings : dict, optional
        OSQP settings, merged over :func:`default_settings`.
    tolerances : Tolerances, optional
    objective : {"norm2"}
        The only objective of the QP (:mod:`gripbench.programs.objectives`).
    spin_scale : float
        Length dividing the spin moment.
    extrapolate : bool
        Start from the answer extrapolated along the last step when the new wrench
        continues it (:func:`extrapolated_start`); only with OSQP's warm start on.
    repair : bool
        At a loose tolerance, an answer that is not polished or not verified is first
        solved exactly on OSQP's active-set guess
        (:class:`~.repair.ActiveSetRepair`, ``extras["repaired"]``),
        and solved again tighter only when that fails; False: solved again at once.
    """

    backend = "osqp"

    def __init__(
        self,
        grasp: Grasp,
        *,
        J: int = 10,
        K: int = 1,
        settings: dict | None = None,
        tolerances: Tolerances | None = None,
        extrapolate: bool = True,
        repair: bool = True,
    ) -> None:
        super().__init__(grasp, J=J, K=K, tolerances=tolerances)
        as_flag(extrapolate, "extrapolate")
        self._build_qp(repair)
        A = sp.vstack([self.qp.A_eq, self.qp.A_cone], format="csc")
        rows = self.qp.n_equilibrium
        self._l = np.r_[np.zeros(rows), np.full(self.qp.n_cone, -np.inf)]
        self._u = np.zeros(A.shape[0])
        self.settings = {**default_settings(), **as_option_dict(settings, "settings")}
        self._solve_kwargs = {"raise_error": False} if _MAJOR >= 1 else {}
        self._ladder = osqp_ladder(self.settings)
        self.extrapolate = bool(extrapolate) and bool(self.settings[_WARM_KEY])
        self._answers: list[Answer] = []  # the last two solved, for extrapolated_start
        self._solver_seconds = 0.0  # OSQP's own times in the current wrench's solves
        self._own_start_sufficed = False  # the last wrench: OSQP's own start, first check
        self._osqp = osqp.OSQP()
        try:
            self._osqp.setup(
                P=sp.triu(self.qp.P, format="csc"), q=np.zeros(self.qp.n), A=A, l=self._l,
                u=self._u,
                **self.settings,
            )
        except (ValueError, TypeError, osqp.OSQPException) as exc:  # OSQP's own checks
            raise InputError(f"OSQP rejected the settings {settings!r}: {exc!r}") from exc
        self._check_every = int(getattr(self._osqp.settings, "check_termination", 0) or 0)

    @classmethod
    def installed_solvers(cls) -> list[str]:
        """Return the one solver, OSQP itself."""
        return ["osqp"]

    @property
    def solver(self) -> str:
        """The solver that runs: always ``"osqp"``."""
        return "osqp"

    def _run(self) -> Any:
        """Solve from the current iterate; pass a Ctrl-C that OSQP's own handler caught on."""
        result = self._osqp.solve(**self._solve_kwargs)
        self._solver_seconds += _osqp_seconds(result.info)
        if str(result.info.status) == "interrupted":
            raise KeyboardInterrupt("OSQP was interrupted")
        return result

    def _accepted(self, result: Any, w_ext: np.ndarray, first: bool) -> bool:
        """Tell whether a rung's answer stands (else: the next, tighter rung).

        It must be solved and pass the verification; on the first rung it must also be
        polished (an unpolished ADMM answer's objective may be off by about ``eps``).
        """
        if first and int(getattr(result.info, "status_polish", 0)) != 1:
            return False
        return (str(result.info.status) == "solved" and result.x is not None
                and self._passes(w_ext, self.qp.forces(result.x)))

    def _resolve(self, w_ext: np.ndarray) -> tuple[Any, list[int]]:
        """Run ADMM on at each tighter rung from where it stopped, polish again.

        Returns the last rung's result (the first accepted one, or the tightest) and the
        iterations of each rung; the loose tolerance is set back for the next wrench.
        """
        iterations: list[int] = []
        try:
            for eps in self._ladder:
                self._osqp.update_settings(eps_abs=eps, eps_rel=eps)
                result = self._run()
                iterations.append(int(result.info.iter))
                if self._accepted(result, w_ext, first=False):
                    break
        finally:
            self._osqp.update_settings(eps_abs=self.settings["eps_abs"],
                                       eps_rel=self.settings["eps_rel"])
        return result, iterations

    def _solve(self, w_ext: np.ndarray) -> RawResult:
        if self.qp.unreachable(w_ext):
            return unreachable_result()
        b = self.qp.equilibrium_rhs(w_ext)
        r = self.qp.n_equilibrium
        self._l[:r] = b
        self._u[:r] = b
        resolves = iters = 0
        guess = repaired = None
        self._solver_seconds = 0.0
        if self.extrapolate and len(self._answers) == 2 and not self._own_start_sufficed:
            guess = extrapolated_start(self._answers[0], self._answers[1], w_ext, r)
        try:
            start = time.perf_counter()
            self._osqp.update(l=self._l, u=self._u)
            if guess is not None:
                self._osqp.warm_start(x=guess[0], y=guess[1])
            result = self._run()
            iters = int(result.info.iter)
            solved = str(result.info.status) == "solved"
            stopped = str(result.info.status) in UNFINISHED  # the iterate may name the active set
            if self._ladder and result.x is not None and \
                    (stopped or (solved and not self._accepted(result, w_ext, first=True))):
                repaired = self._repaired(w_ext, result.x, result.y[r:])
                if repaired is None and solved:
                    result, more = self._resolve(w_ext)
                    resolves, iters = len(more), iters + sum(more)
            elapsed = time.perf_counter() - start
        except Exception as exc:  # never let a backend exception escape solve()
            return RawResult(Status.SOLVER_FAILED, "exception", message=f"OSQP: {exc}",
                             solver_time=self._solver_seconds)
        info = result.info
        text = str(info.status)
        status = Status.OPTIMAL if repaired is not None else \
            _STATUS.get(text, Status.SOLVER_FAILED)
        extras = {
            "backend_solve_time": elapsed,
            "osqp_run_time": float(info.run_time),
            "polished": int(getattr(info, "status_polish", 0)) == 1,
            "resolves": resolves,
            "repaired": repaired is not None,
            "extrapolated": guess is not None,
        }
        if status is not Status.OPTIMAL or result.x is None:
            self._answers.clear()  # the next wrench starts from OSQP's own iterate
            status, message = self._decided(w_ext, status, text,
                                            f"OSQP stopped with status {text!r}")
            return RawResult(status, text, iterations=iters, extras=extras, message=message,
                             solver_time=self._solver_seconds)
        if repaired is None:
            g, y = np.array(result.x, dtype=float), np.array(result.y, dtype=float)
        else:
            g, y = repaired
        if self.extrapolate:
            self._own_start_sufficed = guess is None and resolves == 0 and repaired is None \
                and iters <= self._check_every
            self._answers = [*self._answers[-1:], (w_ext.copy(), g, y)]
        extras["backend_objective"] = float(info.obj_val) if repaired is None \
            else 0.5 * float(g @ (self.qp.P @ g))
        return RawResult(status, text, forces=self.qp.forces(g), iterations=iters,
                         extras=extras, solver_time=self._solver_seconds)


def _osqp_seconds(info: Any) -> float:
    """OSQP's own time of one solve of the kept model: its update, solve and polish times.

    Not ``info.run_time``: after ``setup`` the first solve's run time also holds the
    setup done at compile time.
    """
    return sum(float(getattr(info, name, 0.0) or 0.0)
               for name in ("update_time", "solve_time", "polish_time"))
