"""The facet route's look-up, compiled: simplex, coefficients and forces.

:func:`facet_one` answers one wrench from a facet table in one compiled call (numba, cached
on disk), and :func:`facet_chain` tries the previous answer's simplex on a batch, with the
rule of
:meth:`FacetRoute.solve_one <gripbench.programs.fast_polar.facet_route.FacetRoute.solve_one>` (its
numpy reference in the tests): the simplex of the previous answer first (every table
simplex is dual feasible, so ``x = Ws_B^{-1} z >= 0`` certifies it; along a trajectory it
usually holds the next wrench too), else the simplices of the face that a walk over the
edges of ``Q*`` reaches from the previous answer's face (:mod:`.polar_facets`), else the
best face's by scoring them all. :func:`facet_one` then
scatters the certified ``x`` (clipped at zero) into the coefficients and takes the forces
``S^T lambda`` from the six basic columns. numba is imported here only; the facet route
imports this module on its first solve. The kernels are compiled for C-contiguous arrays
of the packed dtypes only (explicit signatures), never again at run time.

The table comes packed by :meth:`FacetTable.pack
<gripbench.programs.fast_polar.polar_facets.FacetTable.pack>`; the last slot in it is the kernels'
state.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from gripbench.kernel_cache import before_compile
from gripbench.programs.fast_polar.polar_facets import PACK_HEAD as _IHEAD
from gripbench.programs.fast_polar.polar_facets import PACK_LAST as LAST

before_compile(__file__)  # one line on stderr if numba is about to compile this module

__all__ = ["LAST", "facet_chain", "facet_one"]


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


@njit("f8(f8[::1], f8[::1], i8, i8)", cache=True)
def _face_value(z: np.ndarray, floats: np.ndarray, face_base: int, face: int) -> float:
    """``z^T u_f`` of face ``face``."""
    acc = 0.0
    for k in range(6):
        acc += floats[face_base + 6 * face + k] * z[k]
    return acc


@njit("i8(f8[::1], f8[::1], i8[::1], i8)", cache=True)
def _walk(z: np.ndarray, floats: np.ndarray, ints: np.ndarray, face: int) -> int:
    """From ``face``, move to the best strictly better adjacent face until none is; return it.

    The faces are the vertices of ``Q*`` and ``z^T u`` is linear, so the walk ends at a
    maximizing face (exact arithmetic; the caller certifies or scores every face).
    """
    P, F, k_max = ints[0], ints[1], ints[2]
    face_base = 6 + 36 * P
    starts = _IHEAD + 6 * P + F * k_max + F + P
    adjacent = starts + F + 1
    value = _face_value(z, floats, face_base, face)
    for _ in range(F):  # each move is strictly uphill: at most F - 1 of them
        best, best_value = -1, value
        for e in range(ints[starts + face], ints[starts + face + 1]):
            g = ints[adjacent + e]
            v = _face_value(z, floats, face_base, g)
            if v > best_value:
                best, best_value = g, v
        if best < 0:
            break
        face, value = best, best_value
    return face


@njit("Tuple((i8, b1))(f8[::1], f8[::1], i8[::1], f8, f8[::1], i8)", cache=True)
def _certify_face(z: np.ndarray, floats: np.ndarray, ints: np.ndarray, x_tol: float,
                  x: np.ndarray, face: int) -> tuple[int, bool]:
    """Return a simplex of ``face`` whose cone holds ``z``: ``(slot, certified)``, lambda in ``x``.

    The face's first simplex, else the best scored of the others. Not certified: the slot
    is the face's first simplex (a dual-feasible start for the dual simplex).
    """
    P, F, k_max = ints[0], ints[1], ints[2]
    members = _IHEAD + 6 * P
    counts = members + F * k_max
    first = ints[members + face * k_max]
    _solve_simplex(floats, first, z, x)
    low, size = _low_and_size(x)
    if low >= -x_tol * max(size, 1e-300):
        return first, True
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
        _solve_simplex(floats, first, z, x)
        return first, False
    _solve_simplex(floats, best_slot, z, x)
    return best_slot, True


@njit("Tuple((i8, b1))(f8[::1], f8[::1], i8[::1], f8, f8[::1])", cache=True)
def _find(z: np.ndarray, floats: np.ndarray, ints: np.ndarray, x_tol: float,
          x: np.ndarray) -> tuple[int, bool]:
    """Find a table simplex whose cone holds the scaled wrench ``z``: ``(slot, certified)``.

    The previous answer's simplex first; else the face that the walk over the edges of
    ``Q*`` reaches from the previous answer's face; else (round-off, a table whose edges
    miss one) the best face by scoring all of them. ``x`` receives ``Ws_B^{-1} z`` of the
    slot returned. Not certified: the slot is the best face's first simplex (a
    dual-feasible start for the dual simplex). A certified slot is remembered.
    """
    P, F = ints[0], ints[1]
    slot = ints[LAST]
    _solve_simplex(floats, slot, z, x)
    low, size = _low_and_size(x)
    if low >= -x_tol * size:
        return slot, True
    face_of = _IHEAD + 6 * P + F * ints[2] + F
    walked = _walk(z, floats, ints, ints[face_of + slot])
    slot, certified = _certify_face(z, floats, ints, x_tol, x, walked)
    if certified:
        ints[LAST] = slot
        return slot, True
    face_base = 6 + 36 * P  # every face scored
    face, best_value = 0, -math.inf
    for f in range(F):
        acc = _face_value(z, floats, face_base, f)
        if acc > best_value:
            face, best_value = f, acc
    if face == walked:
        return slot, False
    slot, certified = _certify_face(z, floats, ints, x_tol, x, face)
    if certified:
        ints[LAST] = slot
    return slot, certified


@njit("i8(f8[:, ::1], f8[::1], i8[::1], f8, f8[:, ::1], i8[::1], b1[::1])", cache=True)
def facet_chain(Zs: np.ndarray, floats: np.ndarray, ints: np.ndarray, x_tol: float,
                X: np.ndarray, slots: np.ndarray, ok: np.ndarray) -> int:
    """Try the previous answer's simplex on each scaled wrench (rows of ``Zs``); count hits.

    Fills ``X`` and ``slots`` of the rows it certifies and ``ok``; the others need the
    face search (the caller's, with one matrix product over the faces for all of them).
    """
    slot = ints[LAST]
    x = np.empty(6)
    hits = 0
    for i in range(Zs.shape[0]):
        _solve_simplex(floats, slot, Zs[i], x)
        low, size = _low_and_size(x)
        ok[i] = low >= -x_tol * size
        if ok[i]:
            X[i, :] = x
            slots[i] = slot
            hits += 1
    return hits


@njit("f8(f8[::1], f8[::1], i8[::1], f8[:, ::1], f8, f8[::1])", cache=True)
def facet_one(w: np.ndarray, floats: np.ndarray, ints: np.ndarray, S_T: np.ndarray,
              x_tol: float, out: np.ndarray) -> float:
    """Answer one wrench ``w`` (6,); return the polar value, NaN when no simplex certifies.

    ``out`` (N + 4m,) receives the coefficients (N,) and the forces (4m,) of the answer;
    ``S_T`` (N, 4m) maps coefficients to forces.
    """
    z = np.empty(6)
    for k in range(6):
        z[k] = w[k] * floats[k]
    x = np.empty(6)
    slot, certified = _find(z, floats, ints, x_tol, x)
    if not certified:
        return math.nan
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
