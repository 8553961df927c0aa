"""Second-order-cone algebra over batches, and small SPD solves over the wrench axis.

Arrays of cone vectors are ``(d, q, n)``: component, cone, wrench (the wrench axis last, so
that every operation is one array operation for all wrenches). ``J = diag(1, -1, ..., -1)``
is the cone's reflection; the Jordan product is ``u o v = (u^T v, u_0 v_1 + v_0 u_1)``.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "Scaling", "cone_det", "into_cone", "inverse_spd", "jordan_divide", "jordan_product",
    "max_step", "sign_diagonal", "spd_solve",
]


def sign_diagonal(d: int) -> np.ndarray:
    """Return the diagonal of ``J = diag(1, -1, ..., -1)`` as a (d, 1, 1) column."""
    out = -np.ones((d, 1, 1))
    out[0] = 1.0
    return out


def cone_det(u: np.ndarray) -> np.ndarray:
    """``u_0^2 - ||u_1||^2`` per cone (q, n), as a product to keep precision at the boundary."""
    r = np.sqrt((u[1:] * u[1:]).sum(axis=0))
    return (u[0] - r) * (u[0] + r)


def jordan_product(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Jordan product ``u o v`` per cone."""
    out = u[0] * v + v[0] * u
    out[0] = (u * v).sum(axis=0)
    return out


def jordan_divide(lam: np.ndarray, r: np.ndarray) -> np.ndarray:
    """``z`` with ``lam o z = r`` per cone (``lam`` in the interior)."""
    z0 = (lam[0] * r[0] - (lam[1:] * r[1:]).sum(axis=0)) / cone_det(lam)
    z = (r - z0 * lam) / lam[0]
    z[0] = z0
    return z


def max_step(sc: Scaling, dirn: np.ndarray) -> np.ndarray:
    """Largest ``t`` with ``lam + t dirn`` in every cone, per wrench (inf if unbounded).

    With ``rho = P(lam^-1/2) dirn`` (the direction seen from ``lam`` scaled to ``e``),
    ``lam + t dirn`` stays in cone ``j`` while ``1 + t (rho_0 - ||rho_1||) >= 0`` (the line
    search of ECOS); ``sc`` holds ``lam / sqrt(det(lam))`` and ``sqrt(det(lam))``.
    """
    lb = sc.lam_bar
    prod = lb[0] * dirn[0] - (lb[1:] * dirn[1:]).sum(axis=0)
    rho1 = dirn[1:] - ((prod + dirn[0]) * sc.lam_bar_den) * lb[1:]
    worst = ((np.sqrt((rho1 * rho1).sum(axis=0)) - prod) / sc.lam_norm).max(axis=0)
    out = np.full(worst.shape, np.inf)
    np.divide(1.0, worst, out=out, where=worst > 0)
    return out


def inverse_spd(M: np.ndarray) -> np.ndarray:
    """Inverses of symmetric positive definite (r, r, n) matrices, over the last axis.

    Cholesky ``M = L L^T`` column by column, ``X = L^-1`` row by row, ``M^-1 = X^T X``:
    a few dozen array operations for all ``n`` matrices, after which each solve is one
    product (non-positive-definite matrices give nan, which stops those wrenches).
    """
    r = M.shape[0]
    L = np.zeros_like(M)
    for j in range(r):
        col = M[j:, j] - (L[j:, :j] * L[j, :j]).sum(axis=1)
        L[j, j] = np.sqrt(col[0])
        L[j + 1 :, j] = col[1:] / L[j, j]
    X = np.zeros_like(M)
    diag_inv = 1.0 / L[np.arange(r), np.arange(r)]  # (r, n)
    for i in range(r):
        X[i, i] = diag_inv[i]
        if i:
            X[i, :i] = -(L[i, :i, None] * X[:i, :i]).sum(axis=0) * diag_inv[i]
    return (X[:, :, None] * X[:, None, :]).sum(axis=0)


def spd_solve(M_inv: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """``M^-1 rhs`` for rhs (r, n) or (r, k, n)."""
    if rhs.ndim == 2:
        return (M_inv * rhs[None]).sum(axis=1)
    return (M_inv[:, :, None] * rhs[None]).sum(axis=1)


class Scaling:
    """Nesterov-Todd scalings ``W`` of every cone (d, q, n), closed form.

    ``W = eta (2 v v^T - J)`` maps ``u`` and ``s`` to the same point ``lam = W u =
    W^-1 s``; applications are rank-one updates (a dense ``W^-2`` loses its small
    eigenvalues to rounding near the end).
    """

    def __init__(self, u: np.ndarray, s: np.ndarray, sign: np.ndarray) -> None:
        un = np.sqrt(cone_det(u))
        sn = np.sqrt(cone_det(s))
        ub = u / un
        sb = s / sn
        gamma = np.sqrt(0.5 + 0.5 * (ub * sb).sum(axis=0))
        w = (sb + sign * ub) / (2.0 * gamma)  # P(w) ub = sb, det(w) = 1
        v = w.copy()
        v[0] += 1.0
        v /= np.sqrt(2.0 * v[0])
        self.sign = sign
        self.eta = np.sqrt(sn / un)
        self.ie2 = un / sn  # eta^-2
        self.jw = sign * w
        self.v = v
        self.jv = sign * v
        self.lam = self.W(u)
        self.lam_norm = np.sqrt(cone_det(self.lam))
        self.lam_bar = self.lam / self.lam_norm
        self.lam_bar_den = 1.0 / (self.lam_bar[0] + 1.0)

    def W(self, z: np.ndarray) -> np.ndarray:
        """``W z``."""
        return self.eta * (2.0 * self.v * (self.v * z).sum(axis=0) - self.sign * z)

    def W_inv(self, z: np.ndarray) -> np.ndarray:
        """``W^-1 z``."""
        return (2.0 * self.jv * (self.jv * z).sum(axis=0) - self.sign * z) / self.eta

    def W_inv2(self, z: np.ndarray) -> np.ndarray:
        """``W^-2 z``."""
        return self.ie2 * (2.0 * self.jw * (self.jw * z).sum(axis=0) - self.sign * z)


def into_cone(x: np.ndarray) -> np.ndarray:
    """``x`` shifted along ``e`` into every cone's interior (by ``1 + ||x_1|| - x_0``)."""
    gap = np.sqrt((x[1:] * x[1:]).sum(axis=0)) - x[0]
    x[0] += np.where(gap >= 0, 1.0 + gap, 0.0)
    return x
