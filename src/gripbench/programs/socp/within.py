"""The exact SOCP with its equilibrium relaxed to the verification's tolerance.

A wrench at (or just past) the edge of what a grasp can balance puts the exact SOCP on a
knife's edge: exactly balanced, its optimum may need forces that grow without bound (a
wrench ``1e-9`` out of the plane a planar grasp balances: an "exact" optimum of ``2.4e9``
where an inscribed LP, balancing to its own tolerance, gives 1.5), and interior-point
solvers report such runs ``Solved`` with forces of ``1e17`` or call the wrench
infeasible, depending on round-off. gripbench's verification accepts forces that balance
the wrench to within ``Tolerances.residual`` of its own scale, so the question the exact
formulations answer there is the same as the LPs': the least objective over forces in the
exact cones that balance the wrench to within that tolerance. :class:`WithinTolerance`
solves it with Clarabel::

    minimize   the objective
    subject to ||G_F f + F_ext|| <= s S,   ||G_T f + T_ext|| / L <= s S,
               every contact force in its exact cone

with torques about the contacts' centroid, ``L`` and ``S`` the verification's length and
wrench scale (:class:`~gripbench.verify.Verifier`) and ``s`` :data:`TOLERANCE_SHARE` of the
residual tolerance. Its optimum is never above the exact one nor above an inscribed LP's
whose forces balance to within ``s``; infeasible, it is a certificate (Clarabel's) that no
forces in the exact cones balance the wrench even to within that tolerance:
``unbalanceable``. The exact backends ask it when their own solve fails to give
verified forces, and when verified forces are so large against the wrench
(:data:`EDGE_SHARE`) that the wrench may lie at the edge, where the exact optimum can be
far above the relaxed one (see :meth:`.clarabel_backend.ClarabelSOCP._solve`).
"""

from __future__ import annotations

import math
import time

import numpy as np
import scipy.sparse as sp

from gripbench.programs.raw_result import RawResult
from gripbench.programs.socp.cone_blocks import SOCPModel
from gripbench.programs.socp.objective import ExactObjective
from gripbench.programs.solution import Status
from gripbench.verify import ROUND_OFF_ULPS, Verifier

__all__ = ["EDGE_RTOL", "EDGE_SHARE", "TOLERANCE_SHARE", "WithinTolerance", "near_edge",
           "near_edges"]

TOLERANCE_SHARE = 0.5
"""The relaxed equilibrium allows this share of ``Tolerances.residual`` (the rest is left to
the solver's own accuracy, so its forces pass the verification)."""

EDGE_SHARE = 1e-3
"""Verified exact forces whose round-off allowance exceeds this share of
``Tolerances.residual`` are near the edge of what the grasp balances: the exact backends
compare them with this relaxed problem's (``ClarabelSOCP.settle_edge``). At the default
tolerance, forces above about ``5.6e5`` times the wrench's scale."""

EDGE_RTOL = 1e-6
"""The relaxed problem's forces replace verified exact ones near the edge when their
objective is lower by more than this share (the solvers' own accuracy is below it)."""

_ROUND_OFF = ROUND_OFF_ULPS * float(np.finfo(float).eps)


def near_edge(verifier: Verifier, w_ext: np.ndarray, forces: np.ndarray,
              size: float | None = None) -> bool:
    """Tell whether verified ``forces`` are so large that the wrench may be at the edge.

    True when the forces' round-off allowance (``ROUND_OFF_ULPS eps`` times their size
    against the wrench's own scale, as :class:`~gripbench.verify.Verifier` computes it)
    exceeds :data:`EDGE_SHARE` of the residual tolerance. ``size`` is ``sum |forces|``
    when the caller has it already.
    """
    fx, fy, fz, tx, ty, tz = (verifier.shift @ np.asarray(w_ext, dtype=float)).tolist()
    scale = max(math.hypot(fx, fy, fz), math.hypot(tx, ty, tz) / verifier.length)
    if size is None:
        size = float(np.abs(forces).sum())
    return _ROUND_OFF * size > EDGE_SHARE * verifier.tol.residual * scale


def near_edges(verifier: Verifier, wrenches: np.ndarray, forces: np.ndarray) -> np.ndarray:
    """:func:`near_edge` for wrenches (n, 6) and their forces (n, m, 4) at once; (n,) bool.

    Rows whose forces are not finite are not near the edge (they are not verified).
    """
    about_c = np.asarray(wrenches, dtype=float) @ verifier.shift.T
    scale = np.maximum(np.linalg.norm(about_c[:, :3], axis=1),
                       np.linalg.norm(about_c[:, 3:], axis=1) / verifier.length)
    with np.errstate(invalid="ignore"):
        size = np.abs(np.asarray(forces, dtype=float)).reshape(len(about_c), -1).sum(axis=1)
        return _ROUND_OFF * size > EDGE_SHARE * verifier.tol.residual * scale


WITHIN = "balanced to within the equilibrium tolerance (the exact SOCP relaxed by it)"
"""Said of an answer of :class:`WithinTolerance`."""


class WithinTolerance:
    """The exact SOCP of a grasp with its equilibrium relaxed to the verification's tolerance.

    Parameters
    ----------
    model : SOCPModel
        The grasp's exact cones.
    goal : ExactObjective
        The objective (as the exact backend's).
    verifier : Verifier
        The backend's verification: its centroid, length and residual tolerance.
    settings : object
        Clarabel settings (``clarabel.DefaultSettings``, presolve off).
    """

    def __init__(self, model: SOCPModel, goal: ExactObjective, verifier: Verifier,
                 settings: object) -> None:
        import clarabel

        from gripbench.programs.socp.clarabel_data import clarabel_cones

        self.model = model
        self.length = verifier.length
        self.share = TOLERANCE_SHARE * verifier.tol.residual
        self.shift = verifier.shift
        about_c = self.shift @ model.equilibrium  # torques about the centroid
        rows = np.zeros((8, model.n_vars))
        rows[1:4] = -about_c[:3]
        rows[5:8] = -about_c[3:] / self.length
        D, kinds = model.stacked_cones()
        if goal.extra_rows.shape[0]:
            kinds = [*kinds, ("nonneg", goal.extra_rows.shape[0])]
        A = sp.vstack([goal.widen(sp.csr_matrix(rows)), -goal.widen(D), -goal.extra_rows],
                      format="csc")
        self._b = np.zeros(A.shape[0])
        self.solver_time = 0.0
        """Seconds of Clarabel's update and solve calls in the last :meth:`solve`."""
        self._solver = clarabel.DefaultSolver(
            sp.triu(goal.P, format="csc"), goal.q.copy(), A, self._b.copy(),
            clarabel_cones([("soc", 4), ("soc", 4), *kinds]), settings,
        )

    def solve(self, w_ext: np.ndarray) -> RawResult | None:
        """Solve for one (unit-free) wrench: forces, ``unbalanceable``, or None (undecided).

        Returns a :class:`RawResult` with status ``OPTIMAL`` and the forces, or
        ``UNBALANCEABLE`` when Clarabel certifies the relaxed problem infeasible; None
        when Clarabel decides neither (or raises).
        """
        about_c = self.shift @ np.asarray(w_ext, dtype=float)
        force, torque = about_c[:3], about_c[3:] / self.length
        bound = self.share * max(float(np.linalg.norm(force)), float(np.linalg.norm(torque)))
        self._b[0], self._b[1:4], self._b[4], self._b[5:8] = bound, force, bound, torque
        self.solver_time = 0.0
        try:
            start = time.perf_counter()
            self._solver.update(b=self._b)
            result = self._solver.solve()
            self.solver_time = time.perf_counter() - start
        except Exception:  # never let a solver exception escape: undecided
            return None
        text = str(result.status)
        iterations = int(result.iterations)
        if text == "PrimalInfeasible":
            return RawResult(
                Status.UNBALANCEABLE, text, iterations=iterations,
                solver_time=self.solver_time,
                message=("Clarabel certifies that no forces in the exact cones balance the "
                         f"wrench, even to within {self.share:.2g} of its scale"),
            )
        if text != "Solved":
            return None
        x = np.asarray(result.x)[: self.model.n_vars]
        return RawResult(Status.OPTIMAL, text, forces=self.model.forces(x),
                         iterations=iterations, message=WITHIN, solver_time=self.solver_time,
                         extras={"within_tolerance": True,
                                 "backend_objective": float(result.obj_val)})
