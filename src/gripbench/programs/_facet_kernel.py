"""Compiled single-wrench look-up of the facet route: simplex, coefficients and forces.

:func:`facet_one` answers one wrench from a facet table in one compiled call (numba, cached
on disk), with the rules of :meth:`FacetRoute.solve_one_reference
<gripbench.programs._facet_route.FacetRoute.solve_one_reference>` (its numpy reference in
the tests): the simplex of the previous answer first (every table simplex is dual feasible,
so ``x = Ws_B^{-1} z >= 0`` certifies it), else the best face's simplices; the certified
``x`` (clipped at zero), scattered into the coefficients, and the forces ``S^T lambda`` from
the six basic columns. numba is imported here only; the facet route imports this module on
its first single solve. The kernels are compiled for C-contiguous arrays of the packed
dtypes only (explicit signatures), never again at run time.

Packed layout. Floats (:func:`pack_table`): ``[-1 / row_scale (6), inverses (P x 36),
face polar points (F x 6)]``. Integers: ``[P, F, k_max, last slot, bases (P x 6),
members (F x k_max), n_members (F)]``; the last slot is the kernel's state.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["LAST", "facet_one", "pack_table"]

LAST = 3
"""Index of the previous answer's simplex in the integer pack."""
_IHEAD = 4


def pack_table(neg_inv_scale: np.ndarray, inverses: np.ndarray, face_u: np.ndarray,
               bases: np.ndarray, members: np.ndarray,
               n_members: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pack a facet table for :func:`facet_one`: ``(floats, integers)``."""
    floats = np.concatenate((neg_inv_scale, inverses.reshape(-1), face_u.reshape(-1)))
    head = [len(inverses), len(face_u), members.shape[1], 0]
    ints = np.concatenate((head, bases.reshape(-1), members.reshape(-1),
                           n_members.reshape(-1))).astype(np.int64)
    return np.ascontiguousarray(floats, dtype=np.float64), ints


@njit("void(f8[::1], i8, f8[::1], f8[::1])", cache=True)
def _solve_simplex(floats: np.ndarray, slot: int, z: np.ndarray, x: np.ndarray) -> None:
    """``x = Ws_B^{-1} z`` for simplex ``slot``."""
    base = 6 + 36 * slot
    for i in range(6):
        acc = 0.0
        for j in range(6):
            acc += floats[base + 6 * i + j] * z[j]
        x[i] = acc


@njit("UniTuple(f8, 2)(f8[::1])", cache=True)
def _low_and_size(x: np.ndarray) -> tuple[float, float]:
    low, size = x[0], 0.0
    for v in x:
        if v < low:
            low = v
        size += abs(v)
    return low, size


@njit("f8(f8[::1], f8[::1], i8[::1], f8[:, ::1], f8, f8[::1])", cache=True)
def facet_one(w: np.ndarray, floats: np.ndarray, ints: np.ndarray, S_T: np.ndarray,
              x_tol: float, out: np.ndarray) -> float:
    """Answer one wrench ``w`` (6,); return the polar value, NaN when no simplex certifies.

    ``out`` (N + 4m,) receives the coefficients (N,) and the forces (4m,) of the answer;
    ``S_T`` (N, 4m) maps coefficients to forces.
    """
    P, F, k_max = ints[0], ints[1], ints[2]
    z = np.empty(6)
    for k in range(6):
        z[k] = w[k] * floats[k]
    x = np.empty(6)
    slot = ints[LAST]
    _solve_simplex(floats, slot, z, x)
    low, size = _low_and_size(x)
    if low < -x_tol * size:  # the previous simplex does not hold z: the best face's
        face_base = 6 + 36 * P
        face, best_value = 0, -math.inf
        for f in range(F):
            acc = 0.0
            for k in range(6):
                acc += floats[face_base + 6 * f + k] * z[k]
            if acc > best_value:
                face, best_value = f, acc
        members = _IHEAD + 6 * P
        counts = members + F * k_max
        slot = ints[members + face * k_max]
        _solve_simplex(floats, slot, z, x)
        low, size = _low_and_size(x)
        if low < -x_tol * max(size, 1e-300):
            best_slot, best_score = -1, -math.inf
            y = np.empty(6)
            for c in range(1, ints[counts + face]):
                cand = ints[members + face * k_max + c]
                _solve_simplex(floats, cand, z, y)
                lo, sz = _low_and_size(y)
                s = lo / max(sz, 1e-300)
                if s > best_score:
                    best_slot, best_score = cand, s
            if best_slot < 0 or best_score < -x_tol:
                return math.nan
            slot = best_slot
            _solve_simplex(floats, slot, z, x)
        ints[LAST] = slot
    n_prim, width = S_T.shape
    for j in range(n_prim + width):
        out[j] = 0.0
    value = 0.0
    bases = _IHEAD + 6 * slot
    for k in range(6):
        v = max(x[k], 0.0)  # certified to -x_tol: clip the round-off
        col = ints[bases + k]
        out[col] = v
        value += v
        for j in range(width):
            out[n_prim + j] += v * S_T[col, j]
    return value
