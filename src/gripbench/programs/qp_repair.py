"""The norm2 QP solved exactly on an active-set guess: the repair of a failed OSQP polish.

OSQP's polishing guesses the active facets from its ADMM iterate (slack below multiplier)
and solves the equality-constrained QP on them. On the flask's linearized cones the optimum
often sits on a *degenerate* vertex of a cone's section: more facets meet there than the
section has dimensions (four or more at a vertex of the ``J x K`` grid), its multipliers
are not unique, and the least-norm ones that the polish's linear solve returns can have a
wrong sign. OSQP then projects them, the dual residual grows and the polish is declared
failed. At OSQP's own tolerance (1e-3) that happened on 12 to 17 % of the flask's wrenches,
each solved again at tighter tolerances for hundreds of iterations.

:class:`ActiveSetRepair` solves instead, exactly, the QP restricted to a working set ``S`` of
facets: the facets the solver's iterate makes nearly active (slack below its multiplier or
below :data:`NEAR` of its scale), with the multipliers kept non-negative. Substituting
``u = D x`` (``P = 2 D^2``, diagonal), ``u = u0 + N v`` (``u0`` the least-norm solution of
the equality, ``N`` an orthonormal basis of its null space) turns it into the least-distance
problem ``min ||v||  s.t.  G v >= h`` of Lawson and Hanson (*Solving Least Squares
Problems*, ch. 23), which one non-negative least-squares problem solves
(``scipy.optimize.nnls``). The restricted problem has fewer constraints than the QP, so its
optimum is never above the QP's: when it satisfies every facet (up to round-off), it is the
QP's optimum. A facet it violates joins ``S`` and the problem is solved again, up to
:data:`ROUNDS` times; then the repair gives up (None) and the backend falls back on its
tighter re-solves. It never returns forces that are not the QP's optimum on ``S``, and the
backend still verifies them as any other answer.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import nnls

if TYPE_CHECKING:
    from .qp_model import LinearizedQP

__all__ = ["NEAR", "ROUNDS", "ActiveSetRepair"]

NEAR = 1e-3
"""A facet whose slack is below this share of the iterate's largest component joins ``S``."""

ROUNDS = 4
"""Largest number of least-distance solves (each adds the facets the last one violated)."""

_RANK = 1e-12
"""Singular values of the scaled equilibrium rows below this share of the largest are zero."""

_ROUND_OFF = 1e-9
"""A facet is violated when ``A_i x`` exceeds this share of ``max |x|``."""


class ActiveSetRepair:
    """The norm2 QP of one grasp, solved exactly on a working set of facets.

    Parameters
    ----------
    qp : LinearizedQP
        The problem (its dense matrices are built here once per grasp).
    """

    def __init__(self, qp: LinearizedQP) -> None:
        self.qp = qp
        self._d = np.sqrt(qp.P.diagonal() / 2.0)  # 1/2 x^T P x = ||D x||^2
        E = qp.A_eq.toarray() / self._d
        U, s, Vt = np.linalg.svd(E)  # one rank for the pseudo-inverse and the null space
        rank = int((s > _RANK * s[0]).sum()) if s.size else 0
        self._E = E
        self._E_pinv = (Vt[:rank].T / s[:rank]) @ U[:, :rank].T
        self._N = Vt[rank:].T  # (n, n - rank), orthonormal
        self._A = qp.A_cone.toarray()
        self._F = self._A / self._d  # A_cone x = F u
        self._FN = self._F @ self._N

    def solve(
        self, w_ext: np.ndarray, x: np.ndarray, duals: np.ndarray | None
    ) -> np.ndarray | None:
        """Return the QP's optimum ``x`` from a solver's iterate, or None.

        Parameters
        ----------
        w_ext : ndarray, shape (6,)
            The (normalized) wrench the iterate was solved for.
        x : ndarray, shape (n,)
            The solver's primal iterate (it only seeds the working set).
        duals : ndarray, shape (c,) or None
            Its multipliers of the facet rows (>= 0 when active); None: by slack alone.

        Returns
        -------
        ndarray of shape (n,) or None
            The optimum, when the working set's solution satisfies every facet within
            :data:`ROUNDS` solves; None when the equality cannot be met (a wrench no force
            balances, or one outside the equality's range) or the rounds run out.
        """
        qp = self.qp
        b = qp.equilibrium_rhs(w_ext)
        u0 = self._E_pinv @ b
        if np.abs(self._E @ u0 - b).max() > _ROUND_OFF * max(1.0, np.abs(b).max()):
            return None  # b is outside the range of the equilibrium rows
        x = np.asarray(x, dtype=float)
        slack = -(self._A @ x)
        inside = slack < NEAR * max(1.0, float(np.abs(x).max()))
        if duals is not None:
            inside |= slack < np.asarray(duals, dtype=float)
        bound = self._F @ u0  # F (u0 + N v) <= 0  <=>  -F N v >= F u0
        for _ in range(ROUNDS):
            rows = np.flatnonzero(inside)
            u = u0
            if rows.size:
                u = u0 + self._N @ self._least_distance(-self._FN[rows], bound[rows])
            if not np.isfinite(u).all():
                return None
            out = u / self._d
            violated = self._A @ out > _ROUND_OFF * max(1.0, float(np.abs(out).max()))
            if not violated.any():
                return out
            if (violated & inside).any():  # the least-distance solution misses its own rows
                return None
            inside |= violated
        return None

    @staticmethod
    def _least_distance(G: np.ndarray, h: np.ndarray) -> np.ndarray:
        """Return ``argmin ||v|| s.t. G v >= h`` (Lawson and Hanson's LDP by NNLS); NaN if none.

        With ``E = [G^T; h^T]`` and ``f = (0, ..., 0, 1)``, the NNLS residual
        ``r = E w - f`` gives ``v = -r[:-1] / r[-1]``; ``r = 0`` means no ``v`` is feasible.
        """
        E = np.vstack([G.T, h[None, :]])
        f = np.zeros(E.shape[0])
        f[-1] = 1.0
        w, _ = nnls(E, f)
        r = E @ w - f
        if abs(r[-1]) < 1e-12:
            return np.full(G.shape[1], np.nan)
        return -r[:-1] / r[-1]
