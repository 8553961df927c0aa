"""The batch interior-point method of :mod:`.batch_ipm`, compiled, in lanes of wrenches.

The numpy version steps all wrenches together as array operations over the wrench axis;
each of its steps is a few dozen passes over ``(d, q, n)`` arrays, and for the small cones of
a grasp those passes, not the arithmetic, set the time. This module runs the same method
(homogeneous self-dual embedding, Nesterov-Todd scaling, Mehrotra's predictor-corrector, the
same start, step rule, iterative refinement and stopping tests) as one compiled loop.

Lanes. One wrench's iteration is a chain of small dependent operations (dot products of a
dozen entries, a 6 x 6 Cholesky factor, square roots), whose latency, not their arithmetic,
would set the time. So :data:`LANES` wrenches iterate side by side: every work array has a
last axis of :data:`LANES` entries, one per wrench, and each operation runs on all lanes at
once (the compiler turns those innermost loops into vector instructions). A lane whose wrench
stops takes the next wrench of the batch at once, so lanes stay busy while wrenches need
different numbers of steps. Lanes never mix: a breakdown (nan) stays in its lane. The
number of lanes is an argument (the last axis of every work array): a batch takes
:data:`LANES`, a single wrench one lane, which then does only its own wrench's work.

Layout. The vectors live in stacked work arrays, allocated once per batch and addressed by
the row constants below: cone vectors ``V`` (rows, q, d, LANES), per-cone scalars ``P``
(rows, q, LANES), equality-row vectors ``R`` (rows, r, LANES) and per-wrench scalars ``S``
(rows, LANES). Helpers take these arrays and row numbers, not one array per vector: each
array a compiled call passes costs reference-count updates.

numba compiles :func:`hsde_kernel` on its first call ever and caches the machine code beside
this file (``cache=True``), so later processes load it instead of compiling it again. numba is
imported only here, when the batch backend first solves.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from gripbench.kernel_cache import before_compile
from gripbench.programs.socp_batch.ipm_columns import (
    OUT_CODE,
    OUT_DRES,
    OUT_GAP,
    OUT_ITER,
    OUT_OBJ,
    OUT_PRES,
    OUT_U,
)

before_compile(__file__)  # one line on stderr if numba is about to compile this module

__all__ = ["LANES", "hsde_kernel"]

LANES = 64
"""Wrenches that iterate side by side in a batch. Each innermost loop over the lanes costs
its overhead once per cone entry and row, shared by the lanes; measured on the flask (CPU
time per wrench, solve_many of 300): 32 lanes took 0.67 of the time of 8 (soft linear, 0.69
elliptical) and 64 took 0.92 of 32 (both models; 96 no less than 64); on random grasps of
10 and 50 contacts 64 lanes took about as long as 32."""

_REG = 1e-15
_STEP = 0.99

# rows of the cone-vector work array V
_U, _S, _RD, _YS, _V, _JV, _JW, _LAM, _LB, _X2, _WC, _DX, _DS = range(13)
_DXS, _DSS, _DXS_A, _DSS_A, _T1, _T2, _T3, _DSV, _C, _S0 = range(13, 23)
_NV = 23
# rows of the per-cone scalars P: eta, 1 / eta, eta^-2, sqrt(det lam), 1 / (lam_bar_0 + 1)
_ETA, _IETA, _IE2, _LN, _LBD, _PT = range(6)
_NP = 6
# rows of the equality-row vectors R
_Y, _RP, _Y2, _DY, _RY, _EY, _Y0, _B = range(8)
_NR = 8
# rows of the per-wrench scalars S
_TAU, _KAPPA, _ETAD, _DTK, _RG, _DENOM, _DTAU, _DKAPPA, _ALPHA, _MU, _SIGMA = range(11)
_DTAU_A, _DKAPPA_A, _CU, _BY, _T, _T2S, _A2, _OK = range(11, 19)
_NS = 19

_FLAGS = {"cache": True, "nogil": True, "error_model": "numpy",
          "fastmath": {"reassoc", "contract", "nsz"}}
"""Compiled, cached; sums may be reassociated (vectorized), never assumed free of nan/inf."""
_jit = njit(**_FLAGS, inline="always")
"""The helpers: inlined into the kernel, which is then one function. Measured: with calls
between separately compiled helpers, the kernel loaded from the cache ran about 1.5x slower
than right after its compilation; inlined, both run alike."""
_kernel = njit(**_FLAGS)


@_jit
def _vdot(V: np.ndarray, S: np.ndarray, out: int, a: int, b: int) -> None:
    """``S[out] = V[a]^T V[b]`` per lane."""
    nl = S.shape[1]
    S[out] = 0.0
    for j in range(V.shape[1]):
        for i in range(V.shape[2]):
            for n in range(nl):
                S[out, n] += V[a, j, i, n] * V[b, j, i, n]


@_jit
def _rdot(R: np.ndarray, S: np.ndarray, out: int, a: int, b: int) -> None:
    """``S[out] = R[a]^T R[b]`` per lane."""
    nl = S.shape[1]
    S[out] = 0.0
    for k in range(R.shape[1]):
        for n in range(nl):
            S[out, n] += R[a, k, n] * R[b, k, n]


@_jit
def _det(V: np.ndarray, P: np.ndarray, a: int, j: int) -> None:
    """``P[_PT, j] = x_0^2 - ||x_1||^2`` of cone ``j`` of ``V[a]``, as a product."""
    nl = P.shape[2]
    for n in range(nl):
        P[_PT, j, n] = 0.0
    for i in range(1, V.shape[2]):
        for n in range(nl):
            P[_PT, j, n] += V[a, j, i, n] * V[a, j, i, n]
    for n in range(nl):
        s = math.sqrt(P[_PT, j, n])
        P[_PT, j, n] = (V[a, j, 0, n] - s) * (V[a, j, 0, n] + s)


@_jit
def _apply(V: np.ndarray, P: np.ndarray, out: int, a: int, z: int, scale: int) -> None:
    """``V[out] = P[scale] (2 V[a] (V[a]^T V[z]) - J V[z])`` per cone: W, W^-1 or W^-2."""
    nl = P.shape[2]
    d = V.shape[2]
    for j in range(V.shape[1]):
        for n in range(nl):
            P[_PT, j, n] = 0.0
        for i in range(d):
            for n in range(nl):
                P[_PT, j, n] += V[a, j, i, n] * V[z, j, i, n]
        for n in range(nl):
            V[out, j, 0, n] = P[scale, j, n] * (2.0 * P[_PT, j, n] * V[a, j, 0, n]
                                                 - V[z, j, 0, n])
        for i in range(1, d):
            for n in range(nl):
                V[out, j, i, n] = P[scale, j, n] * (2.0 * P[_PT, j, n] * V[a, j, i, n]
                                                     + V[z, j, i, n])


@_jit
def _at(V: np.ndarray, R: np.ndarray, A3: np.ndarray, out: int, y: int) -> None:
    """``V[out] = A^T R[y]``."""
    nl = V.shape[3]
    q, d = V.shape[1], V.shape[2]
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


@_jit
def _a(R: np.ndarray, V: np.ndarray, A3: np.ndarray, out: int, x: int) -> None:
    """``R[out] = A V[x]``."""
    nl = R.shape[2]
    for k in range(A3.shape[0]):
        for n in range(nl):
            R[out, k, n] = 0.0
        for j in range(V.shape[1]):
            for i in range(V.shape[2]):
                a = A3[k, j, i]
                for n in range(nl):
                    R[out, k, n] += a * V[x, j, i, n]


@_jit
def _cholesky(M: np.ndarray, L: np.ndarray, S: np.ndarray, shift: float) -> None:
    """Factor ``M + shift * max(diag M) I`` into ``L`` in the lanes where ``S[_OK]`` is 0.

    Sets ``S[_OK]`` to 1 where the factor exists (every pivot positive). The diagonal of
    ``L`` holds the factor's inverse diagonal (see :func:`_chol_solve`).
    """
    nl = S.shape[1]
    r = M.shape[0]
    for n in range(nl):
        S[_T, n] = 0.0
    for k in range(r):
        for n in range(nl):
            S[_T, n] = max(S[_T, n], M[k, k, n])
    for n in range(nl):
        S[_T2S, n] = 1.0  # factor found so far
    for k in range(r):
        for n in range(nl):
            acc = M[k, k, n] + shift * S[_T, n]
            for i in range(k):
                acc -= L[k, i, n] * L[k, i, n]
            if not acc > 0.0:
                S[_T2S, n] = 0.0
                acc = 1.0
            S[_A2, n] = 1.0 / math.sqrt(acc)
        for n in range(nl):
            if S[_OK, n] == 0.0:
                L[k, k, n] = S[_A2, n]
        for m in range(k + 1, r):
            for n in range(nl):
                acc2 = M[m, k, n]
                for i in range(k):
                    acc2 -= L[m, i, n] * L[k, i, n]
                if S[_OK, n] == 0.0:
                    L[m, k, n] = acc2 * S[_A2, n]
    for n in range(nl):
        if S[_OK, n] == 0.0:
            S[_OK, n] = S[_T2S, n]


@_jit
def _chol_solve(L: np.ndarray, R: np.ndarray, out: int, rhs: int) -> None:
    """``R[out] = M^-1 R[rhs]`` from the factor of :func:`_cholesky` (inverse diagonal)."""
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


@_jit
def _max_step(V: np.ndarray, P: np.ndarray, S: np.ndarray, out: int, dirn: int) -> None:
    """``S[out]``: the largest ``t`` with ``lam + t V[dirn]`` in every cone (inf if none).

    The line search of ECOS: with ``rho = P(lam^-1/2) dirn``, cone ``j`` holds while
    ``1 + t (rho_0 - ||rho_1||) >= 0``.
    """
    nl = S.shape[1]
    d = V.shape[2]
    for n in range(nl):
        S[_T, n] = -np.inf
    for j in range(V.shape[1]):
        for n in range(nl):
            prod = V[_LB, j, 0, n] * V[dirn, j, 0, n]
            for i in range(1, d):
                prod -= V[_LB, j, i, n] * V[dirn, j, i, n]
            f = (prod + V[dirn, j, 0, n]) * P[_LBD, j, n]
            nrm = 0.0
            for i in range(1, d):
                e = V[dirn, j, i, n] - f * V[_LB, j, i, n]
                nrm += e * e
            S[_T, n] = max(S[_T, n], (math.sqrt(nrm) - prod) / P[_LN, j, n])
    for n in range(nl):
        S[out, n] = 1.0 / S[_T, n] if S[_T, n] > 0.0 else np.inf


@_jit
def _jordan(V: np.ndarray, out: int, a: int, b: int) -> None:
    """``V[out] = V[a] o V[b]`` per cone (the Jordan product)."""
    nl = V.shape[3]
    d = V.shape[2]
    for j in range(V.shape[1]):
        for i in range(1, d):
            for n in range(nl):
                V[out, j, i, n] = V[a, j, 0, n] * V[b, j, i, n] + V[b, j, 0, n] * V[a, j, i, n]
        for n in range(nl):
            acc = 0.0
            for i in range(d):
                acc += V[a, j, i, n] * V[b, j, i, n]
            V[out, j, 0, n] = acc


@_jit
def _scaling(V: np.ndarray, P: np.ndarray) -> None:
    """Nesterov-Todd scalings ``W = eta (2 v v^T - J)`` of every cone, and ``lam = W u``."""
    nl = P.shape[2]
    d = V.shape[2]
    for j in range(V.shape[1]):
        _det(V, P, _U, j)
        for n in range(nl):
            P[_ETA, j, n] = math.sqrt(P[_PT, j, n])  # sqrt det u, for now
        _det(V, P, _S, j)
        for n in range(nl):
            un = P[_ETA, j, n]
            sn = math.sqrt(P[_PT, j, n])
            dot = 0.0
            for i in range(d):
                dot += V[_U, j, i, n] * V[_S, j, i, n]
            two_gamma = 2.0 * math.sqrt(0.5 + 0.5 * dot / (un * sn))
            # w = (sb + J ub) / (2 gamma): P(w) ub = sb, det(w) = 1;
            # v = (w + e) / sqrt(2 (w_0 + 1))
            w0 = (V[_S, j, 0, n] / sn + V[_U, j, 0, n] / un) / two_gamma
            nv = math.sqrt(2.0 * (w0 + 1.0))
            V[_V, j, 0, n] = (w0 + 1.0) / nv
            V[_JV, j, 0, n] = V[_V, j, 0, n]
            V[_JW, j, 0, n] = w0
            for i in range(1, d):
                wi = (V[_S, j, i, n] / sn - V[_U, j, i, n] / un) / two_gamma
                V[_V, j, i, n] = wi / nv
                V[_JV, j, i, n] = -wi / nv
                V[_JW, j, i, n] = -wi
            P[_ETA, j, n] = math.sqrt(sn / un)
            P[_IETA, j, n] = 1.0 / P[_ETA, j, n]
            P[_IE2, j, n] = un / sn
    _apply(V, P, _LAM, _V, _U, _ETA)
    for j in range(V.shape[1]):
        _det(V, P, _LAM, j)
        for n in range(nl):
            ln = math.sqrt(P[_PT, j, n])
            P[_LN, j, n] = ln
            for i in range(d):
                V[_LB, j, i, n] = V[_LAM, j, i, n] / ln
            P[_LBD, j, n] = 1.0 / (V[_LB, j, 0, n] + 1.0)


@_jit
def _schur_factor(V: np.ndarray, P: np.ndarray, S: np.ndarray, A3: np.ndarray,
                  AJA: np.ndarray, AW: np.ndarray, M: np.ndarray, L: np.ndarray) -> None:
    """Factor ``A W^-2 A^T`` plus a static regularization into ``L``; ``S[_OK]`` says where.

    ``W_j^-2 = eta_j^-2 (2 (J w_j)(J w_j)^T - J)``, so with ``AW[k, j] = A_kj^T J w_j`` and
    the constant ``AJA[k, m, j] = A_kj^T J A_mj`` an entry is a sum over the cones. The
    regularization (degenerate optima make the matrix singular to rounding) is raised in a
    lane whose factorization meets a pivot that is not positive.
    """
    nl = S.shape[1]
    r, q, d = A3.shape
    for k in range(r):
        for j in range(q):
            for n in range(nl):
                AW[k, j, n] = 0.0
            for i in range(d):
                a = A3[k, j, i]
                for n in range(nl):
                    AW[k, j, n] += a * V[_JW, j, i, n]
    for k in range(r):
        for m in range(k + 1):
            for n in range(nl):
                M[k, m, n] = 0.0
            for j in range(q):
                c = AJA[k, m, j]
                for n in range(nl):
                    M[k, m, n] += (2.0 * AW[k, j, n] * AW[m, j, n] - c) * P[_IE2, j, n]
            for n in range(nl):
                M[m, k, n] = M[k, m, n]
    for n in range(nl):
        S[_OK, n] = 0.0
    reg = _REG
    while reg <= 1e-9:
        _cholesky(M, L, S, reg)
        done = True
        for n in range(nl):
            done = done and S[_OK, n] == 1.0
        if done:
            return
        reg *= 1e3


@_jit
def _direction(V: np.ndarray, P: np.ndarray, R: np.ndarray, S: np.ndarray, A3: np.ndarray,
               L: np.ndarray, refine: bool, dxs: int, dss: int) -> None:
    """One Newton direction for the targets ``V[_DSV]`` (scaled) and ``S[_DTK]``.

    The right-hand sides are scaled by ``S[_ETAD]``. Writes ``dx``, ``ds`` (V), ``dy`` (R),
    the scaled ``V[dxs]``, ``V[dss]``, and ``S[_DTAU]``, ``S[_DKAPPA]``, ``S[_ALPHA]`` (the
    largest step that keeps every cone).
    """
    nl = S.shape[1]
    q, d = V.shape[1], V.shape[2]
    r = A3.shape[0]
    _apply(V, P, _T1, _V, _DSV, _ETA)  # W d_s
    for j in range(q):
        for i in range(d):
            for n in range(nl):
                V[_T1, j, i, n] += S[_ETAD, n] * V[_RD, j, i, n]
    _apply(V, P, _T2, _JW, _T1, _IE2)  # qv = W^-2 (eta rd + W d_s)
    _a(R, V, A3, _RY, _T2)
    for k in range(r):
        for n in range(nl):
            R[_RY, k, n] = -S[_ETAD, n] * R[_RP, k, n] - R[_RY, k, n]
    _chol_solve(L, R, _DY, _RY)  # y1
    _at(V, R, A3, _T1, _DY)
    _apply(V, P, _DX, _JW, _T1, _IE2)
    for j in range(q):
        for i in range(d):
            for n in range(nl):
                V[_DX, j, i, n] += V[_T2, j, i, n]  # x1
    _vdot(V, S, _T, _C, _DX)
    _rdot(R, S, _T2S, _B, _DY)
    for n in range(nl):
        S[_DTAU, n] = (-S[_ETAD, n] * S[_RG, n] + S[_T, n] - S[_T2S, n]
                       + S[_DTK, n] / S[_TAU, n]) / S[_DENOM, n]
    for j in range(q):
        for i in range(d):
            for n in range(nl):
                V[_DX, j, i, n] += S[_DTAU, n] * V[_X2, j, i, n]
    for k in range(r):
        for n in range(nl):
            R[_DY, k, n] += S[_DTAU, n] * R[_Y2, k, n]
    if refine:  # one step of iterative refinement of the primal rows
        _a(R, V, A3, _RY, _DX)
        for k in range(r):
            for n in range(nl):
                R[_RY, k, n] = -(R[_RY, k, n] - R[_B, k, n] * S[_DTAU, n]
                                 + S[_ETAD, n] * R[_RP, k, n])
        _chol_solve(L, R, _EY, _RY)
        _at(V, R, A3, _T1, _EY)
        _apply(V, P, _T2, _JW, _T1, _IE2)  # e_x
        _vdot(V, S, _T, _C, _T2)
        _rdot(R, S, _T2S, _B, _EY)
        for n in range(nl):
            S[_A2, n] = (S[_T, n] - S[_T2S, n]) / S[_DENOM, n]  # e_tau
            S[_DTAU, n] += S[_A2, n]
        for j in range(q):
            for i in range(d):
                for n in range(nl):
                    V[_DX, j, i, n] += V[_T2, j, i, n] + S[_A2, n] * V[_X2, j, i, n]
        for k in range(r):
            for n in range(nl):
                R[_DY, k, n] += R[_EY, k, n] + S[_A2, n] * R[_Y2, k, n]
    for n in range(nl):
        S[_DKAPPA, n] = (S[_DTK, n] - S[_KAPPA, n] * S[_DTAU, n]) / S[_TAU, n]
    _at(V, R, A3, _T1, _DY)
    for j in range(q):
        for i in range(d):
            for n in range(nl):
                V[_DS, j, i, n] = (V[_C, j, i, n] * S[_DTAU, n]
                                   - S[_ETAD, n] * V[_RD, j, i, n] - V[_T1, j, i, n])
    _apply(V, P, dxs, _V, _DX, _ETA)
    _apply(V, P, dss, _JV, _DS, _IETA)
    _max_step(V, P, S, _ALPHA, dxs)
    _max_step(V, P, S, _A2, dss)
    for n in range(nl):
        alpha = min(S[_ALPHA, n], S[_A2, n])
        if S[_DTAU, n] < 0.0:
            alpha = min(alpha, -S[_TAU, n] / S[_DTAU, n])
        if S[_DKAPPA, n] < 0.0:
            alpha = min(alpha, -S[_KAPPA, n] / S[_DKAPPA, n])
        S[_ALPHA, n] = alpha


@_jit
def _corrector_target(V: np.ndarray, P: np.ndarray, S: np.ndarray) -> None:
    """Write ``z`` with ``lam o z = -lam o lam - dxs_a o dss_a + sigma mu e`` into V[_DSV].

    The corrector's complementarity target: centring plus Mehrotra's second-order term.
    """
    nl = S.shape[1]
    q, d = V.shape[1], V.shape[2]
    _jordan(V, _T1, _LAM, _LAM)
    _jordan(V, _T2, _DXS_A, _DSS_A)
    for j in range(q):
        _det(V, P, _LAM, j)
        for i in range(d):
            for n in range(nl):
                V[_T3, j, i, n] = -V[_T1, j, i, n] - V[_T2, j, i, n]
        for n in range(nl):
            V[_T3, j, 0, n] += S[_SIGMA, n] * S[_MU, n]
            z0 = V[_LAM, j, 0, n] * V[_T3, j, 0, n]
            for i in range(1, d):
                z0 -= V[_LAM, j, i, n] * V[_T3, j, i, n]
            z0 /= P[_PT, j, n]
            for i in range(1, d):
                V[_DSV, j, i, n] = (V[_T3, j, i, n] - z0 * V[_LAM, j, i, n]) / V[_LAM, j, 0, n]
            V[_DSV, j, 0, n] = z0


@_jit
def _load(V: np.ndarray, R: np.ndarray, S: np.ndarray, A3: np.ndarray, B: np.ndarray,
          w: int, n: int) -> None:
    """Start wrench ``w`` in lane ``n``: ECOS's start (least-norm u, the shared s and y)."""
    q, d = V.shape[1], V.shape[2]
    for k in range(A3.shape[0]):
        R[_B, k, n] = B[w, k]
        R[_Y, k, n] = R[_Y0, k, n]
    for j in range(q):
        for i in range(d):
            acc = 0.0
            for k in range(A3.shape[0]):
                acc += A3[k, j, i] * B[w, k]
            V[_U, j, i, n] = acc
            V[_S, j, i, n] = V[_S0, j, i, n]
        nrm = 0.0
        for i in range(1, d):
            nrm += V[_U, j, i, n] * V[_U, j, i, n]
        gap = math.sqrt(nrm) - V[_U, j, 0, n]
        if gap >= 0.0:  # pushed into the cone's interior along e
            V[_U, j, 0, n] += 1.0 + gap
    S[_TAU, n] = 1.0
    S[_KAPPA, n] = 1.0


@_kernel
def hsde_kernel(
    A3: np.ndarray, c3: np.ndarray, B: np.ndarray, tol: float, max_iter: int, nl: int,
    out: np.ndarray,
) -> None:
    """Run the homogeneous interior-point method for each row of ``B`` (unit norms).

    Parameters
    ----------
    A3 : ndarray, shape (r, q, d)
        Whitened equilibrium rows, cone-major (``A3[k, j, i]`` is component ``i`` of cone
        ``j`` in row ``k``).
    c3 : ndarray, shape (q, d)
        Cost in cone variables.
    B : ndarray, shape (n, r)
        Right-hand sides of unit norm.
    tol : float
    max_iter : int
    nl : int
        Lanes, ``1 <= nl``: :data:`LANES` for a batch, 1 for a single wrench (one lane
        runs one wrench without the others' work).
    out : ndarray, shape (n, OUT_U + q * d)
        Outputs per wrench, written in place: the columns of :mod:`.ipm_columns`, with
        the meanings of :class:`.batch_ipm.BatchResult`;
        entries of a wrench that did not stop optimal are left as they were, except the
        gap of an unbalanceable one (its Farkas ratio).
    """
    r, q, d = A3.shape
    nw = B.shape[0]
    nu = q + 1.0
    V = np.ones((_NV, q, d, nl))  # ones: idle lanes compute on harmless numbers
    P = np.ones((_NP, q, nl))
    R = np.zeros((_NR, r, nl))
    S = np.ones((_NS, nl))
    M = np.zeros((r, r, nl))
    L = np.zeros((r, r, nl))
    AW = np.zeros((r, q, nl))
    AJA = np.zeros((r, r, q))
    for k in range(r):
        for m in range(r):
            for j in range(q):
                acc = A3[k, j, 0] * A3[m, j, 0]
                for i in range(1, d):
                    acc -= A3[k, j, i] * A3[m, j, i]
                AJA[k, m, j] = acc
    for n in range(nl):
        V[_C, :, :, n] = c3
    cnorm = 0.0
    for j in range(q):
        for i in range(d):
            cnorm += c3[j, i] * c3[j, i]
    cnorm = max(math.sqrt(cnorm), 1e-300)
    # the shared start of y and s: y = A c, s = c - A^T y pushed into the cones
    _a(R, V, A3, _Y0, _C)
    _at(V, R, A3, _S0, _Y0)
    for j in range(q):
        for i in range(d):
            for n in range(nl):
                V[_S0, j, i, n] = V[_C, j, i, n] - V[_S0, j, i, n]
        for n in range(nl):
            nrm = 0.0
            for i in range(1, d):
                nrm += V[_S0, j, i, n] * V[_S0, j, i, n]
            gap = math.sqrt(nrm) - V[_S0, j, 0, n]
            if gap >= 0.0:
                V[_S0, j, 0, n] += 1.0 + gap
    lane_w = np.full(nl, -1)
    steps = np.zeros(nl, dtype=np.int64)
    pres = np.zeros(nl)
    dres = np.zeros(nl)
    gap = np.zeros(nl)
    ys_norm = np.zeros(nl)
    nxt = 0
    for n in range(nl):
        _load(V, R, S, A3, B, min(n, nw - 1), n)  # an idle lane repeats a harmless wrench
        if nxt < nw:
            lane_w[n] = nxt
            nxt += 1
    active = min(nl, nw)
    while active > 0:
        # residuals of every lane
        _vdot(V, S, _CU, _C, _U)
        _rdot(R, S, _BY, _B, _Y)
        _a(R, V, A3, _RP, _U)
        for k in range(r):
            for n in range(nl):
                R[_RP, k, n] -= R[_B, k, n] * S[_TAU, n]
        _at(V, R, A3, _YS, _Y)
        for j in range(q):
            for i in range(d):
                for n in range(nl):
                    V[_YS, j, i, n] += V[_S, j, i, n]
                    V[_RD, j, i, n] = V[_YS, j, i, n] - V[_C, j, i, n] * S[_TAU, n]
        for n in range(nl):
            S[_RG, n] = S[_BY, n] - S[_CU, n] - S[_KAPPA, n]
        _vdot(V, S, _T, _YS, _YS)
        _rdot(R, S, _T2S, _RP, _RP)
        _vdot(V, S, _A2, _U, _U)
        for n in range(nl):
            ys_norm[n] = math.sqrt(S[_T, n])
            pres[n] = math.sqrt(S[_T2S, n]) / max(S[_TAU, n], math.sqrt(S[_A2, n]))
        _vdot(V, S, _T, _RD, _RD)
        for n in range(nl):
            dres[n] = math.sqrt(S[_T, n]) / max(S[_TAU, n] * cnorm, ys_norm[n])
            gap[n] = abs(S[_CU, n] - S[_BY, n]) / max(max(abs(S[_CU, n]), abs(S[_BY, n])),
                                                      1e-300)
        # stopping tests, lane by lane; a lane that stops takes the next wrench, and then
        # the residuals are computed again before the next step
        reloaded = False
        for n in range(nl):
            w = lane_w[n]
            if w < 0:
                continue
            tau = S[_TAU, n]
            by = S[_BY, n]
            optimal = pres[n] <= tol and dres[n] <= tol and gap[n] <= tol
            infeasible = by > 0.0 and ys_norm[n] <= tol * by and not optimal
            if not (optimal or infeasible or not math.isfinite(tau) or steps[n] == max_iter):
                continue
            out[w, OUT_ITER] = steps[n]
            if optimal:
                out[w, OUT_CODE] = 0.0
                out[w, OUT_PRES] = pres[n]
                out[w, OUT_DRES] = dres[n]
                out[w, OUT_GAP] = gap[n]
                for j in range(q):
                    for i in range(d):
                        out[w, OUT_U + j * d + i] = V[_U, j, i, n] / tau
                out[w, OUT_OBJ] = S[_CU, n] / tau
            elif infeasible:
                out[w, OUT_CODE] = 1.0
                out[w, OUT_GAP] = ys_norm[n] / by
            else:
                out[w, OUT_CODE] = 2.0
            if nxt < nw:
                _load(V, R, S, A3, B, nxt, n)
                lane_w[n] = nxt
                steps[n] = 0
                nxt += 1
                reloaded = True
            else:
                lane_w[n] = -1
                active -= 1
                _load(V, R, S, A3, B, w, n)  # idle on a harmless wrench
        if active == 0:
            break
        if reloaded:
            continue
        _vdot(V, S, _MU, _U, _S)
        for n in range(nl):
            S[_MU, n] = (S[_MU, n] + S[_TAU, n] * S[_KAPPA, n]) / nu
        _scaling(V, P)
        _schur_factor(V, P, S, A3, AJA, AW, M, L)
        # the tau column: M y2 = b + A W^-2 c
        _apply(V, P, _WC, _JW, _C, _IE2)
        _a(R, V, A3, _RY, _WC)
        for k in range(r):
            for n in range(nl):
                R[_RY, k, n] += R[_B, k, n]
        _chol_solve(L, R, _Y2, _RY)
        _at(V, R, A3, _T1, _Y2)
        _apply(V, P, _X2, _JW, _T1, _IE2)
        for j in range(q):
            for i in range(d):
                for n in range(nl):
                    V[_X2, j, i, n] -= V[_WC, j, i, n]
        _rdot(R, S, _T, _B, _Y2)
        _vdot(V, S, _T2S, _C, _X2)
        for n in range(nl):
            S[_DENOM, n] = S[_T, n] - S[_T2S, n] + S[_KAPPA, n] / S[_TAU, n]
        # predictor (affine) step: W d_s = -s, i.e. d_s = -lam
        for j in range(q):
            for i in range(d):
                for n in range(nl):
                    V[_DSV, j, i, n] = -V[_LAM, j, i, n]
        for n in range(nl):
            S[_ETAD, n] = 1.0
            S[_DTK, n] = -S[_TAU, n] * S[_KAPPA, n]
        _direction(V, P, R, S, A3, L, False, _DXS_A, _DSS_A)
        for n in range(nl):
            S[_DTAU_A, n] = S[_DTAU, n]
            S[_DKAPPA_A, n] = S[_DKAPPA, n]
            S[_SIGMA, n] = (1.0 - min(S[_ALPHA, n], 1.0)) ** 3
        # corrector: centring plus Mehrotra's second-order term
        _corrector_target(V, P, S)
        for n in range(nl):
            smu = S[_SIGMA, n] * S[_MU, n]
            S[_DTK, n] = smu - S[_TAU, n] * S[_KAPPA, n] - S[_DTAU_A, n] * S[_DKAPPA_A, n]
            S[_ETAD, n] = 1.0 - S[_SIGMA, n]
        _direction(V, P, R, S, A3, L, True, _DXS, _DSS)
        for n in range(nl):
            step = min(1.0, _STEP * S[_ALPHA, n])
            if not (math.isfinite(step) and math.isfinite(S[_DTAU, n])
                    and math.isfinite(S[_DKAPPA, n])) or S[_OK, n] == 0.0:
                step = 0.0
                S[_TAU, n] = np.nan  # a breakdown: stops this wrench as not converged
            S[_A2, n] = step
            steps[n] += 1
        for j in range(q):
            for i in range(d):
                for n in range(nl):
                    V[_U, j, i, n] += S[_A2, n] * V[_DX, j, i, n]
                    V[_S, j, i, n] += S[_A2, n] * V[_DS, j, i, n]
        for k in range(r):
            for n in range(nl):
                R[_Y, k, n] += S[_A2, n] * R[_DY, k, n]
        for n in range(nl):
            S[_TAU, n] += S[_A2, n] * S[_DTAU, n]
            S[_KAPPA, n] += S[_A2, n] * S[_DKAPPA, n]
