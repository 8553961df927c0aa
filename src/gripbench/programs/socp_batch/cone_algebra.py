"""Second-order-cone algebra over batches, and small SPD solves over the wrench axis.

Arrays of cone vectors are ``(d, q, n)``: component, cone, wrench (the wrench axis last, so
that every operation is one array operation for all wrenches). ``J = diag(1, -1, ..., -1)``
is the cone's reflection; the Jordan product is ``u o v = (u^T v, u_0 v_1 + v_0 u_1)``.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "Scaling", "cone_det", "cone_dot", "into_cone", "inverse_spd", "jordan_divide",
    "jordan_product", "max_step", "sign_diagonal", "spd_solve",
]


def sign_diagonal(d: int) -> np.ndarray:
    """Return the diagonal of ``J = diag(1, -1, ..., -1)`` as a (d, 1, 1) column."""
    out = -np.ones((d, 1, 1))
    out[0] = 1.0
    return out


def cone_dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Return ``sum_i u[i] v[i]`` over the component axis: (q, n) from (k, q, n) arrays.

    One ``einsum`` (no (k, q, n) temporary) when the shapes agree, about twice as fast as
    the product and its sum; a broadcast (k, q, 1) operand takes the product.
    """
    if u.shape == v.shape and u.ndim == 3:
        return np.einsum("ijk,ijk->jk", u, v)
    return (u * v).sum(axis=0)


def cone_det(u: np.ndarray) -> np.ndarray:
    """Return ``u_0^2 - ||u_1||^2`` per cone (q, n), as a product (precise at the boundary)."""
    r = np.sqrt(cone_dot(u[1:], u[1:]))
    return (u[0] - r) * (u[0] + r)


def jordan_product(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Return the Jordan product ``u o v`` per cone."""
    out = u[0] * v
    out += v[0] * u
    out[0] = cone_dot(u, v)
    return out


def jordan_divide(lam: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Return ``z`` with ``lam o z = r`` per cone (``lam`` in the interior)."""
    z0 = (lam[0] * r[0] - cone_dot(lam[1:], r[1:])) / cone_det(lam)
    z = r - z0 * lam
    z /= lam[0]
    z[0] = z0
    return z


def max_step(sc: Scaling, dirn: np.ndarray) -> np.ndarray:
    """Return the largest ``t`` with ``lam + t dirn`` in every cone, per wrench (inf if none).

    With ``rho = P(lam^-1/2) dirn`` (the direction seen from ``lam`` scaled to ``e``),
    ``lam + t dirn`` stays in cone ``j`` while ``1 + t (rho_0 - ||rho_1||) >= 0`` (the line
    search of ECOS); ``sc`` holds ``lam / sqrt(det(lam))`` and ``sqrt(det(lam))``.
    """
    lb = sc.lam_bar
    prod = lb[0] * dirn[0] - cone_dot(lb[1:], dirn[1:])
    rho1 = dirn[1:] - ((prod + dirn[0]) * sc.lam_bar_den) * lb[1:]
    worst = ((np.sqrt(cone_dot(rho1, rho1)) - prod) / sc.lam_norm).max(axis=0)
    out = np.full(worst.shape, np.inf)
    np.divide(1.0, worst, out=out, where=worst > 0)
    return out


def inverse_spd(M: np.ndarray) -> np.ndarray:
    """Return the inverses of symmetric positive definite (r, r, n) matrices (last axis).

    Gauss-Jordan elimination without pivoting (stable for positive definite matrices), one
    pivot row at a time for all ``n`` matrices: a few dozen array operations, after which
    each solve is one product. A pivot that is not positive (a matrix that is not
    positive definite) makes that matrix's inverse nan, which stops its wrench.
    """
    r, n = M.shape[0], M.shape[2]
    A = M.copy()
    X = np.zeros_like(M)
    X[np.arange(r), np.arange(r)] = 1.0
    nan = np.full(n, np.nan)
    for k in range(r):
        pivot = A[k, k]
        scale = np.divide(1.0, pivot, out=nan.copy(), where=pivot > 0)
        A[k] *= scale
        X[k] *= scale
        f = A[:, k].copy()  # (r, n)
        f[k] = 0.0
        A -= f[:, None] * A[k][None]
        X -= f[:, None] * X[k][None]
    return X


def spd_solve(M_inv: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Return ``M^-1 rhs`` for rhs (r, n)."""
    return np.einsum("ijn,jn->in", M_inv, rhs)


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
        gamma = np.sqrt(0.5 + 0.5 * cone_dot(ub, sb))
        w = sb + sign * ub
        w /= 2.0 * gamma  # P(w) ub = sb, det(w) = 1
        v = w.copy()
        v[0] += 1.0
        v /= np.sqrt(2.0 * v[0])
        self.sign = sign
        self.eta = np.sqrt(sn / un)
        self.ie2 = un / sn  # eta^-2
        self.jw = sign * w
        self.v = v
        self.jv = sign * v
        self._v2, self._jv2, self._jw2 = 2.0 * v, 2.0 * self.jv, 2.0 * self.jw
        self.lam = self.W(u)
        self.lam_norm = np.sqrt(cone_det(self.lam))
        self.lam_bar = self.lam / self.lam_norm
        self.lam_bar_den = 1.0 / (self.lam_bar[0] + 1.0)

    def _reflect(self, two_a: np.ndarray, a: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Return ``2 a (a^T z) - J z``."""
        out = two_a * cone_dot(a, z)
        out[0] -= z[0]
        out[1:] += z[1:]
        return out

    def W(self, z: np.ndarray) -> np.ndarray:
        """Return ``W z``."""
        out = self._reflect(self._v2, self.v, z)
        out *= self.eta
        return out

    def W_inv(self, z: np.ndarray) -> np.ndarray:
        """Return ``W^-1 z``."""
        out = self._reflect(self._jv2, self.jv, z)
        out /= self.eta
        return out

    def W_inv2(self, z: np.ndarray) -> np.ndarray:
        """Return ``W^-2 z``."""
        out = self._reflect(self._jw2, self.jw, z)
        out *= self.ie2
        return out


def into_cone(x: np.ndarray) -> np.ndarray:
    """Shift ``x`` along ``e`` into every cone's interior (by ``1 + ||x_1|| - x_0``)."""
    gap = np.sqrt(cone_dot(x[1:], x[1:])) - x[0]
    x[0] += np.where(gap >= 0, 1.0 + gap, 0.0)
    return x
