"""One LU factorization of a conic program's KKT Jacobian, on its active rows only.

The Jacobian of the optimality conditions of :mod:`~.conic_ift` is

    M = [[P, A' D], [A, D - I]]     (D = dPi(v), block diagonal and symmetric).

A row ``r`` where ``D`` vanishes (an inactive multiplier: a non-negative row with ``v < 0``,
a second-order block whose ``v`` lies in the polar cone) reads ``A_r dx - dv_r = r2_r``
and enters no other row, so ``dv_r = A_r dx - r2_r`` follows from ``dx`` and the system
shrinks to the remaining ("kept") rows:

    M_k = [[P, A_k' D_kk], [A_k, D_kk - I]],

with ``det M = +-det M_k``: ``M`` is singular exactly when ``M_k`` is, and its null space
is ``M_k``'s extended by ``dv_r = A_r dx`` on the dropped rows. ``M_k`` is factored
once by LAPACK's LU (``getrf``) and its reciprocal condition number estimated by
``gecon`` (O(size^2) after the factorization); the Newton polish and the implicit function
theorem both solve with the same factors, in place of a singular value decomposition.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack, svd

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


def _svd(M: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    # LAPACK's gesvd, not numpy's gesdd: on these small systems gesdd's blocked products wake
    # the BLAS thread pool and took 80-120 ms on a loaded 2-core machine, gesvd about 3 ms
    U, sig, Vt = svd(M, lapack_driver="gesvd", check_finite=False)
    return U, sig, Vt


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
        self.kept: np.ndarray | None = None  # None: no row dropped
        self.dropped: np.ndarray | None = None
        if dropped.any():
            self.kept = np.flatnonzero(~dropped)
            self.dropped = np.flatnonzero(dropped)
            self.A_dropped = A[self.dropped]
            Mk = kkt_matrix(P, A[self.kept], D[np.ix_(self.kept, self.kept)])
        else:
            Mk = kkt_matrix(P, A, D)
        self.size = len(Mk)
        self._Mk = Mk
        self._svd: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._lu, self._piv, info = lapack.dgetrf(Mk)
        self.ok = bool(info == 0)
        self._rcond: float | None = None

    @property
    def rcond(self) -> float:
        """LAPACK's estimate of the reciprocal 1-norm condition number of the kept system.

        0 where the LU factorization met an exactly zero pivot (computed on first use).
        """
        if self._rcond is None:
            self._rcond = 0.0
            anorm = float(np.abs(self._Mk).sum(axis=0).max(initial=0.0))
            if self.ok and anorm > 0.0:
                rcond, info = lapack.dgecon(self._lu, anorm, norm="1")
                if info == 0 and np.isfinite(rcond):
                    self._rcond = float(rcond)
        return self._rcond

    def _split(self, rhs: np.ndarray) -> np.ndarray:
        if self.kept is None:
            return rhs
        return np.concatenate([rhs[:self.n], rhs[self.n:][self.kept]])

    def _join(self, y_k: np.ndarray, rhs: np.ndarray | None) -> np.ndarray:
        """Full ``(x, v)`` from the kept system's ``y_k``: ``v_r = A_r x - rhs_r`` dropped."""
        if self.kept is None or self.dropped is None:
            return y_k
        n = self.n
        out = np.empty((n + len(self.kept) + len(self.dropped), *y_k.shape[1:]))
        out[:n] = y_k[:n]
        out[n:][self.kept] = y_k[n:]
        out[n:][self.dropped] = self.A_dropped @ y_k[:n]
        if rhs is not None:
            out[n:][self.dropped] -= rhs[n:][self.dropped]
        return out

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """Solve ``M y = rhs`` for ``rhs`` of shape (n + rows,) or (n + rows, p) by LU."""
        if not self.ok:
            raise np.linalg.LinAlgError("the KKT Jacobian is singular")
        return self._join(self._solve_kept(self._split(rhs)), rhs)

    def lstsq(self, rhs: np.ndarray, cut: float) -> tuple[np.ndarray, np.ndarray, float]:
        """Least-squares solution of ``M y = rhs`` through the kept system's SVD.

        Singular values below ``cut`` times the largest count as zero. Returns the solution
        (minimum-norm on the kept system; the dropped rows' ``v`` follow from ``x``), an
        orthonormal basis of the null space of ``M`` (k, n + rows) and the relative residual
        (0 for a consistent system; the dropped rows are solved exactly).
        """
        if self._svd is None:
            self._svd = _svd(self._Mk)
        U, sig, Vt = self._svd
        keep = sig > cut * sig[0]
        inv = np.where(keep, 1.0 / np.where(keep, sig, 1.0), 0.0)
        r_k = self._split(rhs)
        y_k = Vt.T @ ((inv[:, None] if r_k.ndim == 2 else inv) * (U.T @ r_k))
        resid = float(np.linalg.norm(self._Mk @ y_k - r_k))
        inconsistency = resid / max(float(np.linalg.norm(r_k)), 1e-300)
        null = self._join(Vt[~keep].T, None)  # (n + rows, k)
        if null.shape[1]:
            null = np.linalg.qr(null)[0]
        return self._join(y_k, rhs), null.T, inconsistency

    def singular(self, cut: float) -> bool:
        """Whether the kept system's smallest singular value is below ``cut`` times its largest."""
        if self._svd is None:
            self._svd = _svd(self._Mk)
        sig = self._svd[1]
        return bool(sig[-1] <= cut * sig[0])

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
