"""The lane-free kernel's Newton step: scalings, the Schur complement, directions, corrector.

The parts of one iteration of :func:`.ipm_single.single_kernel`, as :mod:`.lane_newton`
for one wrench, built from :mod:`.single_algebra`, inlined when the kernel compiles.
Each part works on the flat work array ``F`` (rows, q * d + p): the cones' entries, then the
orthant entries (:mod:`.single_algebra`), ``d`` the cones' dimension; ``A`` (r, q * d + p)
are the equilibrium rows over the same variables.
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
    R_B,
    R_DY,
    R_EY,
    R_RP,
    R_RY,
    R_Y2,
    REG,
    SC_ALPHA,
    SC_DENOM,
    SC_DKAPPA,
    SC_DTAU,
    SC_DTK,
    SC_ETAD,
    SC_KAPPA,
    SC_RG,
    SC_TAU,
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
from gripbench.programs.socp_batch.single_algebra import (
    apply_w,
    chol_solve,
    cholesky,
    cone_det,
    dot,
    jordan,
    max_step,
    mul_a,
    mul_at,
)

__all__ = ["corrector_target", "direction", "scaling", "schur_factor"]

inline = njit(**KERNEL_FLAGS, inline="always")


@inline
def scaling(F: np.ndarray, P: np.ndarray, d: int) -> None:
    """Nesterov-Todd scalings ``W = eta (2 v v^T - J)`` of every cone, and ``lam = W u``.

    An orthant entry's scaling is ``sqrt(s / u)``: ``F[V_V]`` holds it, ``F[V_JV]`` its
    inverse and ``F[V_JW]`` its inverse square ``u / s`` (as :func:`.lane_newton.scaling`).
    """
    q = P.shape[1]
    for j in range(q):
        base = j * d
        un = math.sqrt(cone_det(F[V_U], j, d))
        sn = math.sqrt(cone_det(F[V_S], j, d))
        us = 0.0
        for i in range(d):
            us += F[V_U, base + i] * F[V_S, base + i]
        two_gamma = 2.0 * math.sqrt(0.5 + 0.5 * us / (un * sn))
        w0 = (F[V_S, base] / sn + F[V_U, base] / un) / two_gamma
        nv = math.sqrt(2.0 * (w0 + 1.0))
        F[V_V, base] = (w0 + 1.0) / nv
        F[V_JV, base] = F[V_V, base]
        F[V_JW, base] = w0
        for i in range(1, d):
            wi = (F[V_S, base + i] / sn - F[V_U, base + i] / un) / two_gamma
            F[V_V, base + i] = wi / nv
            F[V_JV, base + i] = -wi / nv
            F[V_JW, base + i] = -wi
        P[P_ETA, j] = math.sqrt(sn / un)
        P[P_IETA, j] = 1.0 / P[P_ETA, j]
        P[P_IE2, j] = un / sn
    for e in range(q * d, F.shape[1]):
        eta = math.sqrt(F[V_S, e] / F[V_U, e])
        F[V_V, e] = eta
        F[V_JV, e] = 1.0 / eta
        F[V_JW, e] = F[V_U, e] / F[V_S, e]
    apply_w(F[V_LAM], F[V_V], F[V_U], P[P_ETA], d)
    for j in range(q):
        base = j * d
        ln = math.sqrt(cone_det(F[V_LAM], j, d))
        P[P_LN, j] = ln
        for i in range(d):
            F[V_LB, base + i] = F[V_LAM, base + i] / ln
        P[P_LBD, j] = 1.0 / (F[V_LB, base] + 1.0)


@inline
def schur_factor(F: np.ndarray, P: np.ndarray, A: np.ndarray, AJA: np.ndarray,
                 AW: np.ndarray, M: np.ndarray, L: np.ndarray, d: int) -> bool:
    """Factor ``A W^-2 A^T`` plus a static regularization into ``L``; whether it exists.

    As :func:`.lane_newton.schur_factor`: the regularization starts at ``1e-15`` of the
    largest diagonal entry and is raised while a pivot is not positive, up to ``1e-9``.
    """
    r = A.shape[0]
    q = P.shape[1]
    for k in range(r):
        for j in range(q):
            base = j * d
            acc = 0.0
            for i in range(d):
                acc += A[k, base + i] * F[V_JW, base + i]
            AW[k, j] = acc
    for k in range(r):
        for m in range(k + 1):
            acc = 0.0
            for j in range(q):
                acc += (2.0 * AW[k, j] * AW[m, j] - AJA[k, m, j]) * P[P_IE2, j]
            for e in range(q * d, A.shape[1]):  # orthant entries: A_ke A_me u_e / s_e
                acc += A[k, e] * A[m, e] * F[V_JW, e]
            M[k, m] = acc
            M[m, k] = acc
    reg = REG
    while reg <= 1e-9:
        if cholesky(M, L, reg):
            return True
        reg *= 1e3
    return False


@inline
def direction(F: np.ndarray, P: np.ndarray, R: np.ndarray, A: np.ndarray, L: np.ndarray,
              sc: np.ndarray, refine: bool, dxs: int, dss: int, d: int) -> None:
    """One Newton direction for the targets ``F[V_DSV]`` and ``sc[SC_DTK]`` (see the lane one).

    ``sc`` holds the scalars: the right-hand sides' scale ``eta_d``, ``dtk``, ``tau``,
    ``kappa``, ``rg``, ``denom``; the direction's ``dtau``, ``dkappa`` and step bound
    ``alpha`` are written into it. ``A^T dy`` is formed from ``A^T y1`` and the tau
    column's kept ``F[V_ATY2]``, as in :func:`.lane_newton.direction`.
    """
    nv = F.shape[1]
    etad = sc[SC_ETAD]
    apply_w(F[V_T1], F[V_V], F[V_DSV], P[P_ETA], d)  # W d_s
    for e in range(nv):
        F[V_T1, e] += etad * F[V_RD, e]
    apply_w(F[V_T2], F[V_JW], F[V_T1], P[P_IE2], d)  # qv = W^-2 (eta rd + W d_s)
    mul_a(R[R_RY], A, F[V_T2])
    for k in range(R.shape[1]):
        R[R_RY, k] = -etad * R[R_RP, k] - R[R_RY, k]
    chol_solve(L, R[R_DY], R[R_RY])  # y1
    mul_at(F[V_T3], A, R[R_DY])  # kept: A^T dy is A^T y1 plus multiples of A^T y2
    apply_w(F[V_DX], F[V_JW], F[V_T3], P[P_IE2], d)
    for e in range(nv):
        F[V_DX, e] += F[V_T2, e]  # x1
    dtau = (-etad * sc[SC_RG] + dot(F[V_C], F[V_DX]) - dot(R[R_B], R[R_DY])
            + sc[SC_DTK] / sc[SC_TAU]) / sc[SC_DENOM]
    for e in range(nv):
        F[V_DX, e] += dtau * F[V_X2, e]
    for k in range(R.shape[1]):
        R[R_DY, k] += dtau * R[R_Y2, k]
    if refine:  # one step of iterative refinement of the primal rows
        mul_a(R[R_RY], A, F[V_DX])
        for k in range(R.shape[1]):
            R[R_RY, k] = -(R[R_RY, k] - R[R_B, k] * dtau + etad * R[R_RP, k])
        chol_solve(L, R[R_EY], R[R_RY])
        mul_at(F[V_T1], A, R[R_EY])
        apply_w(F[V_T2], F[V_JW], F[V_T1], P[P_IE2], d)  # e_x
        e_tau = (dot(F[V_C], F[V_T2]) - dot(R[R_B], R[R_EY])) / sc[SC_DENOM]
        dtau += e_tau
        for e in range(nv):
            F[V_DX, e] += F[V_T2, e] + e_tau * F[V_X2, e]
        for k in range(R.shape[1]):
            R[R_DY, k] += R[R_EY, k] + e_tau * R[R_Y2, k]
    dkappa = (sc[SC_DTK] - sc[SC_KAPPA] * dtau) / sc[SC_TAU]
    # A^T dy without a product: dy = y1 (+ e_y) + dtau y2
    for e in range(nv):
        F[V_T3, e] += dtau * F[V_ATY2, e]
    if refine:
        for e in range(nv):
            F[V_T3, e] += F[V_T1, e]
    for e in range(nv):
        F[V_DS, e] = F[V_C, e] * dtau - etad * F[V_RD, e] - F[V_T3, e]
    apply_w(F[dxs], F[V_V], F[V_DX], P[P_ETA], d)
    apply_w(F[dss], F[V_JV], F[V_DS], P[P_IETA], d)
    alpha = min(max_step(F, P, dxs, d), max_step(F, P, dss, d))
    if dtau < 0.0:
        alpha = min(alpha, -sc[SC_TAU] / dtau)
    if dkappa < 0.0:
        alpha = min(alpha, -sc[SC_KAPPA] / dkappa)
    sc[SC_DTAU] = dtau
    sc[SC_DKAPPA] = dkappa
    sc[SC_ALPHA] = alpha


@inline
def corrector_target(F: np.ndarray, P: np.ndarray, sigma_mu: float, d: int) -> None:
    """Write ``z`` with ``lam o z = -lam o lam - dxs_a o dss_a + sigma mu e`` into F[V_DSV].

    On the orthant entries ``o`` is the entrywise product.
    """
    q = P.shape[1]
    jordan(F[V_T1], F[V_LAM], F[V_LAM], q, d)
    jordan(F[V_T2], F[V_DXS_A], F[V_DSS_A], q, d)
    for j in range(q):
        base = j * d
        pt = cone_det(F[V_LAM], j, d)
        for i in range(d):
            F[V_T3, base + i] = -F[V_T1, base + i] - F[V_T2, base + i]
        F[V_T3, base] += sigma_mu
        z0 = F[V_LAM, base] * F[V_T3, base]
        for i in range(1, d):
            z0 -= F[V_LAM, base + i] * F[V_T3, base + i]
        z0 /= pt
        for i in range(1, d):
            F[V_DSV, base + i] = (F[V_T3, base + i] - z0 * F[V_LAM, base + i]) / F[V_LAM, base]
        F[V_DSV, base] = z0
    for e in range(q * d, F.shape[1]):  # orthant entries: lam z = target
        F[V_DSV, e] = (sigma_mu - F[V_T1, e] - F[V_T2, e]) / F[V_LAM, e]
