"""The lane-free kernel's algebra: products, cone operations and a Cholesky factor.

The helpers of :func:`.ipm_single.single_kernel`, inlined into it when it compiles: the
same operations as :mod:`.lane_algebra` for one wrench, on cone vectors (q, d) with the
cone entries innermost and the equilibrium rows flattened over the cones (r, q * d).

Orthant entries live in their own work array ``X`` (rows, p) with the rows of ``V``. The
orthant helpers (``orth_*``) take ``X`` and row numbers, not views of its rows: each view a
compiled function makes costs reference-count updates, which cost more than the work.
The products with the equilibrium rows (:func:`mul_a`, :func:`mul_at`) take both parts.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from gripbench.programs.socp_batch.ipm_layout import (
    KERNEL_FLAGS,
    P_LBD,
    P_LN,
    V_LAM,
    V_LB,
)

__all__ = ["apply_w", "chol_solve", "cholesky", "cone_det", "dot", "into_cone", "jordan",
           "max_step", "mul_a", "mul_at", "orth_axpy", "orth_dot", "orth_mul"]

inline = njit(**KERNEL_FLAGS, inline="always")


@inline
def dot(x: np.ndarray, y: np.ndarray) -> float:
    """``x^T y`` of two flat vectors."""
    acc = 0.0
    for e in range(x.shape[0]):
        acc += x[e] * y[e]
    return acc


@inline
def cone_det(x: np.ndarray, j: int) -> float:
    """``x_0^2 - ||x_1||^2`` of cone ``j`` of ``x`` (q, d), as a product."""
    nrm = 0.0
    for i in range(1, x.shape[1]):
        nrm += x[j, i] * x[j, i]
    s = math.sqrt(nrm)
    return (x[j, 0] - s) * (x[j, 0] + s)


@inline
def apply_w(out: np.ndarray, a: np.ndarray, z: np.ndarray, scale: np.ndarray) -> None:
    """``out = scale (2 a (a^T z) - J z)`` per cone: W, W^-1 or W^-2."""
    for j in range(a.shape[0]):
        t = 0.0
        for i in range(a.shape[1]):
            t += a[j, i] * z[j, i]
        out[j, 0] = scale[j] * (2.0 * t * a[j, 0] - z[j, 0])
        for i in range(1, a.shape[1]):
            out[j, i] = scale[j] * (2.0 * t * a[j, i] + z[j, i])


@inline
def orth_mul(X: np.ndarray, out: int, a: int, z: int) -> None:
    """``X[out] = X[a] X[z]`` entrywise: an orthant entry's W, W^-1 or W^-2 (``X[a]``)."""
    for e in range(X.shape[1]):
        X[out, e] = X[a, e] * X[z, e]


@inline
def orth_dot(X: np.ndarray, a: int, b: int) -> float:
    """``X[a]^T X[b]``."""
    acc = 0.0
    for e in range(X.shape[1]):
        acc += X[a, e] * X[b, e]
    return acc


@inline
def orth_axpy(X: np.ndarray, out: int, alpha: float, a: int) -> None:
    """``X[out] += alpha X[a]``."""
    for e in range(X.shape[1]):
        X[out, e] += alpha * X[a, e]


@inline
def mul_at(out: np.ndarray, X: np.ndarray, xout: int, A: np.ndarray, Ao: np.ndarray,
           y: np.ndarray) -> None:
    """``(out, X[xout]) = A^T y``.

    ``A`` (r, q * d) are the cones' rows (``out`` flat), ``Ao`` (r, p) the orthant entries'.
    """
    for e in range(A.shape[1]):
        out[e] = A[0, e] * y[0]
    for k in range(1, A.shape[0]):
        yk = y[k]
        for e in range(A.shape[1]):
            out[e] += A[k, e] * yk
    for e in range(Ao.shape[1]):
        X[xout, e] = Ao[0, e] * y[0]
    for k in range(1, Ao.shape[0]):
        yk = y[k]
        for e in range(Ao.shape[1]):
            X[xout, e] += Ao[k, e] * yk


@inline
def mul_a(out: np.ndarray, A: np.ndarray, x: np.ndarray, Ao: np.ndarray, X: np.ndarray,
          xrow: int) -> None:
    """``out = A x + Ao X[xrow]``.

    ``A`` (r, q * d) are the cones' rows (``x`` flat), ``Ao`` (r, p) the orthant entries'.
    """
    for k in range(A.shape[0]):
        acc = 0.0
        for e in range(A.shape[1]):
            acc += A[k, e] * x[e]
        for e in range(Ao.shape[1]):
            acc += Ao[k, e] * X[xrow, e]
        out[k] = acc


@inline
def cholesky(M: np.ndarray, L: np.ndarray, shift: float) -> bool:
    """Factor ``M + shift * max(diag M) I`` into ``L``; whether every pivot was positive.

    The diagonal of ``L`` holds the factor's inverse diagonal (see :func:`chol_solve`).
    """
    r = M.shape[0]
    top = 0.0
    for k in range(r):
        top = max(top, M[k, k])
    ok = True
    for k in range(r):
        acc = M[k, k] + shift * top
        for i in range(k):
            acc -= L[k, i] * L[k, i]
        if not acc > 0.0:
            ok = False
            acc = 1.0
        inv = 1.0 / math.sqrt(acc)
        L[k, k] = inv
        for m in range(k + 1, r):
            acc2 = M[m, k]
            for i in range(k):
                acc2 -= L[m, i] * L[k, i]
            L[m, k] = acc2 * inv
    return ok


@inline
def chol_solve(L: np.ndarray, out: np.ndarray, rhs: np.ndarray) -> None:
    """``out = M^-1 rhs`` from the factor of :func:`cholesky` (inverse diagonal)."""
    r = L.shape[0]
    for k in range(r):
        acc = rhs[k]
        for i in range(k):
            acc -= L[k, i] * out[i]
        out[k] = acc * L[k, k]
    for k in range(r - 1, -1, -1):
        acc = out[k]
        for i in range(k + 1, r):
            acc -= L[i, k] * out[i]
        out[k] = acc * L[k, k]


@inline
def max_step(V: np.ndarray, X: np.ndarray, P: np.ndarray, dirn: int) -> float:
    """Return the largest ``t`` keeping ``lam + t V[dirn]`` in every cone (inf: none).

    ECOS's line search, as :func:`.lane_algebra.max_step`.
    """
    d = V.shape[2]
    top = -np.inf
    for j in range(V.shape[1]):
        prod = V[V_LB, j, 0] * V[dirn, j, 0]
        for i in range(1, d):
            prod -= V[V_LB, j, i] * V[dirn, j, i]
        f = (prod + V[dirn, j, 0]) * P[P_LBD, j]
        nrm = 0.0
        for i in range(1, d):
            e = V[dirn, j, i] - f * V[V_LB, j, i]
            nrm += e * e
        top = max(top, (math.sqrt(nrm) - prod) / P[P_LN, j])
    for e in range(X.shape[1]):  # orthant entries: lam + t dirn >= 0
        top = max(top, -X[dirn, e] / X[V_LAM, e])
    return 1.0 / top if top > 0.0 else np.inf


@inline
def jordan(out: np.ndarray, a: np.ndarray, b: np.ndarray) -> None:
    """``out = a o b`` per cone (the Jordan product)."""
    for j in range(a.shape[0]):
        acc = 0.0
        for i in range(a.shape[1]):
            acc += a[j, i] * b[j, i]
        for i in range(1, a.shape[1]):
            out[j, i] = a[j, 0] * b[j, i] + b[j, 0] * a[j, i]
        out[j, 0] = acc



@inline
def into_cone(x: np.ndarray) -> None:
    """Shift every cone of ``x`` (q, d) along ``e`` into its interior where it is not."""
    for j in range(x.shape[0]):
        nrm = 0.0
        for i in range(1, x.shape[1]):
            nrm += x[j, i] * x[j, i]
        gap = math.sqrt(nrm) - x[j, 0]
        if gap >= 0.0:
            x[j, 0] += 1.0 + gap

