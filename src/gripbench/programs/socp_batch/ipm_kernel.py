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
the row numbers of :mod:`.ipm_layout`: cone vectors ``V`` (rows, q, d, LANES), per-cone
scalars ``P`` (rows, q, LANES), equality-row vectors ``R`` (rows, r, LANES) and per-wrench
scalars ``S`` (rows, LANES). Helpers take these arrays and row numbers, not one array per
vector: each array a compiled call passes costs reference-count updates. The helpers live
by job in :mod:`.lane_algebra` (products, cone operations, the Cholesky factor) and
:mod:`.lane_newton` (scalings, the Schur complement, the Newton directions, the corrector's
target); they are inlined here, so the kernel is one compiled function.

Orthant entries. The ``nonneg`` rows of the model (the soft-linear spin pair ``f_n - a -+ g
>= 0``, a frictionless contact's ``f_n >= 0``) are not padded cones here but entries of
their own work array ``X`` (rows, p, LANES), with the rows of ``V``
(:class:`.conic_form.ConeSplit`): their scaling is the diagonal ``sqrt(s / u)``, their
Jordan product the entrywise one, with no norms and no padding, and the second-order cones
are padded only to their own largest dimension. Each step forms ``A^T dy`` from ``A^T y1``
and the tau column's kept ``A^T y2``, two products fewer than forming it anew.

numba compiles :func:`hsde_kernel` on its first call ever and caches the machine code beside
this file (``cache=True``), so later processes load it instead of compiling it again. numba is
imported only by the kernel modules, when the batch backend first solves.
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
from gripbench.programs.socp_batch.ipm_layout import (
    KERNEL_FLAGS,
    P_IE2,
    P_ROWS,
    R_B,
    R_DY,
    R_ROWS,
    R_RP,
    R_RY,
    R_Y,
    R_Y0,
    R_Y2,
    S_A2,
    S_ALPHA,
    S_BY,
    S_CU,
    S_DENOM,
    S_DKAPPA,
    S_DKAPPA_A,
    S_DTAU,
    S_DTAU_A,
    S_DTK,
    S_ETAD,
    S_KAPPA,
    S_MU,
    S_OK,
    S_RG,
    S_ROWS,
    S_SIGMA,
    S_T,
    S_T2S,
    S_TAU,
    STEP,
    V_ATY2,
    V_C,
    V_DS,
    V_DSS,
    V_DSS_A,
    V_DSV,
    V_DX,
    V_DXS,
    V_DXS_A,
    V_JW,
    V_LAM,
    V_RD,
    V_ROWS,
    V_S,
    V_S0,
    V_U,
    V_WC,
    V_X2,
    V_YS,
)
from gripbench.programs.socp_batch.lane_algebra import (
    apply_w,
    chol_solve,
    inline,
    mul_a,
    mul_at,
    rdot,
    vdot,
)
from gripbench.programs.socp_batch.lane_newton import (
    corrector_target,
    direction,
    scaling,
    schur_factor,
)

INLINED_MODULES = ("ipm_columns", "ipm_layout", "lane_algebra", "lane_newton")
"""The modules of this package whose code numba builds into :func:`hsde_kernel` (helpers
inlined, constants frozen). numba's cache checks the source of this file only, so an edit
of one of them must change :data:`INLINED_SHA256` (the kernel tests say when and to what),
or a process would load the kernel compiled from the old code."""
INLINED_SHA256 = "fcc40feb50ca87b3"
"""The first 16 hex digits of the sha256 of those modules' sources, in that order."""

before_compile(__file__)  # one line on stderr if numba is about to compile this module

__all__ = ["INLINED_MODULES", "INLINED_SHA256", "LANES", "hsde_kernel"]

LANES = 64
"""Wrenches that iterate side by side in a batch. Each innermost loop over the lanes costs
its overhead once per cone entry and row, shared by the lanes; measured on the flask (CPU
time per wrench, solve_many of 300): 32 lanes took 0.67 of the time of 8 (soft linear, 0.69
elliptical) and 64 took 0.92 of 32 (both models; 96 no less than 64); on random grasps of
10 and 50 contacts 64 lanes took about as long as 32."""


@inline
def _load(V: np.ndarray, X: np.ndarray, R: np.ndarray, S: np.ndarray, A3: np.ndarray,
          Ao: np.ndarray, B: np.ndarray, w: int, n: int) -> None:
    """Start wrench ``w`` in lane ``n``: ECOS's start (least-norm u, the shared s and y)."""
    q, d = V.shape[1], V.shape[2]
    for i in range(X.shape[1]):
        acc = 0.0
        for k in range(Ao.shape[0]):
            acc += Ao[k, i] * B[w, k]
        X[V_U, i, n] = acc if acc > 0.0 else 1.0  # pushed into the orthant along e
        X[V_S, i, n] = X[V_S0, i, n]
    for k in range(A3.shape[0]):
        R[R_B, k, n] = B[w, k]
        R[R_Y, k, n] = R[R_Y0, k, n]
    for j in range(q):
        for i in range(d):
            acc = 0.0
            for k in range(A3.shape[0]):
                acc += A3[k, j, i] * B[w, k]
            V[V_U, j, i, n] = acc
            V[V_S, j, i, n] = V[V_S0, j, i, n]
        nrm = 0.0
        for i in range(1, d):
            nrm += V[V_U, j, i, n] * V[V_U, j, i, n]
        gap = math.sqrt(nrm) - V[V_U, j, 0, n]
        if gap >= 0.0:  # pushed into the cone's interior along e
            V[V_U, j, 0, n] += 1.0 + gap
    S[S_TAU, n] = 1.0
    S[S_KAPPA, n] = 1.0


@njit(**KERNEL_FLAGS)
def hsde_kernel(
    A3: np.ndarray, c3: np.ndarray, Ao: np.ndarray, co: np.ndarray, B: np.ndarray,
    tol: float, max_iter: int, nl: int, out: np.ndarray,
) -> None:
    """Run the homogeneous interior-point method for each row of ``B`` (unit norms).

    Parameters
    ----------
    A3 : ndarray, shape (r, q, d)
        Whitened equilibrium rows, cone-major (``A3[k, j, i]`` is component ``i`` of cone
        ``j`` in row ``k``).
    c3 : ndarray, shape (q, d)
        Cost in cone variables.
    Ao : ndarray, shape (r, p)
        The columns of the ``p`` orthant entries (each ``>= 0``; ``p`` may be 0).
    co : ndarray, shape (p,)
        Their cost.
    B : ndarray, shape (n, r)
        Right-hand sides of unit norm.
    tol : float
    max_iter : int
    nl : int
        Lanes, ``1 <= nl``: :data:`LANES` for a batch, 1 for a single wrench (one lane
        runs one wrench without the others' work).
    out : ndarray, shape (n, OUT_U + q * d + p)
        Outputs per wrench, written in place: the columns of :mod:`.ipm_columns` (the
        orthant entries after the cones), with the meanings of
        :class:`.batch_ipm.BatchResult`; entries of a wrench that did not stop optimal
        are left as they were, except the gap of an unbalanceable one (its Farkas ratio).
    """
    r, q, d = A3.shape
    nw = B.shape[0]
    no = Ao.shape[1]
    nu = q + no + 1.0
    V = np.ones((V_ROWS, q, d, nl))  # ones: idle lanes compute on harmless numbers
    X = np.ones((V_ROWS, no, nl))
    AOO = np.zeros((r, r, no))
    for k in range(r):
        for m in range(r):
            for i in range(no):
                AOO[k, m, i] = Ao[k, i] * Ao[m, i]
    P = np.ones((P_ROWS, q, nl))
    R = np.zeros((R_ROWS, r, nl))
    S = np.ones((S_ROWS, nl))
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
        V[V_C, :, :, n] = c3
        X[V_C, :, n] = co
    cnorm = 0.0
    for j in range(q):
        for i in range(d):
            cnorm += c3[j, i] * c3[j, i]
    for i in range(no):
        cnorm += co[i] * co[i]
    cnorm = max(math.sqrt(cnorm), 1e-300)
    # the shared start of y and s: y = A c, s = c - A^T y pushed into the cones
    mul_a(R, V, X, A3, Ao, R_Y0, V_C)
    mul_at(V, X, R, A3, Ao, V_S0, R_Y0)
    for j in range(q):
        for i in range(d):
            for n in range(nl):
                V[V_S0, j, i, n] = V[V_C, j, i, n] - V[V_S0, j, i, n]
        for n in range(nl):
            nrm = 0.0
            for i in range(1, d):
                nrm += V[V_S0, j, i, n] * V[V_S0, j, i, n]
            gap = math.sqrt(nrm) - V[V_S0, j, 0, n]
            if gap >= 0.0:
                V[V_S0, j, 0, n] += 1.0 + gap
    for i in range(no):
        for n in range(nl):
            X[V_S0, i, n] = X[V_C, i, n] - X[V_S0, i, n]
            if X[V_S0, i, n] <= 0.0:
                X[V_S0, i, n] = 1.0
    lane_w = np.full(nl, -1)
    steps = np.zeros(nl, dtype=np.int64)
    pres = np.zeros(nl)
    dres = np.zeros(nl)
    gap = np.zeros(nl)
    ys_norm = np.zeros(nl)
    nxt = 0
    for n in range(nl):
        _load(V, X, R, S, A3, Ao, B, min(n, nw - 1), n)  # an idle lane: a harmless wrench
        if nxt < nw:
            lane_w[n] = nxt
            nxt += 1
    active = min(nl, nw)
    while active > 0:
        # residuals of every lane
        vdot(V, X, S, S_CU, V_C, V_U)
        rdot(R, S, S_BY, R_B, R_Y)
        mul_a(R, V, X, A3, Ao, R_RP, V_U)
        for k in range(r):
            for n in range(nl):
                R[R_RP, k, n] -= R[R_B, k, n] * S[S_TAU, n]
        mul_at(V, X, R, A3, Ao, V_YS, R_Y)
        for j in range(q):
            for i in range(d):
                for n in range(nl):
                    V[V_YS, j, i, n] += V[V_S, j, i, n]
                    V[V_RD, j, i, n] = V[V_YS, j, i, n] - V[V_C, j, i, n] * S[S_TAU, n]
        for i in range(no):
            for n in range(nl):
                X[V_YS, i, n] += X[V_S, i, n]
                X[V_RD, i, n] = X[V_YS, i, n] - X[V_C, i, n] * S[S_TAU, n]
        for n in range(nl):
            S[S_RG, n] = S[S_BY, n] - S[S_CU, n] - S[S_KAPPA, n]
        vdot(V, X, S, S_T, V_YS, V_YS)
        rdot(R, S, S_T2S, R_RP, R_RP)
        vdot(V, X, S, S_A2, V_U, V_U)
        for n in range(nl):
            ys_norm[n] = math.sqrt(S[S_T, n])
            pres[n] = math.sqrt(S[S_T2S, n]) / max(S[S_TAU, n], math.sqrt(S[S_A2, n]))
        vdot(V, X, S, S_T, V_RD, V_RD)
        for n in range(nl):
            dres[n] = math.sqrt(S[S_T, n]) / max(S[S_TAU, n] * cnorm, ys_norm[n])
            gap[n] = abs(S[S_CU, n] - S[S_BY, n]) / max(max(abs(S[S_CU, n]), abs(S[S_BY, n])),
                                                      1e-300)
        # stopping tests, lane by lane; a lane that stops takes the next wrench, and then
        # the residuals are computed again before the next step
        reloaded = False
        for n in range(nl):
            w = lane_w[n]
            if w < 0:
                continue
            tau = S[S_TAU, n]
            by = S[S_BY, n]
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
                        out[w, OUT_U + j * d + i] = V[V_U, j, i, n] / tau
                for i in range(no):
                    out[w, OUT_U + q * d + i] = X[V_U, i, n] / tau
                out[w, OUT_OBJ] = S[S_CU, n] / tau
            elif infeasible:
                out[w, OUT_CODE] = 1.0
                out[w, OUT_GAP] = ys_norm[n] / by
            else:
                out[w, OUT_CODE] = 2.0
            if nxt < nw:
                _load(V, X, R, S, A3, Ao, B, nxt, n)
                lane_w[n] = nxt
                steps[n] = 0
                nxt += 1
                reloaded = True
            else:
                lane_w[n] = -1
                active -= 1
                _load(V, X, R, S, A3, Ao, B, w, n)  # idle on a harmless wrench
        if active == 0:
            break
        if reloaded:
            continue
        vdot(V, X, S, S_MU, V_U, V_S)
        for n in range(nl):
            S[S_MU, n] = (S[S_MU, n] + S[S_TAU, n] * S[S_KAPPA, n]) / nu
        scaling(V, X, P)
        schur_factor(V, X, P, S, A3, AJA, AOO, AW, M, L)
        # the tau column: M y2 = b + A W^-2 c
        apply_w(V, X, P, V_WC, V_JW, V_C, P_IE2)
        mul_a(R, V, X, A3, Ao, R_RY, V_WC)
        for k in range(r):
            for n in range(nl):
                R[R_RY, k, n] += R[R_B, k, n]
        chol_solve(L, R, R_Y2, R_RY)
        mul_at(V, X, R, A3, Ao, V_ATY2, R_Y2)
        apply_w(V, X, P, V_X2, V_JW, V_ATY2, P_IE2)
        for j in range(q):
            for i in range(d):
                for n in range(nl):
                    V[V_X2, j, i, n] -= V[V_WC, j, i, n]
        for i in range(no):
            for n in range(nl):
                X[V_X2, i, n] -= X[V_WC, i, n]
        rdot(R, S, S_T, R_B, R_Y2)
        vdot(V, X, S, S_T2S, V_C, V_X2)
        for n in range(nl):
            S[S_DENOM, n] = S[S_T, n] - S[S_T2S, n] + S[S_KAPPA, n] / S[S_TAU, n]
        # predictor (affine) step: W d_s = -s, i.e. d_s = -lam
        for j in range(q):
            for i in range(d):
                for n in range(nl):
                    V[V_DSV, j, i, n] = -V[V_LAM, j, i, n]
        for i in range(no):
            for n in range(nl):
                X[V_DSV, i, n] = -X[V_LAM, i, n]
        for n in range(nl):
            S[S_ETAD, n] = 1.0
            S[S_DTK, n] = -S[S_TAU, n] * S[S_KAPPA, n]
        direction(V, X, P, R, S, A3, Ao, L, False, V_DXS_A, V_DSS_A)
        for n in range(nl):
            S[S_DTAU_A, n] = S[S_DTAU, n]
            S[S_DKAPPA_A, n] = S[S_DKAPPA, n]
            S[S_SIGMA, n] = (1.0 - min(S[S_ALPHA, n], 1.0)) ** 3
        # corrector: centring plus Mehrotra's second-order term
        corrector_target(V, X, P, S)
        for n in range(nl):
            smu = S[S_SIGMA, n] * S[S_MU, n]
            S[S_DTK, n] = smu - S[S_TAU, n] * S[S_KAPPA, n] - S[S_DTAU_A, n] * S[S_DKAPPA_A, n]
            S[S_ETAD, n] = 1.0 - S[S_SIGMA, n]
        direction(V, X, P, R, S, A3, Ao, L, True, V_DXS, V_DSS)
        for n in range(nl):
            step = min(1.0, STEP * S[S_ALPHA, n])
            if not (math.isfinite(step) and math.isfinite(S[S_DTAU, n])
                    and math.isfinite(S[S_DKAPPA, n])) or S[S_OK, n] == 0.0:
                step = 0.0
                S[S_TAU, n] = np.nan  # a breakdown: stops this wrench as not converged
            S[S_A2, n] = step
            steps[n] += 1
        for j in range(q):
            for i in range(d):
                for n in range(nl):
                    V[V_U, j, i, n] += S[S_A2, n] * V[V_DX, j, i, n]
                    V[V_S, j, i, n] += S[S_A2, n] * V[V_DS, j, i, n]
        for i in range(no):
            for n in range(nl):
                X[V_U, i, n] += S[S_A2, n] * X[V_DX, i, n]
                X[V_S, i, n] += S[S_A2, n] * X[V_DS, i, n]
        for k in range(r):
            for n in range(nl):
                R[R_Y, k, n] += S[S_A2, n] * R[R_DY, k, n]
        for n in range(nl):
            S[S_TAU, n] += S[S_A2, n] * S[S_DTAU, n]
            S[S_KAPPA, n] += S[S_A2, n] * S[S_DKAPPA, n]
