"""The lane-free kernel's algebra: products, cone operations and a Cholesky factor.

The helpers of :func:`.ipm_single.single_kernel`, inlined into it when it compiles: the
same operations as :mod:`.lane_algebra` for one wrench. A vector holds one wrench's
variables flat, ``(cones, orthant)``: the ``q`` cones of dimension ``d`` cone-major (entry
``j * d + i`` is component ``i`` of cone ``j``), then the ``p`` orthant entries
(:class:`.conic_form.ConeSplit`); the equilibrium rows are flat over the same variables
(r, q * d + p). So products, dot products and updates are one loop over all variables, and
only the cone operations treat the two parts apart: an orthant entry's scaling is a
diagonal, its Jordan product the entrywise one, its line search a ratio.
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
           "max_step", "mul_a", "mul_at"]

inline = njit(**KERNEL_FLAGS, inline="always")


@inline
def dot(x: np.ndarray, y: np.ndarray) -> float:
    """``x^T y`` of two flat vectors."""
    acc = 0.0
    for e in range(x.shape[0]):
        acc += x[e] * y[e]
    return acc


@inline
def cone_det(x: np.ndarray, j: int, d: int) -> float:
    """``x_0^2 - ||x_1||^2`` of cone ``j`` of the flat vector ``x``, as a product."""
    base = j * d
    nrm = 0.0
    for i in range(1, d):
        nrm += x[base + i] * x[base + i]
    s = math.sqrt(nrm)
    return (x[base] - s) * (x[base] + s)


@inline
def apply_w(out: np.ndarray, a: np.ndarray, z: np.ndarray, scale: np.ndarray,
            d: int) -> None:
    """``out = scale (2 a (a^T z) - J z)`` per cone: W, W^-1 or W^-2.

    The orthant entries: ``out = a z`` (``a`` holds their diagonal scaling there).
    """
    q = scale.shape[0]
    for j in range(q):
        base = j * d
        t = 0.0
        for i in range(d):
            t += a[base + i] * z[base + i]
        out[base] = scale[j] * (2.0 * t * a[base] - z[base])
        for i in range(1, d):
            out[base + i] = scale[j] * (2.0 * t * a[base + i] + z[base + i])
    for e in range(q * d, out.shape[0]):
        out[e] = a[e] * z[e]


@inline
def mul_at(out: np.ndarray, A: np.ndarray, y: np.ndarray) -> None:
    """``out = A^T y`` for the flat rows ``A`` (r, q * d + p) and flat ``out``."""
    for e in range(A.shape[1]):
        out[e] = A[0, e] * y[0]
    for k in range(1, A.shape[0]):
        yk = y[k]
        for e in range(A.shape[1]):
            out[e] += A[k, e] * yk


@inline
def mul_a(out: np.ndarray, A: np.ndarray, x: np.ndarray) -> None:
    """``out = A x`` for the flat rows ``A`` (r, q * d + p) and flat ``x``."""
    for k in range(A.shape[0]):
        acc = 0.0
        for e in range(A.shape[1]):
            acc += A[k, e] * x[e]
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
def max_step(F: np.ndarray, P: np.ndarray, dirn: int, d: int) -> float:
    """Return the largest ``t`` keeping ``lam + t F[dirn]`` in every cone (inf: none).

    ECOS's line search, as :func:`.lane_algebra.max_step`; an orthant entry holds while
    ``lam + t dirn >= 0``.
    """
    q = P.shape[1]
    top = -np.inf
    for j in range(q):
        base = j * d
        prod = F[V_LB, base] * F[dirn, base]
        for i in range(1, d):
            prod -= F[V_LB, base + i] * F[dirn, base + i]
        f = (prod + F[dirn, base]) * P[P_LBD, j]
        nrm = 0.0
        for i in range(1, d):
            e = F[dirn, base + i] - f * F[V_LB, base + i]
            nrm += e * e
        top = max(top, (math.sqrt(nrm) - prod) / P[P_LN, j])
    for e in range(q * d, F.shape[1]):
        top = max(top, -F[dirn, e] / F[V_LAM, e])
    return 1.0 / top if top > 0.0 else np.inf


@inline
def jordan(out: np.ndarray, a: np.ndarray, b: np.ndarray, q: int, d: int) -> None:
    """``out = a o b`` per cone (the Jordan product), entrywise on the orthant entries."""
    for j in range(q):
        base = j * d
        acc = 0.0
        for i in range(d):
            acc += a[base + i] * b[base + i]
        for i in range(1, d):
            out[base + i] = a[base] * b[base + i] + b[base] * a[base + i]
        out[base] = acc
    for e in range(q * d, out.shape[0]):
        out[e] = a[e] * b[e]


@inline
def into_cone(x: np.ndarray, q: int, d: int) -> None:
    """Shift every cone of ``x`` along ``e`` into its interior where it is not.

    An orthant entry that is not positive becomes 1.
    """
    for j in range(q):
        base = j * d
        nrm = 0.0
        for i in range(1, d):
            nrm += x[base + i] * x[base + i]
        gap = math.sqrt(nrm) - x[base]
        if gap >= 0.0:
            x[base] += 1.0 + gap
    for e in range(q * d, x.shape[0]):
        if x[e] <= 0.0:  # pushed into the orthant along e
            x[e] = 1.0
