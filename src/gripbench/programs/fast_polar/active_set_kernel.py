"""The active-set route's pass over the wrenches its pool missed, compiled (numba).

:func:`serve_misses` runs the loop of :meth:`ActiveSetRoute.solve_reference
<gripbench.programs.fast_polar.active_set_route.ActiveSetRoute.solve_reference>` (the numpy
reference in the tests) in one compiled call: for each missed wrench, in order, the pool
bases tied for the largest ``z^T u`` (one with ``x >= 0`` certifies it), else the dual
simplex (:func:`.simplex_kernel.simplex_kernel`) from the best of them; a new optimal
basis joins the pool and is tried at once on every later miss. It stops at the first wrench
whose simplex fails and returns its position, so that the caller runs the HiGHS fallback
for it (which may add a basis to the pool) and calls it again for the rest: the order of
events is the reference's.

numba is imported here only (explicit signatures, cached on disk).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from gripbench.kernel_cache import before_compile
from gripbench.programs.fast_polar.dual_simplex import X_TOL
from gripbench.programs.fast_polar.simplex_kernel import OPTIMAL, simplex_kernel

before_compile(__file__)  # one line on stderr if numba is about to compile this module

__all__ = ["serve_misses"]


@njit("f8(f8[:, ::1], f8[::1], f8[::1])", cache=True)
def _basic_values(inv: np.ndarray, z: np.ndarray, x: np.ndarray) -> float:
    """``x = inv z``; return the score ``min(x) / max(||x||_1, 1e-300)``."""
    low, size = np.inf, 0.0
    for i in range(6):
        acc = 0.0
        for j in range(6):
            acc += inv[i, j] * z[j]
        x[i] = acc
        if acc < low:
            low = acc
        size += abs(acc)
    return low / max(size, 1e-300)


@njit("i8(i8[:, ::1], i8[:, ::1], f8[:, :, ::1], f8[:, ::1], i8[::1], i8[::1], f8[:, ::1], "
      "f8[::1])", cache=True)
def _add(pool_bases: np.ndarray, pool_keys: np.ndarray, pool_inv: np.ndarray,
         pool_u: np.ndarray, state: np.ndarray, basis: np.ndarray, inv: np.ndarray,
         u: np.ndarray) -> int:
    """Add a basis to the pool (if new and there is room); its slot, or -1 (the pool's add).

    ``pool_keys`` holds each pool basis sorted (the pool's identity of a basis).
    """
    size = state[0]
    key = np.sort(basis)
    for k in range(size):
        same = True
        for i in range(6):
            if pool_keys[k, i] != key[i]:
                same = False
                break
        if same:
            return k
    if size >= pool_bases.shape[0]:
        return -1
    pool_bases[size, :] = basis
    pool_keys[size, :] = key
    pool_inv[size, :, :] = inv
    pool_u[size, :] = u
    state[0] = size + 1
    return size


@njit("i8(f8[:, ::1], f8[:, ::1], i8[::1], i8, b1[::1], f8[:, ::1], i8[:, ::1], f8[:, ::1], "
      "i1[::1], i8[::1], i8[:, ::1], i8[:, ::1], f8[:, :, ::1], f8[:, ::1], i8[::1], i8, i8, "
      "f8, i1)",
      cache=True)
def serve_misses(Ws: np.ndarray, Zs: np.ndarray, misses: np.ndarray, start: int,
                 ok: np.ndarray, X: np.ndarray, bases: np.ndarray, U: np.ndarray,
                 code: np.ndarray, pivots: np.ndarray, pool_bases: np.ndarray,
                 pool_keys: np.ndarray, pool_inv: np.ndarray, pool_u: np.ndarray, state: np.ndarray,
                 max_pivots: int, bland_after: int, tie_tol: float, pivot_code: int) -> int:
    """Serve ``misses[start:]`` in order (in place); return the position of a failed one.

    ``state[0]`` is the pool's size, ``pool_keys`` its bases sorted. Returns
    ``len(misses)`` when every miss was served, else the position ``p`` of the first whose
    simplex failed (``pivots[misses[p]]`` holds its pivots; the caller falls back for it
    and resumes at ``p + 1``).
    """
    n_miss = misses.size
    x = np.empty(6)
    best_x = np.empty(6)
    u = np.empty(6)
    inv = np.empty((6, 6))
    basis = np.empty(6, dtype=np.int64)
    for pos in range(start, n_miss):
        i = misses[pos]
        if ok[i]:  # certified meanwhile by a basis found for an earlier wrench
            continue
        size = state[0]
        if size == 0:
            pivots[i] = 0
            return pos
        z = Zs[i]
        # the pool's ties for the largest z^T u (they share one vertex u)
        top, first = -np.inf, 0
        for k in range(size):
            acc = 0.0
            for j in range(6):
                acc += pool_u[k, j] * z[j]
            if acc > top:
                top, first = acc, k
        limit = top - tie_tol * max(abs(top), 1e-300)
        chosen, best_score = -1, -np.inf
        for k in range(size):
            acc = 0.0
            for j in range(6):
                acc += pool_u[k, j] * z[j]
            if acc >= limit:
                s = _basic_values(pool_inv[k], z, x)
                if s > best_score:
                    chosen, best_score = k, s
                    best_x[:] = x
        found = -1
        if best_score >= -X_TOL:
            found = chosen
            X[i, :] = best_x
            bases[i, :] = pool_bases[chosen]
            U[i, :] = pool_u[chosen]
            ok[i] = True
        else:
            basis[:] = pool_bases[first]
            inv[:, :] = pool_inv[first]
            status, n_piv = simplex_kernel(Ws, z, basis, inv, False, max_pivots, bland_after,
                                           x, u)
            pivots[i] = n_piv
            if status != OPTIMAL:
                return pos
            X[i, :] = x
            bases[i, :] = basis
            U[i, :] = u
            ok[i] = True
            code[i] = pivot_code
            found = _add(pool_bases, pool_keys, pool_inv, pool_u, state, basis, inv, u)
        if found < 0:
            continue
        # try the basis at once on the later misses
        fb, fi, fu = pool_bases[found], pool_inv[found], pool_u[found]
        for later in range(pos + 1, n_miss):
            j = misses[later]
            if ok[j]:
                continue
            if _basic_values(fi, Zs[j], x) >= -X_TOL:
                X[j, :] = x
                bases[j, :] = fb
                U[j, :] = fu
                ok[j] = True
    return n_miss
