"""The lane kernel's Newton step: scalings, the Schur complement, directions, the corrector.

The parts of one iteration of :func:`.ipm_kernel.hsde_kernel` (homogeneous self-dual
embedding, Nesterov-Todd scaling, Mehrotra's predictor-corrector), on the lane work arrays
of :mod:`.ipm_layout`, built from :mod:`.lane_algebra`, inlined when the kernel compiles.
Each part works on the cones (``V``, ``P``) and the orthant entries (``X``) of the
iterate; ``A3`` and ``Ao`` are the cones' and the orthant entries' equilibrium rows.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from gripbench.programs.socp_batch.ipm_layout import (
    KERNEL_FLAGS,
    P_ETA,
    P_IE2,
    P_IETA,
    P_LBD,
    P_LN,
    P_PT,
    R_B,
    R_DY,
    R_EY,
    R_RP,
    R_RY,
    R_Y2,
    REG,
    S_A2,
    S_ALPHA,
    S_DENOM,
    S_DKAPPA,
    S_DTAU,
    S_DTK,
    S_ETAD,
    S_KAPPA,
    S_MU,
    S_OK,
    S_RG,
    S_SIGMA,
    S_T,
    S_T2S,
    S_TAU,
    V_ATY2,
    V_C,
    V_DS,
    V_DSS_A,
    V_DSV,
    V_DX,
    V_DXS_A,
    V_JV,
    V_JW,
    V_LAM,
    V_LB,
    V_RD,
    V_S,
    V_T1,
    V_T2,
    V_T3,
    V_U,
    V_V,
    V_X2,
)
from gripbench.programs.socp_batch.lane_algebra import (
    apply_w,
    axpy,
    chol_solve,
    cholesky,
    cone_det,
    jordan,
    max_step,
    mul_a,
    mul_at,
    rdot,
    vdot,
)

__all__ = ["corrector_target", "direction", "scaling", "schur_factor"]

inline = njit(**KERNEL_FLAGS, inline="always")


@inline
def scaling(V: np.ndarray, X: np.ndarray, P: np.ndarray) -> None:
    """Nesterov-Todd scalings ``W = eta (2 v v^T - J)`` of every cone, and ``lam = W u``.

    An orthant entry's scaling is ``sqrt(s / u)``: ``X[V_V]`` holds it, ``X[V_JV]`` its
    inverse and ``X[V_JW]`` its inverse square ``u / s``.
    """
    nl = P.shape[2]
    d = V.shape[2]
    for i in range(X.shape[1]):
        for n in range(nl):
            eta = math.sqrt(X[V_S, i, n] / X[V_U, i, n])
            X[V_V, i, n] = eta
            X[V_JV, i, n] = 1.0 / eta
            X[V_JW, i, n] = X[V_U, i, n] / X[V_S, i, n]
    for j in range(V.shape[1]):
        cone_det(V, P, V_U, j)
        for n in range(nl):
            P[P_ETA, j, n] = math.sqrt(P[P_PT, j, n])  # sqrt det u, for now
        cone_det(V, P, V_S, j)
        for n in range(nl):
            un = P[P_ETA, j, n]
            sn = math.sqrt(P[P_PT, j, n])
            dot = 0.0
            for i in range(d):
                dot += V[V_U, j, i, n] * V[V_S, j, i, n]
            two_gamma = 2.0 * math.sqrt(0.5 + 0.5 * dot / (un * sn))
            # w = (sb + J ub) / (2 gamma): P(w) ub = sb, det(w) = 1;
            # v = (w + e) / sqrt(2 (w_0 + 1))
            w0 = (V[V_S, j, 0, n] / sn + V[V_U, j, 0, n] / un) / two_gamma
            nv = math.sqrt(2.0 * (w0 + 1.0))
            V[V_V, j, 0, n] = (w0 + 1.0) / nv
            V[V_JV, j, 0, n] = V[V_V, j, 0, n]
            V[V_JW, j, 0, n] = w0
            for i in range(1, d):
                wi = (V[V_S, j, i, n] / sn - V[V_U, j, i, n] / un) / two_gamma
                V[V_V, j, i, n] = wi / nv
                V[V_JV, j, i, n] = -wi / nv
                V[V_JW, j, i, n] = -wi
            P[P_ETA, j, n] = math.sqrt(sn / un)
            P[P_IETA, j, n] = 1.0 / P[P_ETA, j, n]
            P[P_IE2, j, n] = un / sn
    apply_w(V, X, P, V_LAM, V_V, V_U, P_ETA)
    for j in range(V.shape[1]):
        cone_det(V, P, V_LAM, j)
        for n in range(nl):
            ln = math.sqrt(P[P_PT, j, n])
            P[P_LN, j, n] = ln
            for i in range(d):
                V[V_LB, j, i, n] = V[V_LAM, j, i, n] / ln
            P[P_LBD, j, n] = 1.0 / (V[V_LB, j, 0, n] + 1.0)


@inline
def schur_factor(V: np.ndarray, X: np.ndarray, P: np.ndarray, S: np.ndarray,
                 A3: np.ndarray, AJA: np.ndarray, AOO: np.ndarray, AW: np.ndarray,
                 M: np.ndarray, L: np.ndarray) -> None:
    """Factor ``A W^-2 A^T`` plus a static regularization into ``L``; ``S[S_OK]`` says where.

    ``W_j^-2 = eta_j^-2 (2 (J w_j)(J w_j)^T - J)``, so with ``AW[k, j] = A_kj^T J w_j`` and
    the constant ``AJA[k, m, j] = A_kj^T J A_mj`` an entry is a sum over the cones, plus
    one over the orthant entries, ``AOO[k, m, i] u_i / s_i`` (``AOO[k, m, i]`` the constant
    ``Ao[k, i] Ao[m, i]``). The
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
                    AW[k, j, n] += a * V[V_JW, j, i, n]
    for k in range(r):
        for m in range(k + 1):
            for n in range(nl):
                M[k, m, n] = 0.0
            for j in range(q):
                c = AJA[k, m, j]
                for n in range(nl):
                    M[k, m, n] += (2.0 * AW[k, j, n] * AW[m, j, n] - c) * P[P_IE2, j, n]
            for i in range(AOO.shape[2]):  # orthant entries: A_ki A_mi u_i / s_i
                c = AOO[k, m, i]
                for n in range(nl):
                    M[k, m, n] += c * X[V_JW, i, n]
            for n in range(nl):
                M[m, k, n] = M[k, m, n]
    for n in range(nl):
        S[S_OK, n] = 0.0
    reg = REG
    while reg <= 1e-9:
        cholesky(M, L, S, reg)
        done = True
        for n in range(nl):
            done = done and S[S_OK, n] == 1.0
        if done:
            return
        reg *= 1e3


@inline
def direction(V: np.ndarray, X: np.ndarray, P: np.ndarray, R: np.ndarray, S: np.ndarray,
              A3: np.ndarray, Ao: np.ndarray, L: np.ndarray, refine: bool, dxs: int,
              dss: int) -> None:
    """One Newton direction for the targets ``V[V_DSV]``, ``X[V_DSV]`` (scaled), ``S[S_DTK]``.

    The right-hand sides are scaled by ``S[S_ETAD]``. Writes ``dx``, ``ds`` (V, X), ``dy``
    (R), the scaled rows ``dxs``, ``dss``, and ``S[S_DTAU]``, ``S[S_DKAPPA]``, ``S[S_ALPHA]``
    (the largest step that keeps every cone). ``A^T dy`` is formed from ``A^T y1`` and the
    tau column's kept ``V_ATY2`` (``dy = y1 (+ e_y) + dtau y2``), not by a product.
    """
    nl = S.shape[1]
    q, d = V.shape[1], V.shape[2]
    no = X.shape[1]
    r = A3.shape[0]
    apply_w(V, X, P, V_T1, V_V, V_DSV, P_ETA)  # W d_s
    axpy(V, X, S, V_T1, S_ETAD, V_RD)
    apply_w(V, X, P, V_T2, V_JW, V_T1, P_IE2)  # qv = W^-2 (eta rd + W d_s)
    mul_a(R, V, X, A3, Ao, R_RY, V_T2)
    for k in range(r):
        for n in range(nl):
            R[R_RY, k, n] = -S[S_ETAD, n] * R[R_RP, k, n] - R[R_RY, k, n]
    chol_solve(L, R, R_DY, R_RY)  # y1
    mul_at(V, X, R, A3, Ao, V_T3, R_DY)  # kept: A^T dy is A^T y1 plus multiples of A^T y2
    apply_w(V, X, P, V_DX, V_JW, V_T3, P_IE2)
    for j in range(q):
        for i in range(d):
            for n in range(nl):
                V[V_DX, j, i, n] += V[V_T2, j, i, n]  # x1
    for i in range(no):
        for n in range(nl):
            X[V_DX, i, n] += X[V_T2, i, n]
    vdot(V, X, S, S_T, V_C, V_DX)
    rdot(R, S, S_T2S, R_B, R_DY)
    for n in range(nl):
        S[S_DTAU, n] = (-S[S_ETAD, n] * S[S_RG, n] + S[S_T, n] - S[S_T2S, n]
                        + S[S_DTK, n] / S[S_TAU, n]) / S[S_DENOM, n]
    axpy(V, X, S, V_DX, S_DTAU, V_X2)
    for k in range(r):
        for n in range(nl):
            R[R_DY, k, n] += S[S_DTAU, n] * R[R_Y2, k, n]
    if refine:  # one step of iterative refinement of the primal rows
        mul_a(R, V, X, A3, Ao, R_RY, V_DX)
        for k in range(r):
            for n in range(nl):
                R[R_RY, k, n] = -(R[R_RY, k, n] - R[R_B, k, n] * S[S_DTAU, n]
                                  + S[S_ETAD, n] * R[R_RP, k, n])
        chol_solve(L, R, R_EY, R_RY)
        mul_at(V, X, R, A3, Ao, V_T1, R_EY)
        apply_w(V, X, P, V_T2, V_JW, V_T1, P_IE2)  # e_x
        vdot(V, X, S, S_T, V_C, V_T2)
        rdot(R, S, S_T2S, R_B, R_EY)
        for n in range(nl):
            S[S_A2, n] = (S[S_T, n] - S[S_T2S, n]) / S[S_DENOM, n]  # e_tau
            S[S_DTAU, n] += S[S_A2, n]
        for j in range(q):
            for i in range(d):
                for n in range(nl):
                    V[V_DX, j, i, n] += V[V_T2, j, i, n] + S[S_A2, n] * V[V_X2, j, i, n]
        for i in range(no):
            for n in range(nl):
                X[V_DX, i, n] += X[V_T2, i, n] + S[S_A2, n] * X[V_X2, i, n]
        for k in range(r):
            for n in range(nl):
                R[R_DY, k, n] += R[R_EY, k, n] + S[S_A2, n] * R[R_Y2, k, n]
    for n in range(nl):
        S[S_DKAPPA, n] = (S[S_DTK, n] - S[S_KAPPA, n] * S[S_DTAU, n]) / S[S_TAU, n]
    axpy(V, X, S, V_T3, S_DTAU, V_ATY2)  # A^T dy without a product: dy = y1 (+ e_y) + dtau y2
    if refine:
        for j in range(q):
            for i in range(d):
                for n in range(nl):
                    V[V_T1, j, i, n] += V[V_T3, j, i, n]
        for i in range(no):
            for n in range(nl):
                X[V_T1, i, n] += X[V_T3, i, n]
        at_dy = V_T1
    else:
        at_dy = V_T3
    for j in range(q):
        for i in range(d):
            for n in range(nl):
                V[V_DS, j, i, n] = (V[V_C, j, i, n] * S[S_DTAU, n]
                                    - S[S_ETAD, n] * V[V_RD, j, i, n] - V[at_dy, j, i, n])
    for i in range(no):
        for n in range(nl):
            X[V_DS, i, n] = (X[V_C, i, n] * S[S_DTAU, n]
                             - S[S_ETAD, n] * X[V_RD, i, n] - X[at_dy, i, n])
    apply_w(V, X, P, dxs, V_V, V_DX, P_ETA)
    apply_w(V, X, P, dss, V_JV, V_DS, P_IETA)
    max_step(V, X, P, S, S_ALPHA, dxs)
    max_step(V, X, P, S, S_A2, dss)
    for n in range(nl):
        alpha = min(S[S_ALPHA, n], S[S_A2, n])
        if S[S_DTAU, n] < 0.0:
            alpha = min(alpha, -S[S_TAU, n] / S[S_DTAU, n])
        if S[S_DKAPPA, n] < 0.0:
            alpha = min(alpha, -S[S_KAPPA, n] / S[S_DKAPPA, n])
        S[S_ALPHA, n] = alpha


@inline
def corrector_target(V: np.ndarray, X: np.ndarray, P: np.ndarray, S: np.ndarray) -> None:
    """Write ``z`` with ``lam o z = -lam o lam - dxs_a o dss_a + sigma mu e`` into V[V_DSV].

    The corrector's complementarity target: centring plus Mehrotra's second-order term.
    """
    nl = S.shape[1]
    q, d = V.shape[1], V.shape[2]
    jordan(V, X, V_T1, V_LAM, V_LAM)
    jordan(V, X, V_T2, V_DXS_A, V_DSS_A)
    for j in range(q):
        cone_det(V, P, V_LAM, j)
        for i in range(d):
            for n in range(nl):
                V[V_T3, j, i, n] = -V[V_T1, j, i, n] - V[V_T2, j, i, n]
        for n in range(nl):
            V[V_T3, j, 0, n] += S[S_SIGMA, n] * S[S_MU, n]
            z0 = V[V_LAM, j, 0, n] * V[V_T3, j, 0, n]
            for i in range(1, d):
                z0 -= V[V_LAM, j, i, n] * V[V_T3, j, i, n]
            z0 /= P[P_PT, j, n]
            for i in range(1, d):
                V[V_DSV, j, i, n] = (V[V_T3, j, i, n] - z0 * V[V_LAM, j, i, n]) / V[V_LAM, j, 0, n]
            V[V_DSV, j, 0, n] = z0
    for i in range(X.shape[1]):  # orthant entries: lam z = target
        for n in range(nl):
            X[V_DSV, i, n] = (S[S_SIGMA, n] * S[S_MU, n] - X[V_T1, i, n]
                              - X[V_T2, i, n]) / X[V_LAM, i, n]
