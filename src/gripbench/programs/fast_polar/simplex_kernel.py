"""The dense dual simplex of :mod:`.dual_simplex`, compiled (numba, cached on disk).

:func:`dual_simplex_compiled` takes the arguments of :func:`.dual_simplex.dual_simplex`
and returns the same :class:`~.dual_simplex.SimplexResult`, with the same rules (Dantzig's
rule, then Bland's after ``bland_after`` pivots; a fresh inverse before optimality is
claimed; the certificate of :func:`~.dual_simplex.certify`). The numpy function stays the
reference in the tests. Where the numpy version spends tens of microseconds per pivot on
array calls over the ``N`` primitive wrenches, the compiled loop spends about one, which is
what makes the active-set route pay on grasps with hundreds of primitive wrenches.

numba is imported here only; the routes import this module on their first miss. The
kernels are compiled for C-contiguous arrays of fixed dtypes only (explicit signatures).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from gripbench.kernel_cache import before_compile
from gripbench.programs.fast_polar.dual_simplex import (
    FEAS_TOL,
    PIVOT_TOL,
    RATIO_TIE,
    X_TOL,
    SimplexResult,
)

before_compile(__file__)  # one line on stderr if numba is about to compile this module

__all__ = ["dual_simplex_compiled", "simplex_kernel"]

OPTIMAL, PIVOT_LIMIT, INFEASIBLE, SINGULAR, NOT_DUAL_FEASIBLE = 0, 1, 2, 3, 4


@njit("b1(f8[:, ::1], i8[::1], f8[:, ::1])", cache=True)
def _invert_basis(Ws: np.ndarray, basis: np.ndarray, inv: np.ndarray) -> bool:
    """``inv = Ws[:, basis]^{-1}`` by Gauss-Jordan with partial pivoting; False if singular."""
    a = np.empty((6, 12))
    for i in range(6):
        for j in range(6):
            a[i, j] = Ws[i, basis[j]]
            a[i, 6 + j] = 1.0 if i == j else 0.0
    for c in range(6):
        p, best = c, abs(a[c, c])
        for i in range(c + 1, 6):
            if abs(a[i, c]) > best:
                p, best = i, abs(a[i, c])
        if best == 0.0:
            return False
        if p != c:
            for j in range(12):
                a[c, j], a[p, j] = a[p, j], a[c, j]
        piv = a[c, c]
        for j in range(12):
            a[c, j] /= piv
        for i in range(6):
            if i != c:
                f = a[i, c]
                if f != 0.0:
                    for j in range(12):
                        a[i, j] -= f * a[c, j]
    for i in range(6):
        for j in range(6):
            v = a[i, 6 + j]
            if not np.isfinite(v):
                return False
            inv[i, j] = v
    return True


@njit("UniTuple(i8, 2)(f8[:, ::1], f8[::1], i8[::1], f8[:, ::1], b1, i8, i8, f8[::1], "
      "f8[::1])", cache=True)
def simplex_kernel(Ws: np.ndarray, z: np.ndarray, basis: np.ndarray, inv: np.ndarray,
                   fresh: bool, max_pivots: int, bland_after: int, x: np.ndarray,
                   u: np.ndarray) -> tuple[int, int]:
    """Pivot ``basis`` / ``inv`` (in place) to optimality; ``(code, pivots)``, x and u filled.

    Codes: 0 optimal (certified), 1 pivot limit, 2 infeasible (no pivot in a negative row),
    3 singular basis, 4 the final basis is not dual feasible.
    """
    N = Ws.shape[1]
    alpha = np.empty(N)
    reduced = np.empty(N)
    pivots = 0
    while True:
        size = 0.0
        for i in range(6):
            acc = 0.0
            for j in range(6):
                acc += inv[i, j] * z[j]
            x[i] = acc
            size += abs(acc)
        for j in range(6):
            acc = 0.0
            for i in range(6):
                acc += inv[i, j]
            u[j] = acc
        threshold = -X_TOL * max(size, 1e-300)
        r = -1
        bland = pivots >= bland_after
        for i in range(6):
            if x[i] < threshold:
                if r < 0 or (basis[i] < basis[r] if bland else x[i] < x[r]):
                    r = i
        if r < 0:
            if not fresh:  # re-invert once and look again before claiming optimality
                fresh = True
                if not _invert_basis(Ws, basis, inv):
                    return SINGULAR, pivots
                continue
            top = -np.inf
            for k in range(N):
                acc = 0.0
                for i in range(6):
                    acc += u[i] * Ws[i, k]
                if acc > top:
                    top = acc
            return (OPTIMAL if top <= 1.0 + FEAS_TOL else NOT_DUAL_FEASIBLE), pivots
        if pivots >= max_pivots:
            return PIVOT_LIMIT, pivots
        amax = 0.0
        for k in range(N):
            a_k, d_k = 0.0, 0.0
            for i in range(6):
                a_k += inv[r, i] * Ws[i, k]
                d_k += u[i] * Ws[i, k]
            alpha[k] = a_k
            reduced[k] = d_k
        for i in range(6):
            alpha[basis[i]] = 0.0  # basic columns: exactly 0 (and 1 at r, never a candidate)
        for k in range(N):
            if abs(alpha[k]) > amax:
                amax = abs(alpha[k])
        limit = -PIVOT_TOL * amax
        smin = np.inf
        for k in range(N):
            if alpha[k] < limit:
                step = max(1.0 - reduced[k], 0.0) / -alpha[k]
                if step < smin:
                    smin = step
        if smin == np.inf:
            return INFEASIBLE, pivots
        q = -1
        for k in range(N):
            if alpha[k] < limit:
                step = max(1.0 - reduced[k], 0.0) / -alpha[k]
                if step <= smin + RATIO_TIE:
                    if q < 0:
                        q = k
                        if bland:
                            break  # the smallest index among the ties
                    elif alpha[k] < alpha[q]:
                        q = k
        col = np.empty(6)
        for i in range(6):
            acc = 0.0
            for j in range(6):
                acc += inv[i, j] * Ws[j, q]
            col[i] = acc
        new_r = np.empty(6)
        for j in range(6):
            new_r[j] = inv[r, j] / col[r]
        for i in range(6):
            for j in range(6):
                inv[i, j] -= col[i] * new_r[j]
        for j in range(6):
            inv[r, j] = new_r[j]
        basis[r] = q
        fresh = False
        pivots += 1


_MESSAGES = {
    OPTIMAL: "", INFEASIBLE: "infeasible: the wrench is outside the primitive cone",
    SINGULAR: "singular basis after a pivot", NOT_DUAL_FEASIBLE: "final basis is not dual feasible",
}


def dual_simplex_compiled(
    Ws: np.ndarray,
    z: np.ndarray,
    basis: np.ndarray,
    inverse: np.ndarray | None = None,
    *,
    max_pivots: int = 200,
    bland_after: int = 30,
) -> SimplexResult:
    """:func:`.dual_simplex.dual_simplex` (same arguments and result), compiled."""
    Ws = np.ascontiguousarray(Ws, dtype=np.float64)  # the fast backend's already is
    B = np.array(basis, dtype=np.int64)
    inv = np.empty((6, 6))
    if inverse is None:
        if not _invert_basis(Ws, B, inv):
            nan6 = np.full(6, np.nan)
            return SimplexResult(B, np.full((6, 6), np.nan), nan6, nan6.copy(), 0, False,
                                 "singular starting basis")
    else:
        inv[:] = inverse
    x, u = np.empty(6), np.empty(6)
    code, pivots = simplex_kernel(Ws, np.ascontiguousarray(z, dtype=np.float64), B, inv,
                                  inverse is None, int(max_pivots), int(bland_after), x, u)
    if code == SINGULAR:
        nan6 = np.full(6, np.nan)
        return SimplexResult(B, np.full((6, 6), np.nan), nan6, nan6.copy(), pivots, False,
                             _MESSAGES[code])
    message = f"pivot limit {max_pivots} reached" if code == PIVOT_LIMIT else _MESSAGES[code]
    return SimplexResult(B.astype(np.intp), inv, x, u, pivots, code == OPTIMAL, message)
