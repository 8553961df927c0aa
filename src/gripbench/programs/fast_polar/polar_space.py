"""What the fast polar LP's two routes share: the row-scaled LP, kernels, the fallback.

Both routes (:mod:`.facet_route`, :mod:`.active_set_route`) work on the row-scaled
primitive wrenches ``Ws = W / ||W_row||`` and the scaled negated wrench
``z_s = -w_ext / ||W_row||``; a route answers with a certified basis ``B`` per wrench
(``x = lambda_B = Ws_B^{-1} z_s >= 0``, polar point ``u``), collected in a
:class:`RouteBatch`. A wrench a route cannot certify goes to :meth:`PolarSpace.fallback`:
the kept HiGHS polar LP, a basis of its vertex and a dual simplex from it, then NNLS on the
face as a last resort.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gripbench.model.grasp import Linearization
from gripbench.programs.fast_polar.dual_simplex import SimplexResult, basis_from_vertex
from gripbench.programs.lp.highs_model import INF, HighsLP
from gripbench.programs.lp.recovery import active_face, recover_nnls
from gripbench.programs.solution import Status

__all__ = [
    "FACET", "FAILED", "HIGHS", "PIVOT", "POOL", "ROUTE_NAMES",
    "Fallback", "PolarSpace", "RouteBatch", "argmax_rows", "score",
]

# route codes (per wrench) and their names in Solution.extras["route"]
FACET, POOL, PIVOT, HIGHS, FAILED = 0, 1, 2, 3, 4
ROUTE_NAMES = ("facets", "active_set", "dual_simplex", "highs", "failed")

_BLAS_SERIAL = 262_143
"""OpenBLAS runs a product ``(a x k) @ (k x b)`` on one thread when ``a k b`` is below
262144; on two busy cores its threads cost far more than these skinny products, so the
per-wrench products are cut into row blocks below that size."""

_ONES6 = np.ones(6)


def argmax_rows(Z: np.ndarray, UT: np.ndarray) -> np.ndarray:
    """``argmax(Z @ UT, axis=1)`` for Z (n, 6) and UT (6, F), in serial-size row blocks."""
    n, F = len(Z), UT.shape[1]
    block = max(1, _BLAS_SERIAL // (6 * F))
    if n <= block:
        return np.argmax(Z @ UT, axis=1)
    out = np.empty(n, dtype=np.intp)
    for s in range(0, n, block):
        out[s : s + block] = np.argmax(Z[s : s + block] @ UT, axis=1)
    return out


def score(X: np.ndarray) -> np.ndarray:
    """``min(x) / ||x||_1`` over the last axis (length 6) of X: >= -X_TOL means x >= 0.

    numpy reduces a length-6 last axis one element at a time; five elementwise minima and
    a matrix-vector product are 10-20 times faster on the (n, k, 6) arrays used here.
    """
    low = np.minimum(X[..., 0], X[..., 1])
    for j in range(2, 6):
        np.minimum(low, X[..., j], out=low)
    return low / np.maximum(np.abs(X) @ _ONES6, 1e-300)


@dataclass
class Fallback:
    """The fallback's answer for one wrench: route code, basis (or a full lambda)."""

    code: int
    pivots: int
    basis: np.ndarray | None = None
    inverse: np.ndarray | None = None
    x: np.ndarray | None = None
    u: np.ndarray | None = None

    def certified_basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """Return ``(basis, inverse, u)`` when the answer is a basis, else None."""
        if self.code == FAILED or self.basis is None or self.inverse is None or self.u is None:
            return None
        return self.basis, self.inverse, self.u


@dataclass
class RouteBatch:
    """A route's per-wrench answers for n scaled wrenches (filled in place by the route).

    ``X`` (n, 6) are the basic coefficients on ``bases`` (n, 6), ``U`` (n, 6) the polar
    points, ``code`` the route codes, ``pivots`` the simplex pivots; ``full`` maps a
    wrench to a full-length lambda where NNLS answered (its ``X`` row is then zero).
    """

    X: np.ndarray
    bases: np.ndarray
    U: np.ndarray
    code: np.ndarray
    pivots: np.ndarray
    full: dict[int, np.ndarray] = field(default_factory=dict)

    @classmethod
    def start(cls, X: np.ndarray, bases: np.ndarray, U: np.ndarray, code: int) -> RouteBatch:
        """Start a batch whose every wrench is answered by ``code`` until told otherwise."""
        n = len(X)
        return cls(X, bases, U, np.full(n, code, dtype=np.int8), np.zeros(n, dtype=np.int64))

    @classmethod
    def concat(cls, first: RouteBatch, second: RouteBatch) -> RouteBatch:
        """Join the answers of ``first`` and then ``second`` into one batch."""
        full = dict(first.full)
        full.update({len(first.X) + i: lam for i, lam in second.full.items()})
        return cls(np.concatenate((first.X, second.X)),
                   np.concatenate((first.bases, second.bases)),
                   np.concatenate((first.U, second.U)),
                   np.concatenate((first.code, second.code)),
                   np.concatenate((first.pivots, second.pivots)), full)

    def take(self, i: int, fb: Fallback, pivots: int = 0) -> None:
        """Record the fallback's answer for wrench ``i`` (after ``pivots`` failed ones)."""
        self.code[i], self.pivots[i] = fb.code, pivots + fb.pivots
        if fb.code == FAILED or fb.u is None or fb.x is None:  # no answer
            self.code[i], self.X[i] = FAILED, np.nan
            return
        self.U[i] = fb.u
        if fb.basis is None:
            self.full[int(i)] = fb.x
            self.X[i] = 0.0
        else:
            self.X[i], self.bases[i] = fb.x, fb.basis


class PolarSpace:
    """The row-scaled polar LP of one linearization, with the kept HiGHS fallback.

    Parameters
    ----------
    lin : Linearization
    active_tol : float
        Face tolerance of the NNLS recovery (:attr:`Tolerances.active`).
    max_pivots : int
        Dual simplex pivot limit per wrench.
    """

    def __init__(self, lin: Linearization, active_tol: float, max_pivots: int) -> None:
        W = lin.W
        self.n_prim = W.shape[1]
        self.row_scale = np.linalg.norm(W, axis=1)
        self.Ws = W / self.row_scale[:, None]
        self.neg_inv_scale = -1.0 / self.row_scale  # z_s = -w_ext / row_scale
        self.S_T = np.asarray(lin.edge_matrix).T.copy()  # (N, 4m): lambda -> forces
        self.active_tol = active_tol
        self.max_pivots = max_pivots
        self._highs: HighsLP | None = None
        self._simplex: Any = None  # ._simplex_kernel.dual_simplex_compiled, on first use

    def load_simplex(self) -> None:
        """Import the compiled dual simplex (numba), once."""
        if self._simplex is None:
            from gripbench.programs.fast_polar.simplex_kernel import dual_simplex_compiled

            self._simplex = dual_simplex_compiled

    def simplex(self, zs: np.ndarray, basis: np.ndarray,
                inverse: np.ndarray | None = None) -> SimplexResult:
        """Run the (compiled) dual simplex from a dual-feasible basis for one scaled wrench.

        :func:`.simplex_kernel.dual_simplex_compiled`: the rules and result of
        :func:`.dual_simplex.dual_simplex`, with this space's pivot limit.
        """
        self.load_simplex()
        return self._simplex(self.Ws, zs, basis, inverse, max_pivots=self.max_pivots)

    def _highs_model(self) -> HighsLP:
        if self._highs is None:
            self._highs = HighsLP(
                c=np.zeros(6), A=self.Ws.T.copy(), row_lo=np.full(self.n_prim, -INF),
                row_hi=np.ones(self.n_prim), col_lo=np.full(6, -INF), col_hi=np.full(6, INF),
            )
        return self._highs

    def fallback(self, zs: np.ndarray) -> Fallback:
        """HiGHS polar vertex -> basis -> dual simplex; NNLS on the face as a last resort."""
        lp = self._highs_model()
        lp.set_cost(-zs)
        status, _, iters = lp.run()
        if status is not Status.OPTIMAL:
            return Fallback(FAILED, iters)
        u = lp.primal()
        basis = basis_from_vertex(self.Ws, u)
        if basis is not None:
            res = self.simplex(zs, basis)
            if res.optimal:
                return Fallback(HIGHS, iters + res.pivots, res.basis, res.inverse, res.x, res.u)
        face = active_face(self.Ws, u, self.active_tol)
        lam = recover_nnls(self.Ws, face, -zs)  # W lam = -w_ext = z
        return Fallback(HIGHS, iters, x=lam, u=u)

    def assemble(self, rb: RouteBatch) -> tuple[np.ndarray, np.ndarray]:
        """Full coefficients (n, N) and forces (n, 4m) of a route's answers."""
        X = np.maximum(rb.X, 0.0)  # certified x >= -1e-12 |x|: clip the round-off
        lam = np.zeros((len(X), self.n_prim))
        np.put_along_axis(lam, rb.bases, X, axis=1)
        forces = np.einsum("nk,nkj->nj", X, self.S_T[rb.bases])  # lambda has 6 nonzeros
        for i, full in rb.full.items():
            lam[i] = full
            forces[i] = full @ self.S_T
        return lam, forces
