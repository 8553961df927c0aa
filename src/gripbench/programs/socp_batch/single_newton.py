"""The lane-free kernel's Newton step: scalings, the Schur complement, directions, corrector.

The parts of one iteration of :func:`.ipm_single.single_kernel`, as :mod:`.lane_newton`
for one wrench, built from :mod:`.single_algebra`, inlined when the kernel compiles.
Each part works on the cones (``V``, ``P``) and the orthant entries (``X``) of the
iterate; ``A`` and ``Ao`` are the cones' (flattened) and the orthant entries' rows.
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
    orth_axpy,
    orth_dot,
    orth_mul,
)

__all__ = ["corrector_target", "direction", "scaling", "schur_factor"]

inline = njit(**KERNEL_FLAGS, inline="always")


@inline
def scaling(V: np.ndarray, X: np.ndarray, P: np.ndarray) -> None:
    """Nesterov-Todd scalings ``W = eta (2 v v^T - J)`` of every cone, and ``lam = W u``.

    An orthant entry's scaling is ``sqrt(s / u)``: ``X[V_V]`` holds it, ``X[V_JV]`` its
    inverse and ``X[V_JW]`` its inverse square ``u / s`` (as :func:`.lane_newton.scaling`).
    """
    q, d = V.shape[1], V.shape[2]
    for e in range(X.shape[1]):
        eta = math.sqrt(X[V_S, e] / X[V_U, e])
        X[V_V, e] = eta
        X[V_JV, e] = 1.0 / eta
        X[V_JW, e] = X[V_U, e] / X[V_S, e]
        X[V_LAM, e] = eta * X[V_U, e]
    for j in range(q):
        un = math.sqrt(cone_det(V[V_U], j))
        sn = math.sqrt(cone_det(V[V_S], j))
        dot = 0.0
        for i in range(d):
            dot += V[V_U, j, i] * V[V_S, j, i]
        two_gamma = 2.0 * math.sqrt(0.5 + 0.5 * dot / (un * sn))
        w0 = (V[V_S, j, 0] / sn + V[V_U, j, 0] / un) / two_gamma
        nv = math.sqrt(2.0 * (w0 + 1.0))
        V[V_V, j, 0] = (w0 + 1.0) / nv
        V[V_JV, j, 0] = V[V_V, j, 0]
        V[V_JW, j, 0] = w0
        for i in range(1, d):
            wi = (V[V_S, j, i] / sn - V[V_U, j, i] / un) / two_gamma
            V[V_V, j, i] = wi / nv
            V[V_JV, j, i] = -wi / nv
            V[V_JW, j, i] = -wi
        P[P_ETA, j] = math.sqrt(sn / un)
        P[P_IETA, j] = 1.0 / P[P_ETA, j]
        P[P_IE2, j] = un / sn
    apply_w(V[V_LAM], V[V_V], V[V_U], P[P_ETA])
    for j in range(q):
        ln = math.sqrt(cone_det(V[V_LAM], j))
        P[P_LN, j] = ln
        for i in range(d):
            V[V_LB, j, i] = V[V_LAM, j, i] / ln
        P[P_LBD, j] = 1.0 / (V[V_LB, j, 0] + 1.0)


@inline
def schur_factor(V: np.ndarray, X: np.ndarray, P: np.ndarray, A3: np.ndarray,
                 Ao: np.ndarray, AJA: np.ndarray, AW: np.ndarray, M: np.ndarray,
                 L: np.ndarray) -> bool:
    """Factor ``A W^-2 A^T`` plus a static regularization into ``L``; whether it exists.

    As :func:`.lane_newton.schur_factor`: the regularization starts at ``1e-15`` of the
    largest diagonal entry and is raised while a pivot is not positive, up to ``1e-9``.
    """
    r, q, d = A3.shape
    for k in range(r):
        for j in range(q):
            acc = 0.0
            for i in range(d):
                acc += A3[k, j, i] * V[V_JW, j, i]
            AW[k, j] = acc
    for k in range(r):
        for m in range(k + 1):
            acc = 0.0
            for j in range(q):
                acc += (2.0 * AW[k, j] * AW[m, j] - AJA[k, m, j]) * P[P_IE2, j]
            for e in range(Ao.shape[1]):  # orthant entries: A_ke A_me u_e / s_e
                acc += Ao[k, e] * Ao[m, e] * X[V_JW, e]
            M[k, m] = acc
            M[m, k] = acc
    reg = REG
    while reg <= 1e-9:
        if cholesky(M, L, reg):
            return True
        reg *= 1e3
    return False


@inline
def direction(V: np.ndarray, X: np.ndarray, P: np.ndarray, R: np.ndarray, A: np.ndarray,
              Ao: np.ndarray, L: np.ndarray, sc: np.ndarray, refine: bool, dxs: int,
              dss: int) -> None:
    """One Newton direction for the targets ``V[V_DSV]``, ``X[V_DSV]`` and ``sc[SC_DTK]``.

    As :func:`.lane_newton.direction`. ``sc`` holds the scalars: the right-hand sides'
    scale ``eta_d``, ``dtk``, ``tau``, ``kappa``, ``rg``, ``denom``; the direction's
    ``dtau``, ``dkappa`` and step bound ``alpha`` are written into it.
    """
    q, d = V.shape[1], V.shape[2]
    nd = q * d
    no = X.shape[1]
    flat = V.reshape(V.shape[0], nd)
    etad = sc[SC_ETAD]
    apply_w(V[V_T1], V[V_V], V[V_DSV], P[P_ETA])  # W d_s
    orth_mul(X, V_T1, V_V, V_DSV)
    for e in range(nd):
        flat[V_T1, e] += etad * flat[V_RD, e]
    for e in range(no):
        X[V_T1, e] += etad * X[V_RD, e]
    apply_w(V[V_T2], V[V_JW], V[V_T1], P[P_IE2])  # qv = W^-2 (eta rd + W d_s)
    orth_mul(X, V_T2, V_JW, V_T1)
    mul_a(R[R_RY], A, flat[V_T2], Ao, X, V_T2)
    for k in range(R.shape[1]):
        R[R_RY, k] = -etad * R[R_RP, k] - R[R_RY, k]
    chol_solve(L, R[R_DY], R[R_RY])  # y1
    mul_at(flat[V_T3], X, V_T3, A, Ao, R[R_DY])  # kept: A^T dy is A^T y1 + multiples of A^T y2
    apply_w(V[V_DX], V[V_JW], V[V_T3], P[P_IE2])
    orth_mul(X, V_DX, V_JW, V_T3)
    for e in range(nd):
        flat[V_DX, e] += flat[V_T2, e]  # x1
    for e in range(no):
        X[V_DX, e] += X[V_T2, e]
    dtau = (-etad * sc[SC_RG] + dot(flat[V_C], flat[V_DX]) + orth_dot(X, V_C, V_DX)
            - dot(R[R_B], R[R_DY]) + sc[SC_DTK] / sc[SC_TAU]) / sc[SC_DENOM]
    for e in range(nd):
        flat[V_DX, e] += dtau * flat[V_X2, e]
    orth_axpy(X, V_DX, dtau, V_X2)
    for k in range(R.shape[1]):
        R[R_DY, k] += dtau * R[R_Y2, k]
    if refine:  # one step of iterative refinement of the primal rows
        mul_a(R[R_RY], A, flat[V_DX], Ao, X, V_DX)
        for k in range(R.shape[1]):
            R[R_RY, k] = -(R[R_RY, k] - R[R_B, k] * dtau + etad * R[R_RP, k])
        chol_solve(L, R[R_EY], R[R_RY])
        mul_at(flat[V_T1], X, V_T1, A, Ao, R[R_EY])
        apply_w(V[V_T2], V[V_JW], V[V_T1], P[P_IE2])  # e_x
        orth_mul(X, V_T2, V_JW, V_T1)
        e_tau = (dot(flat[V_C], flat[V_T2]) + orth_dot(X, V_C, V_T2)
                 - dot(R[R_B], R[R_EY])) / sc[SC_DENOM]
        dtau += e_tau
        for e in range(nd):
            flat[V_DX, e] += flat[V_T2, e] + e_tau * flat[V_X2, e]
        for e in range(no):
            X[V_DX, e] += X[V_T2, e] + e_tau * X[V_X2, e]
        for k in range(R.shape[1]):
            R[R_DY, k] += R[R_EY, k] + e_tau * R[R_Y2, k]
    dkappa = (sc[SC_DTK] - sc[SC_KAPPA] * dtau) / sc[SC_TAU]
    # A^T dy without a product: dy = y1 (+ e_y) + dtau y2
    for e in range(nd):
        flat[V_T3, e] += dtau * flat[V_ATY2, e]
    orth_axpy(X, V_T3, dtau, V_ATY2)
    if refine:
        for e in range(nd):
            flat[V_T3, e] += flat[V_T1, e]
        orth_axpy(X, V_T3, 1.0, V_T1)
    for e in range(nd):
        flat[V_DS, e] = flat[V_C, e] * dtau - etad * flat[V_RD, e] - flat[V_T3, e]
    for e in range(no):
        X[V_DS, e] = X[V_C, e] * dtau - etad * X[V_RD, e] - X[V_T3, e]
    apply_w(V[dxs], V[V_V], V[V_DX], P[P_ETA])
    orth_mul(X, dxs, V_V, V_DX)
    apply_w(V[dss], V[V_JV], V[V_DS], P[P_IETA])
    orth_mul(X, dss, V_JV, V_DS)
    alpha = min(max_step(V, X, P, dxs), max_step(V, X, P, dss))
    if dtau < 0.0:
        alpha = min(alpha, -sc[SC_TAU] / dtau)
    if dkappa < 0.0:
        alpha = min(alpha, -sc[SC_KAPPA] / dkappa)
    sc[SC_DTAU] = dtau
    sc[SC_DKAPPA] = dkappa
    sc[SC_ALPHA] = alpha


@inline
def corrector_target(V: np.ndarray, X: np.ndarray, sigma_mu: float) -> None:
    """Write ``z`` with ``lam o z = -lam o lam - dxs_a o dss_a + sigma mu e`` into V[V_DSV].

    The orthant entries' ``z`` into ``X[V_DSV]`` (there ``o`` is the entrywise product).
    """
    q, d = V.shape[1], V.shape[2]
    for e in range(X.shape[1]):  # orthant entries: lam z = target
        X[V_DSV, e] = (sigma_mu - X[V_LAM, e] * X[V_LAM, e]
                       - X[V_DXS_A, e] * X[V_DSS_A, e]) / X[V_LAM, e]
    jordan(V[V_T1], V[V_LAM], V[V_LAM])
    jordan(V[V_T2], V[V_DXS_A], V[V_DSS_A])
    for j in range(q):
        pt = cone_det(V[V_LAM], j)
        for i in range(d):
            V[V_T3, j, i] = -V[V_T1, j, i] - V[V_T2, j, i]
        V[V_T3, j, 0] += sigma_mu
        z0 = V[V_LAM, j, 0] * V[V_T3, j, 0]
        for i in range(1, d):
            z0 -= V[V_LAM, j, i] * V[V_T3, j, i]
        z0 /= pt
        for i in range(1, d):
            V[V_DSV, j, i] = (V[V_T3, j, i] - z0 * V[V_LAM, j, i]) / V[V_LAM, j, 0]
        V[V_DSV, j, 0] = z0

