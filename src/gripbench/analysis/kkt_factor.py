"""One LU factorization of a conic program's KKT Jacobian, on its active rows only.

The Jacobian of the optimality conditions of :mod:`~gripbench.analysis.conic_ift` is

    M = [[P, A' D], [A, D - I]]     (D = dPi(v), block diagonal and symmetric).

A row ``r`` where ``D`` vanishes (an inactive multiplier: a non-negative row with ``v < 0``,
a second-order block whose ``v`` lies in the polar cone) reads ``A_r dx - dv_r = r2_r``
and enters no other row, so ``dv_r = A_r dx - r2_r`` follows from ``dx`` and the system
shrinks to the remaining ("kept") rows:

    M_k = [[P, A_k' D_kk], [A_k, D_kk - I]],

with ``det M = +-det M_k``: ``M`` is singular exactly when ``M_k`` is. ``M_k`` is factored
once by LAPACK's LU (``getrf``) and its reciprocal condition number estimated by
``gecon`` (O(size^2) after the factorization); the Newton polish and the implicit function
theorem both solve with the same factors, in place of a singular value decomposition.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack

__all__ = ["KKTFactor", "kkt_matrix"]


def kkt_matrix(P: np.ndarray, A: np.ndarray, D: np.ndarray) -> np.ndarray:
    """Return the full KKT Jacobian ``[[P, A' D], [A, D - I]]``."""
    n, rows = A.shape[1], A.shape[0]
    M = np.empty((n + rows, n + rows))
    M[:n, :n] = P
    M[:n, n:] = A.T @ D
    M[n:, :n] = A
    M[n:, n:] = D
    M[n:, n:][np.diag_indices(rows)] -= 1.0
    return M


class KKTFactor:
    """LU factors of the KKT Jacobian restricted to the rows where ``D`` does not vanish.

    Parameters
    ----------
    P : ndarray (n, n)
    A : ndarray (rows, n)
    D : ndarray (rows, rows)
        ``dPi(v)``, block diagonal and symmetric.

    Attributes
    ----------
    ok : bool
        Whether the factorization exists (no exactly zero pivot).
    size : int
        Order of the kept system (``n`` plus the kept rows).
    """

    def __init__(self, P: np.ndarray, A: np.ndarray, D: np.ndarray) -> None:
        self.n = A.shape[1]
        dropped = ~np.any(D != 0.0, axis=1)
        if dropped.any():
            self.kept = np.flatnonzero(~dropped)
            self.dropped = np.flatnonzero(dropped)
            self.A_dropped = A[self.dropped]
            Mk = kkt_matrix(P, A[self.kept], D[np.ix_(self.kept, self.kept)])
        else:
            self.kept = self.dropped = None
            Mk = kkt_matrix(P, A, D)
        self.size = len(Mk)
        self._anorm = float(np.abs(Mk).sum(axis=0).max(initial=0.0))
        self._lu, self._piv, info = lapack.dgetrf(Mk, overwrite_a=1)
        self.ok = bool(info == 0 and self._anorm > 0.0)
        self._rcond: float | None = None

    @property
    def rcond(self) -> float:
        """LAPACK's estimate of the reciprocal 1-norm condition number of the kept system.

        0 where the LU factorization met an exactly zero pivot (computed on first use).
        """
        if self._rcond is None:
            self._rcond = 0.0
            if self.ok:
                rcond, info = lapack.dgecon(self._lu, self._anorm, norm="1")
                if info == 0 and np.isfinite(rcond):
                    self._rcond = float(rcond)
        return self._rcond

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """Solve ``M y = rhs`` for ``rhs`` of shape (n + rows,) or (n + rows, p)."""
        if not self.ok:
            raise np.linalg.LinAlgError("the KKT Jacobian is singular")
        if self.kept is None:
            return self._solve_kept(rhs)
        n = self.n
        r1, r2 = rhs[:n], rhs[n:]
        y_k = self._solve_kept(np.concatenate([r1, r2[self.kept]]))
        out = np.empty(rhs.shape)
        out[:n] = y_k[:n]
        out[n:][self.kept] = y_k[n:]
        out[n:][self.dropped] = self.A_dropped @ y_k[:n] - r2[self.dropped]
        return out

    def _solve_kept(self, rhs: np.ndarray) -> np.ndarray:
        # one right-hand side at a time: LAPACK's triangular solves of a single vector run on
        # one thread, where the threaded multi-column path stalls on a loaded machine (its
        # worker threads wake in milliseconds for a few microseconds of work)
        if rhs.ndim == 1:
            return np.asarray(lapack.dgetrs(self._lu, self._piv, rhs)[0])
        out = np.empty(rhs.shape)
        for k in range(rhs.shape[1]):
            out[:, k] = lapack.dgetrs(self._lu, self._piv, rhs[:, k])[0]
        return out
