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
tighter re-solves. The backend still verifies its forces as any other answer.

Round-off must not pose as a constraint: a facet whose value the equality alone fixes (its
row of ``F N`` is round-off, as for a frictionless contact whose force the wrench
determines) is left out of the least-distance problem, after a check that the fixed value
meets the facet; right-hand sides at round-off level are zero. The repair also gives up
when the multipliers it finds dwarf the forces (rows nearly in the equality's span, where
the least-distance problem is ill-conditioned), when the working set is larger than
:data:`MAX_ENTRIES` allows, and when neither NNLS nor bounded least squares gives an answer
with its certificate (feasible, a duality gap at round-off: ``scipy.optimize.nnls`` can stop
short of its optimum without saying so).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.optimize import lsq_linear, nnls

__all__ = ["MAX_ENTRIES", "NEAR", "ROUNDS", "ActiveSetRepair"]

NEAR = 1e-3
"""A facet joins ``S`` when its slack is below this share of ``max(1, max |x|)``."""

ROUNDS = 4
"""Largest number of least-distance solves (each adds the facets the last one violated)."""

MAX_ENTRIES = 250_000
"""Largest working set, in entries of its dense rows (``|S| n``): beyond, the iterate is
too far from converged for a repair, and the dense solve too large."""

_RANK = 1e-12
"""Singular values of the scaled equilibrium rows below this share of the largest are zero."""

_ROUND_OFF = 1e-9
"""A facet is violated when its excess in ``u`` (its row of ``A_cone / d`` of unit norm: in
force units) exceeds this share of ``max(1, max |u|)``; also the range check's share."""

_DETERMINED = 1e-10
"""A facet row whose part in the equality's null space is below this share of its norm has
its value fixed by the equality."""

_TINY = 64 * np.finfo(float).eps
"""Round-off level of a right-hand side ``F_i u0``, relative to ``||F_i|| ||u0||``."""

_GAP = 1e-9
"""Largest duality gap ``mu^T (G v - h)``, and largest excess of ``h - G v``, of an accepted
least-distance answer, relative to its size."""

_HEALTHY = 1e6
"""Largest ``||F_S^T mu||`` relative to ``||u||`` the repair trusts."""


class ActiveSetRepair:
    """The norm2 QP of one grasp, solved exactly on a working set of facets.

    The QP is ``min 1/2 x^T P x  s.t.  A_eq x = b,  A_cone x <= 0`` (the arrays of a
    :class:`~gripbench.programs.qp.model.LinearizedQP`); the equality's pseudo-inverse and
    null space are built here, once per grasp; facet rows are taken from the sparse matrix
    as the working set needs them.

    Parameters
    ----------
    P : scipy.sparse matrix, shape (n, n)
        The objective's matrix, diagonal with a positive diagonal.
    A_eq : scipy.sparse matrix, shape (r, n)
        The equilibrium rows.
    A_cone : scipy.sparse matrix, shape (c, n)
        The facet rows.
    """

    def __init__(self, P: sp.spmatrix, A_eq: sp.spmatrix, A_cone: sp.spmatrix) -> None:
        self.n = P.shape[0]
        self.n_equilibrium = A_eq.shape[0]
        self.n_cone = A_cone.shape[0]
        self._A_cone = A_cone
        self._d = np.sqrt(P.diagonal() / 2.0)  # 1/2 x^T P x = ||D x||^2
        E = A_eq.toarray() / self._d
        U, s, Vt = np.linalg.svd(E)  # one rank for the pseudo-inverse and the null space
        rank = int((s > _RANK * s[0]).sum()) if s.size else 0
        self._E = E
        self._E_pinv = (Vt[:rank].T / s[:rank]) @ U[:, :rank].T
        self._N = Vt[rank:].T  # (n, n - rank), orthonormal
        self._rows = sp.csr_matrix(A_cone)  # row slices for the working set
        in_u = self._rows @ sp.diags(1.0 / self._d)  # A_cone x = (A_cone / d) u
        self._u_norms = np.sqrt(np.asarray(in_u.multiply(in_u).sum(axis=1)).ravel())

    def solve(
        self, b: np.ndarray, x: np.ndarray, duals: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """Return the QP's optimum and multipliers from a solver's iterate, or None.

        Parameters
        ----------
        b : ndarray, shape (r,)
            The equality's right-hand side: that of the (normalized) wrench the iterate was
            solved for (:meth:`~gripbench.programs.qp.model.LinearizedQP.equilibrium_rhs`).
        x : ndarray, shape (n,)
            The solver's primal iterate (it only seeds the working set).
        duals : ndarray, shape (c,) or None
            Its multipliers of the facet rows (>= 0 when active); None: by slack alone.

        Returns
        -------
        tuple of ndarray, or None
            ``x`` (n,), the optimum, and ``y`` (r + c,), multipliers of the equality and
            facet rows in OSQP's convention (``P x + A_eq^T y_eq + A_cone^T y_cone = 0``,
            ``y_cone >= 0``), when the working set's solution satisfies every facet within
            :data:`ROUNDS` solves; None when the equality cannot be met (a wrench no force
            balances, or one outside the equality's range) or the repair gives up.
        """
        b = np.asarray(b, dtype=float)
        u0 = self._E_pinv @ b
        if np.abs(self._E @ u0 - b).max() > _ROUND_OFF * max(1.0, np.abs(b).max()):
            return None  # b is outside the range of the equilibrium rows
        x = np.asarray(x, dtype=float)
        slack = -(self._A_cone @ x)
        inside = slack < NEAR * max(1.0, float(np.abs(x).max()))
        if duals is not None:
            inside |= slack < np.asarray(duals, dtype=float)
        for _ in range(ROUNDS):
            rows = np.flatnonzero(inside)
            if rows.size * self.n > MAX_ENTRIES:
                return None
            found = self._restricted(u0, rows)
            if found is None:
                return None
            u, mu, pull = found
            out = u / self._d  # a facet's excess measured in u (the forces, spin over
            excess = (self._A_cone @ out) / self._u_norms  # spin_scale), as the verification
            violated = excess > _ROUND_OFF * max(1.0, float(np.abs(u).max()))
            if not violated.any():
                return out, self._multipliers(u, rows, mu, pull)
            if (violated & inside).any():  # the least-distance solution misses its own rows
                return None
            inside |= violated
        return None

    def _restricted(
        self, u0: np.ndarray, rows: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """Return ``(u, mu, F_S^T mu)`` of the QP restricted to the facet ``rows``, or None."""
        if not rows.size:
            return u0, np.zeros(0), np.zeros_like(u0)
        F = self._rows[rows].toarray() / self._d  # A_S x = F u
        norms = np.linalg.norm(F, axis=1)
        F /= norms[:, None]  # the same constraints, rows of unit norm (mu rescaled below)
        h = F @ u0  # F (u0 + N v) <= 0  <=>  -F N v >= h
        G = -(F @ self._N)
        h[np.abs(h) <= _TINY * np.linalg.norm(u0)] = 0.0
        free = np.linalg.norm(G, axis=1) > _DETERMINED  # else fixed by the equality
        if (h[~free] > _ROUND_OFF * max(1.0, float(np.abs(u0).max()))).any():
            return None  # a facet the equality alone violates
        mu = np.zeros(rows.size)
        v = np.zeros(self._N.shape[1])
        if free.any():
            scale = max(1.0, float(np.abs(h[free]).max()))
            solved = self._least_distance(G[free], h[free] / scale)
            if solved is None:
                return None
            v, mu[free] = solved[0] * scale, solved[1] * scale
        u = u0 + self._N @ v
        pull = F.T @ mu  # the same for the unit rows and mu as for A_S / d and mu / norms
        if not np.isfinite(u).all() or \
                np.linalg.norm(pull) > _HEALTHY * max(np.linalg.norm(u), _TINY):
            return None
        return u, mu / norms, pull

    def _multipliers(
        self, u: np.ndarray, rows: np.ndarray, mu: np.ndarray, pull: np.ndarray
    ) -> np.ndarray:
        """Return OSQP's ``y`` of the QP ``1/2 x^T P x = ||u||^2`` from the LDP's ``mu``.

        In ``u`` the stationarity is ``u + F_S^T mu + E^T lam = 0`` (of ``1/2 ||u||^2``;
        ``pull = F_S^T mu``), so for ``||u||^2`` the multipliers are ``2 mu`` and ``2 lam``.
        """
        lam = self._E_pinv.T @ -(u + pull)
        y = np.zeros(self.n_equilibrium + self.n_cone)
        y[: self.n_equilibrium] = 2.0 * lam
        y[self.n_equilibrium + rows] = 2.0 * mu
        return y

    @staticmethod
    def _least_distance(G: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """Return ``(v, mu)``: ``argmin ||v|| s.t. G v >= h`` and its multipliers; None if none.

        Lawson and Hanson's LDP by NNLS: with ``E = [G^T; h^T]`` and ``f = (0, ..., 0, 1)``,
        the NNLS solution ``w`` and residual ``r = E w - f`` give ``v = -r[:-1] / r[-1] =
        G^T mu`` with ``mu = w / -r[-1] >= 0``; ``r[-1] = 0`` means no ``v`` is feasible.
        The answer must carry its certificate: feasible and a duality gap ``mu^T (G v - h)``
        at round-off (:data:`_GAP`). ``scipy.optimize.nnls`` can stop short of the NNLS
        optimum without saying so; then the bounded-variable least squares of
        ``scipy.optimize.lsq_linear`` tries once more, and None if that fails too.
        """
        E = np.vstack([G.T, h[None, :]])
        f = np.zeros(E.shape[0])
        f[-1] = 1.0
        for solve in (lambda: nnls(E, f)[0],
                      lambda: lsq_linear(E, f, bounds=(0.0, np.inf), method="bvls",
                                         tol=1e-14).x):
            w = solve()
            r = E @ w - f
            if not -r[-1] > 1e-12:
                return None  # G^T w = 0 and h^T w = 1 with w >= 0: no v is feasible
            v, mu = -r[:-1] / r[-1], w / -r[-1]
            excess = h - G @ v  # <= 0 when feasible
            size = max(float(v @ v), float(np.abs(mu) @ np.abs(h)), _TINY)
            if excess.max(initial=0.0) <= _GAP * max(1.0, float(np.abs(v).max())) \
                    and abs(float(mu @ excess)) <= _GAP * size:
                return v, mu
        return None
