"""The lane kernel's algebra: products, cone operations and a Cholesky factor, per lane.

The helpers of :func:`.ipm_kernel.hsde_kernel`, inlined into it when it compiles. Every
work array has a last axis of lanes (one wrench each) and every innermost loop runs over
it; the helpers take the work arrays and row numbers (:mod:`.ipm_layout`), not one array
per vector: each array a compiled call passes costs reference-count updates. A cone
``x = (x_0, x_1)`` is ``x_0 >= ||x_1||``; ``J = diag(1, -1, ..., -1)``.

Orthant entries. The helpers that act on a whole vector take the orthant work array ``X``
(rows, p, lanes) beside ``V`` and do the orthant part of the same operation: there it is
entrywise (a scaling is a diagonal, the Jordan product the entrywise product, the line
search a ratio), with no norms and no padding.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from gripbench.programs.socp_batch.ipm_layout import (
    KERNEL_FLAGS,
    P_LBD,
    P_LN,
    P_PT,
    S_A2,
    S_OK,
    S_T,
    S_T2S,
    V_LAM,
    V_LB,
)

__all__ = ["apply_w", "axpy", "chol_solve", "cholesky", "cone_det", "jordan", "max_step", "mul_a",
           "mul_at", "rdot", "vdot"]

inline = njit(**KERNEL_FLAGS, inline="always")
"""The helpers: inlined into the kernel, which is then one function. Measured: with calls
between separately compiled helpers, the kernel loaded from the cache ran about 1.5x slower
than right after its compilation; inlined, both run alike."""


@inline
def vdot(V: np.ndarray, X: np.ndarray, S: np.ndarray, out: int, a: int, b: int) -> None:
    """``S[out] = V[a]^T V[b] + X[a]^T X[b]`` per lane."""
    nl = S.shape[1]
    S[out] = 0.0
    for j in range(V.shape[1]):
        for i in range(V.shape[2]):
            for n in range(nl):
                S[out, n] += V[a, j, i, n] * V[b, j, i, n]
    for i in range(X.shape[1]):
        for n in range(nl):
            S[out, n] += X[a, i, n] * X[b, i, n]


@inline
def axpy(V: np.ndarray, X: np.ndarray, S: np.ndarray, out: int, scale: int, z: int) -> None:
    """``V[out] += S[scale] V[z]`` and ``X[out] += S[scale] X[z]``, per lane."""
    nl = S.shape[1]
    for j in range(V.shape[1]):
        for i in range(V.shape[2]):
            for n in range(nl):
                V[out, j, i, n] += S[scale, n] * V[z, j, i, n]
    for i in range(X.shape[1]):
        for n in range(nl):
            X[out, i, n] += S[scale, n] * X[z, i, n]


@inline
def rdot(R: np.ndarray, S: np.ndarray, out: int, a: int, b: int) -> None:
    """``S[out] = R[a]^T R[b]`` per lane."""
    nl = S.shape[1]
    S[out] = 0.0
    for k in range(R.shape[1]):
        for n in range(nl):
            S[out, n] += R[a, k, n] * R[b, k, n]


@inline
def cone_det(V: np.ndarray, P: np.ndarray, a: int, j: int) -> None:
    """``P[P_PT, j] = x_0^2 - ||x_1||^2`` of cone ``j`` of ``V[a]``, as a product."""
    nl = P.shape[2]
    for n in range(nl):
        P[P_PT, j, n] = 0.0
    for i in range(1, V.shape[2]):
        for n in range(nl):
            P[P_PT, j, n] += V[a, j, i, n] * V[a, j, i, n]
    for n in range(nl):
        s = math.sqrt(P[P_PT, j, n])
        P[P_PT, j, n] = (V[a, j, 0, n] - s) * (V[a, j, 0, n] + s)


@inline
def apply_w(V: np.ndarray, X: np.ndarray, P: np.ndarray, out: int, a: int, z: int,
            scale: int) -> None:
    """``V[out] = P[scale] (2 V[a] (V[a]^T V[z]) - J V[z])`` per cone: W, W^-1 or W^-2.

    The orthant entries: ``X[out] = X[a] X[z]`` (``X[a]`` holds the diagonal scaling).
    """
    nl = P.shape[2]
    d = V.shape[2]
    for i in range(X.shape[1]):
        for n in range(nl):
            X[out, i, n] = X[a, i, n] * X[z, i, n]
    for j in range(V.shape[1]):
        for n in range(nl):
            P[P_PT, j, n] = 0.0
        for i in range(d):
            for n in range(nl):
                P[P_PT, j, n] += V[a, j, i, n] * V[z, j, i, n]
        for n in range(nl):
            V[out, j, 0, n] = P[scale, j, n] * (2.0 * P[P_PT, j, n] * V[a, j, 0, n]
                                                 - V[z, j, 0, n])
        for i in range(1, d):
            for n in range(nl):
                V[out, j, i, n] = P[scale, j, n] * (2.0 * P[P_PT, j, n] * V[a, j, i, n]
                                                     + V[z, j, i, n])


@inline
def mul_at(V: np.ndarray, X: np.ndarray, R: np.ndarray, A3: np.ndarray, Ao: np.ndarray,
           out: int, y: int) -> None:
    """``V[out], X[out] = A^T R[y]`` (the cones' rows ``A3``, the orthant's ``Ao``)."""
    nl = V.shape[3]
    q, d = V.shape[1], V.shape[2]
    for i in range(X.shape[1]):
        for n in range(nl):
            X[out, i, n] = Ao[0, i] * R[y, 0, n]
        for k in range(1, Ao.shape[0]):
            a = Ao[k, i]
            for n in range(nl):
                X[out, i, n] += a * R[y, k, n]
    for j in range(q):
        for i in range(d):
            for n in range(nl):
                V[out, j, i, n] = A3[0, j, i] * R[y, 0, n]
    for k in range(1, A3.shape[0]):
        for j in range(q):
            for i in range(d):
                a = A3[k, j, i]
                for n in range(nl):
                    V[out, j, i, n] += a * R[y, k, n]


@inline
def mul_a(R: np.ndarray, V: np.ndarray, X: np.ndarray, A3: np.ndarray, Ao: np.ndarray,
          out: int, x: int) -> None:
    """``R[out] = A (V[x], X[x])`` (the cones' rows ``A3``, the orthant's ``Ao``)."""
    nl = R.shape[2]
    for k in range(A3.shape[0]):
        for n in range(nl):
            R[out, k, n] = 0.0
        for i in range(X.shape[1]):
            a = Ao[k, i]
            for n in range(nl):
                R[out, k, n] += a * X[x, i, n]
        for j in range(V.shape[1]):
            for i in range(V.shape[2]):
                a = A3[k, j, i]
                for n in range(nl):
                    R[out, k, n] += a * V[x, j, i, n]


@inline
def cholesky(M: np.ndarray, L: np.ndarray, S: np.ndarray, shift: float) -> None:
    """Factor ``M + shift * max(diag M) I`` into ``L`` in the lanes where ``S[S_OK]`` is 0.

    Sets ``S[S_OK]`` to 1 where the factor exists (every pivot positive). The diagonal of
    ``L`` holds the factor's inverse diagonal (see :func:`chol_solve`).
    """
    nl = S.shape[1]
    r = M.shape[0]
    for n in range(nl):
        S[S_T, n] = 0.0
    for k in range(r):
        for n in range(nl):
            S[S_T, n] = max(S[S_T, n], M[k, k, n])
    for n in range(nl):
        S[S_T2S, n] = 1.0  # factor found so far
    for k in range(r):
        for n in range(nl):
            acc = M[k, k, n] + shift * S[S_T, n]
            for i in range(k):
                acc -= L[k, i, n] * L[k, i, n]
            if not acc > 0.0:
                S[S_T2S, n] = 0.0
                acc = 1.0
            S[S_A2, n] = 1.0 / math.sqrt(acc)
        for n in range(nl):
            if S[S_OK, n] == 0.0:
                L[k, k, n] = S[S_A2, n]
        for m in range(k + 1, r):
            for n in range(nl):
                acc2 = M[m, k, n]
                for i in range(k):
                    acc2 -= L[m, i, n] * L[k, i, n]
                if S[S_OK, n] == 0.0:
                    L[m, k, n] = acc2 * S[S_A2, n]
    for n in range(nl):
        if S[S_OK, n] == 0.0:
            S[S_OK, n] = S[S_T2S, n]


@inline
def chol_solve(L: np.ndarray, R: np.ndarray, out: int, rhs: int) -> None:
    """``R[out] = M^-1 R[rhs]`` from the factor of :func:`cholesky` (inverse diagonal)."""
    nl = L.shape[2]
    r = L.shape[0]
    for k in range(r):
        for n in range(nl):
            R[out, k, n] = R[rhs, k, n]
        for i in range(k):
            for n in range(nl):
                R[out, k, n] -= L[k, i, n] * R[out, i, n]
        for n in range(nl):
            R[out, k, n] *= L[k, k, n]
    for k in range(r - 1, -1, -1):
        for i in range(k + 1, r):
            for n in range(nl):
                R[out, k, n] -= L[i, k, n] * R[out, i, n]
        for n in range(nl):
            R[out, k, n] *= L[k, k, n]


@inline
def max_step(V: np.ndarray, X: np.ndarray, P: np.ndarray, S: np.ndarray, out: int,
             dirn: int) -> None:
    """``S[out]``: the largest ``t`` with ``lam + t V[dirn]`` in every cone (inf if none).

    The line search of ECOS: with ``rho = P(lam^-1/2) dirn``, cone ``j`` holds while
    ``1 + t (rho_0 - ||rho_1||) >= 0``.
    """
    nl = S.shape[1]
    d = V.shape[2]
    for n in range(nl):
        S[S_T, n] = -np.inf
    for j in range(V.shape[1]):
        for n in range(nl):
            prod = V[V_LB, j, 0, n] * V[dirn, j, 0, n]
            for i in range(1, d):
                prod -= V[V_LB, j, i, n] * V[dirn, j, i, n]
            f = (prod + V[dirn, j, 0, n]) * P[P_LBD, j, n]
            nrm = 0.0
            for i in range(1, d):
                e = V[dirn, j, i, n] - f * V[V_LB, j, i, n]
                nrm += e * e
            S[S_T, n] = max(S[S_T, n], (math.sqrt(nrm) - prod) / P[P_LN, j, n])
    for i in range(X.shape[1]):  # orthant entries: lam + t dirn >= 0
        for n in range(nl):
            S[S_T, n] = max(S[S_T, n], -X[dirn, i, n] / X[V_LAM, i, n])
    for n in range(nl):
        S[out, n] = 1.0 / S[S_T, n] if S[S_T, n] > 0.0 else np.inf


@inline
def jordan(V: np.ndarray, X: np.ndarray, out: int, a: int, b: int) -> None:
    """``V[out] = V[a] o V[b]`` per cone (the Jordan product), ``X[out] = X[a] X[b]``."""
    nl = V.shape[3]
    d = V.shape[2]
    for i in range(X.shape[1]):
        for n in range(nl):
            X[out, i, n] = X[a, i, n] * X[b, i, n]
    for j in range(V.shape[1]):
        for i in range(1, d):
            for n in range(nl):
                V[out, j, i, n] = V[a, j, 0, n] * V[b, j, i, n] + V[b, j, 0, n] * V[a, j, i, n]
        for n in range(nl):
            acc = 0.0
            for i in range(d):
                acc += V[a, j, i, n] * V[b, j, i, n]
            V[out, j, 0, n] = acc

