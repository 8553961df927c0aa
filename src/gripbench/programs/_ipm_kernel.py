"""The batch interior-point method of :mod:`._batch_ipm`, compiled: one wrench at a time.

The numpy version steps all wrenches together as array operations over the wrench axis;
each of its steps is a few dozen passes over ``(d, q, n)`` arrays, and for the small cones of
a grasp those passes, not the arithmetic, set the time. This module runs the same method
(homogeneous self-dual embedding, Nesterov-Todd scaling, Mehrotra's predictor-corrector, the
same start, step rule, iterative refinement and stopping tests) as one compiled loop per
wrench. The numpy version stays the reference it is tested against.

Layout. The vectors of one wrench's iteration live in three stacked work arrays, allocated
once per batch and addressed by the row constants below: cone vectors ``V`` (rows, q, d),
per-cone scalars ``P`` (rows, q) and equality-row vectors ``R`` (rows, r). The helpers take
these few arrays and row numbers, not one array per vector: every array a compiled call
passes costs two reference-count updates, which for vectors of a dozen entries cost more
than the arithmetic.

numba compiles :func:`hsde_kernel` on its first call ever and caches the machine code beside
this file (``cache=True``), so later processes load it instead of compiling it again. numba is
imported only here, when the batch backend first solves.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["hsde_kernel"]

_REG = 1e-15
_STEP = 0.99

# rows of the cone-vector work array V
_U, _S, _RD, _YS, _V, _JV, _JW, _LAM, _LB, _X2, _WC, _DX, _DS = range(13)
_DXS, _DSS, _DXS_A, _DSS_A, _T1, _T2, _T3, _DSV, _C, _S0 = range(13, 23)
_NV = 23
# rows of the per-cone scalars P: eta, 1 / eta, eta^-2, sqrt(det lam), 1 / (lam_bar_0 + 1)
_ETA, _IETA, _IE2, _LN, _LBD = range(5)
_NP = 5
# rows of the equality-row vectors R
_Y, _RP, _Y2, _DY, _RY, _EY, _Y0, _B = range(8)
_NR = 8

_jit = njit(cache=True, nogil=True, error_model="numpy",
            fastmath={"reassoc", "contract", "nsz"})
"""Compiled, cached; sums may be reassociated (vectorized), never assumed free of nan/inf."""


@_jit
def _vdot(V: np.ndarray, a: int, b: int) -> float:
    """Return ``V[a]^T V[b]``."""
    acc = 0.0
    for j in range(V.shape[1]):
        for i in range(V.shape[2]):
            acc += V[a, j, i] * V[b, j, i]
    return acc


@_jit
def _rdot(R: np.ndarray, a: int, b: int) -> float:
    """Return ``R[a]^T R[b]``."""
    acc = 0.0
    for k in range(R.shape[1]):
        acc += R[a, k] * R[b, k]
    return acc


@_jit
def _det(V: np.ndarray, a: int, j: int) -> float:
    """Return ``x_0^2 - ||x_1||^2`` of cone ``j`` of ``V[a]``, as a product."""
    s = 0.0
    for i in range(1, V.shape[2]):
        s += V[a, j, i] * V[a, j, i]
    s = math.sqrt(s)
    return (V[a, j, 0] - s) * (V[a, j, 0] + s)


@_jit
def _into_cone(V: np.ndarray, a: int) -> None:
    """Shift ``V[a]`` along ``e`` into every cone's interior (by ``1 + ||x_1|| - x_0``)."""
    for j in range(V.shape[1]):
        s = 0.0
        for i in range(1, V.shape[2]):
            s += V[a, j, i] * V[a, j, i]
        gap = math.sqrt(s) - V[a, j, 0]
        if gap >= 0.0:
            V[a, j, 0] += 1.0 + gap


@_jit
def _apply(V: np.ndarray, P: np.ndarray, out: int, a: int, z: int, scale: int) -> None:
    """``V[out] = P[scale] (2 V[a] (V[a]^T V[z]) - J V[z])`` per cone: W, W^-1 or W^-2."""
    d = V.shape[2]
    for j in range(V.shape[1]):
        dot = 0.0
        for i in range(d):
            dot += V[a, j, i] * V[z, j, i]
        sj = P[scale, j]
        two = 2.0 * dot
        V[out, j, 0] = sj * (two * V[a, j, 0] - V[z, j, 0])
        for i in range(1, d):
            V[out, j, i] = sj * (two * V[a, j, i] + V[z, j, i])


@_jit
def _at(V: np.ndarray, R: np.ndarray, A3: np.ndarray, out: int, y: int) -> None:
    """``V[out] = A^T R[y]``."""
    q, d = V.shape[1], V.shape[2]
    yk = R[y, 0]
    for j in range(q):
        for i in range(d):
            V[out, j, i] = A3[0, j, i] * yk
    for k in range(1, A3.shape[0]):
        yk = R[y, k]
        for j in range(q):
            for i in range(d):
                V[out, j, i] += A3[k, j, i] * yk


@_jit
def _a(R: np.ndarray, V: np.ndarray, A3: np.ndarray, out: int, x: int) -> None:
    """``R[out] = A V[x]``."""
    for k in range(A3.shape[0]):
        acc = 0.0
        for j in range(V.shape[1]):
            for i in range(V.shape[2]):
                acc += A3[k, j, i] * V[x, j, i]
        R[out, k] = acc


@_jit
def _chol_solve(L: np.ndarray, R: np.ndarray, out: int, rhs: int) -> None:
    """``R[out] = M^-1 R[rhs]`` from the factor of :func:`_cholesky` (inverse diagonal)."""
    r = L.shape[0]
    for k in range(r):
        acc = R[rhs, k]
        for i in range(k):
            acc -= L[k, i] * R[out, i]
        R[out, k] = acc * L[k, k]
    for k in range(r - 1, -1, -1):
        acc = R[out, k]
        for i in range(k + 1, r):
            acc -= L[i, k] * R[out, i]
        R[out, k] = acc * L[k, k]


@_jit
def _max_step(V: np.ndarray, P: np.ndarray, dirn: int) -> float:
    """Return the largest ``t`` with ``lam + t V[dirn]`` in every cone (inf if none).

    The line search of ECOS: with ``rho = P(lam^-1/2) dirn``, cone ``j`` holds while
    ``1 + t (rho_0 - ||rho_1||) >= 0``.
    """
    d = V.shape[2]
    worst = -np.inf
    for j in range(V.shape[1]):
        prod = V[_LB, j, 0] * V[dirn, j, 0]
        for i in range(1, d):
            prod -= V[_LB, j, i] * V[dirn, j, i]
        f = (prod + V[dirn, j, 0]) * P[_LBD, j]
        nrm = 0.0
        for i in range(1, d):
            e = V[dirn, j, i] - f * V[_LB, j, i]
            nrm += e * e
        w = (math.sqrt(nrm) - prod) / P[_LN, j]
        if w > worst:
            worst = w
    if worst > 0.0:
        return 1.0 / worst
    return np.inf


@_jit
def _jordan(V: np.ndarray, out: int, a: int, b: int) -> None:
    """``V[out] = V[a] o V[b]`` per cone (the Jordan product)."""
    for j in range(V.shape[1]):
        dot = 0.0
        for i in range(V.shape[2]):
            dot += V[a, j, i] * V[b, j, i]
        for i in range(1, V.shape[2]):
            V[out, j, i] = V[a, j, 0] * V[b, j, i] + V[b, j, 0] * V[a, j, i]
        V[out, j, 0] = dot


@_jit
def _scaling(V: np.ndarray, P: np.ndarray) -> None:
    """Nesterov-Todd scalings ``W = eta (2 v v^T - J)`` of every cone, and ``lam = W u``."""
    d = V.shape[2]
    for j in range(V.shape[1]):
        un = math.sqrt(_det(V, _U, j))
        sn = math.sqrt(_det(V, _S, j))
        dot = 0.0
        for i in range(d):
            dot += (V[_U, j, i] / un) * (V[_S, j, i] / sn)
        two_gamma = 2.0 * math.sqrt(0.5 + 0.5 * dot)
        # w = (sb + J ub) / (2 gamma): P(w) ub = sb, det(w) = 1; v = (w + e) / sqrt(2 (w_0 + 1))
        w0 = (V[_S, j, 0] / sn + V[_U, j, 0] / un) / two_gamma
        nv = math.sqrt(2.0 * (w0 + 1.0))
        V[_V, j, 0] = (w0 + 1.0) / nv
        V[_JV, j, 0] = V[_V, j, 0]
        V[_JW, j, 0] = w0
        for i in range(1, d):
            wi = (V[_S, j, i] / sn - V[_U, j, i] / un) / two_gamma
            V[_V, j, i] = wi / nv
            V[_JV, j, i] = -wi / nv
            V[_JW, j, i] = -wi
        P[_ETA, j] = math.sqrt(sn / un)
        P[_IETA, j] = 1.0 / P[_ETA, j]
        P[_IE2, j] = un / sn
    _apply(V, P, _LAM, _V, _U, _ETA)
    for j in range(V.shape[1]):
        ln = math.sqrt(_det(V, _LAM, j))
        P[_LN, j] = ln
        for i in range(d):
            V[_LB, j, i] = V[_LAM, j, i] / ln
        P[_LBD, j] = 1.0 / (V[_LB, j, 0] + 1.0)


@_jit
def _schur_factor(V: np.ndarray, P: np.ndarray, A3: np.ndarray, AJA: np.ndarray,
                  AW: np.ndarray, M: np.ndarray, L: np.ndarray) -> bool:
    """Factor ``A W^-2 A^T`` (plus a static regularization) into ``L``; False if not PD.

    ``W_j^-2 = eta_j^-2 (2 (J w_j)(J w_j)^T - J)``, so with ``AW[k, j] = A_kj^T J w_j`` and
    the constant ``AJA[k, m, j] = A_kj^T J A_mj`` an entry is a sum over the cones.
    """
    r, q, d = A3.shape
    for k in range(r):
        for j in range(q):
            acc = 0.0
            for i in range(d):
                acc += A3[k, j, i] * V[_JW, j, i]
            AW[k, j] = acc
    for k in range(r):
        for m in range(k + 1):
            acc = 0.0
            for j in range(q):
                acc += (2.0 * AW[k, j] * AW[m, j] - AJA[k, m, j]) * P[_IE2, j]
            M[k, m] = acc
            M[m, k] = acc
    big = 0.0
    for k in range(r):
        big = max(big, M[k, k])
    # static regularization (degenerate optima make M singular to rounding), raised
    # when the factorization meets a pivot that is not positive
    reg = _REG
    while reg <= 1e-9:
        if _cholesky(M, L, reg * big):
            return True
        reg *= 1e3
    return False


@_jit
def _cholesky(M: np.ndarray, L: np.ndarray, shift: float) -> bool:
    """Factor ``M + shift I`` into ``L`` (lower); False at a pivot that is not positive.

    The diagonal of ``L`` holds the factor's inverse diagonal (see :func:`_chol_solve`).
    """
    r = M.shape[0]
    for k in range(r):
        acc = M[k, k] + shift
        for i in range(k):
            acc -= L[k, i] * L[k, i]
        if not acc > 0.0:
            return False
        inv = 1.0 / math.sqrt(acc)
        L[k, k] = inv
        for m in range(k + 1, r):
            acc2 = M[m, k]
            for i in range(k):
                acc2 -= L[m, i] * L[k, i]
            L[m, k] = acc2 * inv
    return True


@_jit
def _direction(V: np.ndarray, P: np.ndarray, R: np.ndarray, A3: np.ndarray, L: np.ndarray,
               eta: float, d_tk: float, refine: bool, rg: float, tau: float, kappa: float,
               denom: float, dxs: int, dss: int) -> tuple[float, float, float]:
    """One Newton direction for the targets ``V[_DSV]`` (scaled) and ``d_tk``.

    Writes ``dx``, ``ds`` (V) and ``dy`` (R), their scaled forms into ``V[dxs]``, ``V[dss]``;
    returns ``(dtau, dkappa, alpha)``, ``alpha`` the largest step that keeps every cone.
    """
    q, d = V.shape[1], V.shape[2]
    r = A3.shape[0]
    _apply(V, P, _T1, _V, _DSV, _ETA)  # W d_s
    for j in range(q):
        for i in range(d):
            V[_T1, j, i] += eta * V[_RD, j, i]
    _apply(V, P, _T2, _JW, _T1, _IE2)  # qv = W^-2 (eta rd + W d_s)
    _a(R, V, A3, _RY, _T2)
    for k in range(r):
        R[_RY, k] = -eta * R[_RP, k] - R[_RY, k]
    _chol_solve(L, R, _DY, _RY)  # y1
    _at(V, R, A3, _T1, _DY)
    _apply(V, P, _DX, _JW, _T1, _IE2)
    for j in range(q):
        for i in range(d):
            V[_DX, j, i] += V[_T2, j, i]  # x1
    dtau = (-eta * rg + _vdot(V, _C, _DX) - _rdot(R, _B, _DY) + d_tk / tau) / denom
    for j in range(q):
        for i in range(d):
            V[_DX, j, i] += dtau * V[_X2, j, i]
    for k in range(r):
        R[_DY, k] += dtau * R[_Y2, k]
    if refine:  # one step of iterative refinement of the primal rows
        _a(R, V, A3, _RY, _DX)
        for k in range(r):
            R[_RY, k] = -(R[_RY, k] - R[_B, k] * dtau + eta * R[_RP, k])
        _chol_solve(L, R, _EY, _RY)
        _at(V, R, A3, _T1, _EY)
        _apply(V, P, _T2, _JW, _T1, _IE2)  # e_x
        e_tau = (_vdot(V, _C, _T2) - _rdot(R, _B, _EY)) / denom
        dtau += e_tau
        for j in range(q):
            for i in range(d):
                V[_DX, j, i] += V[_T2, j, i] + e_tau * V[_X2, j, i]
        for k in range(r):
            R[_DY, k] += R[_EY, k] + e_tau * R[_Y2, k]
    dkappa = (d_tk - kappa * dtau) / tau
    _at(V, R, A3, _T1, _DY)
    for j in range(q):
        for i in range(d):
            V[_DS, j, i] = V[_C, j, i] * dtau - eta * V[_RD, j, i] - V[_T1, j, i]
    _apply(V, P, dxs, _V, _DX, _ETA)
    _apply(V, P, dss, _JV, _DS, _IETA)
    alpha = min(_max_step(V, P, dxs), _max_step(V, P, dss))
    if dtau < 0.0:
        alpha = min(alpha, -tau / dtau)
    if dkappa < 0.0:
        alpha = min(alpha, -kappa / dkappa)
    return dtau, dkappa, alpha


@_jit
def _corrector_target(V: np.ndarray, sigma_mu: float) -> None:
    """Write ``z`` with ``lam o z = -lam o lam - dxs_a o dss_a + sigma mu e`` into V[_DSV].

    The corrector's complementarity target: centring plus Mehrotra's second-order term.
    """
    q, d = V.shape[1], V.shape[2]
    _jordan(V, _T1, _LAM, _LAM)
    _jordan(V, _T2, _DXS_A, _DSS_A)
    for j in range(q):
        for i in range(d):
            V[_T3, j, i] = -V[_T1, j, i] - V[_T2, j, i]
        V[_T3, j, 0] += sigma_mu
        z0 = V[_LAM, j, 0] * V[_T3, j, 0]
        for i in range(1, d):
            z0 -= V[_LAM, j, i] * V[_T3, j, i]
        z0 /= _det(V, _LAM, j)
        for i in range(1, d):
            V[_DSV, j, i] = (V[_T3, j, i] - z0 * V[_LAM, j, i]) / V[_LAM, j, 0]
        V[_DSV, j, 0] = z0


@_jit
def hsde_kernel(
    A3: np.ndarray, c3: np.ndarray, B: np.ndarray, tol: float, max_iter: int,
    code: np.ndarray, U: np.ndarray, objective: np.ndarray, iterations: np.ndarray,
    primal_residual: np.ndarray, dual_residual: np.ndarray, gap_out: np.ndarray,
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
    code, U, objective, iterations, primal_residual, dual_residual, gap_out : ndarray
        Outputs per wrench (``U`` is (n, q, d)), written in place with the meanings of
        :class:`._batch_ipm.BatchResult` (codes 0 optimal, 1 unbalanceable, 2 failed);
        entries of a wrench that did not stop optimal are left as they were, except
        ``gap_out`` of an unbalanceable one (its Farkas ratio).
    """
    r, q, d = A3.shape
    nu = q + 1.0
    V = np.zeros((_NV, q, d))
    P = np.zeros((_NP, q))
    R = np.zeros((_NR, r))
    M = np.zeros((r, r))
    L = np.zeros((r, r))
    AW = np.zeros((r, q))
    AJA = np.zeros((r, r, q))
    for k in range(r):
        for m in range(r):
            for j in range(q):
                acc = A3[k, j, 0] * A3[m, j, 0]
                for i in range(1, d):
                    acc -= A3[k, j, i] * A3[m, j, i]
                AJA[k, m, j] = acc
    V[_C] = c3
    cnorm = max(math.sqrt(_vdot(V, _C, _C)), 1e-300)
    # ECOS's start: y = A c and s = c - A^T y (A has orthonormal rows), pushed inside
    _a(R, V, A3, _Y0, _C)
    _at(V, R, A3, _S0, _Y0)
    for j in range(q):
        for i in range(d):
            V[_S0, j, i] = V[_C, j, i] - V[_S0, j, i]
    _into_cone(V, _S0)
    for w in range(B.shape[0]):
        R[_B] = B[w]
        _at(V, R, A3, _U, _B)  # least-norm u
        _into_cone(V, _U)
        V[_S] = V[_S0]
        R[_Y] = R[_Y0]
        tau = 1.0
        kappa = 1.0
        for step_no in range(max_iter + 1):
            cu = _vdot(V, _C, _U)
            by = _rdot(R, _B, _Y)
            _a(R, V, A3, _RP, _U)
            for k in range(r):
                R[_RP, k] -= R[_B, k] * tau
            _at(V, R, A3, _YS, _Y)
            for j in range(q):
                for i in range(d):
                    V[_YS, j, i] += V[_S, j, i]
                    V[_RD, j, i] = V[_YS, j, i] - V[_C, j, i] * tau
            rg = by - cu - kappa
            ys_norm = math.sqrt(_vdot(V, _YS, _YS))
            pres = math.sqrt(_rdot(R, _RP, _RP)) / max(tau, math.sqrt(_vdot(V, _U, _U)))
            dres = math.sqrt(_vdot(V, _RD, _RD)) / max(tau * cnorm, ys_norm)
            gap = abs(cu - by) / max(max(abs(cu), abs(by)), 1e-300)
            optimal = pres <= tol and dres <= tol and gap <= tol
            infeasible = by > 0.0 and ys_norm <= tol * by and not optimal
            if optimal or infeasible or not math.isfinite(tau) or step_no == max_iter:
                iterations[w] = step_no
                if optimal:
                    code[w] = 0
                    primal_residual[w] = pres
                    dual_residual[w] = dres
                    gap_out[w] = gap
                    for j in range(q):
                        for i in range(d):
                            U[w, j, i] = V[_U, j, i] / tau
                    objective[w] = cu / tau
                elif infeasible:
                    code[w] = 1
                    gap_out[w] = ys_norm / by
                else:
                    code[w] = 2
                break
            mu = (_vdot(V, _U, _S) + tau * kappa) / nu
            _scaling(V, P)
            if not _schur_factor(V, P, A3, AJA, AW, M, L):
                tau = np.nan  # a breakdown: stops this wrench as not converged
                continue
            # the tau column: M y2 = b + A W^-2 c
            _apply(V, P, _WC, _JW, _C, _IE2)
            _a(R, V, A3, _RY, _WC)
            for k in range(r):
                R[_RY, k] += R[_B, k]
            _chol_solve(L, R, _Y2, _RY)
            _at(V, R, A3, _T1, _Y2)
            _apply(V, P, _X2, _JW, _T1, _IE2)
            for j in range(q):
                for i in range(d):
                    V[_X2, j, i] -= V[_WC, j, i]
            denom = _rdot(R, _B, _Y2) - _vdot(V, _C, _X2) + kappa / tau
            # predictor (affine) step: W d_s = -s, i.e. d_s = -lam
            for j in range(q):
                for i in range(d):
                    V[_DSV, j, i] = -V[_LAM, j, i]
            dtau_a, dkappa_a, alpha_a = _direction(
                V, P, R, A3, L, 1.0, -tau * kappa, False, rg, tau, kappa, denom,
                _DXS_A, _DSS_A)
            sigma = (1.0 - min(alpha_a, 1.0)) ** 3
            # corrector: centring plus Mehrotra's second-order term
            _corrector_target(V, sigma * mu)
            d_tk = sigma * mu - tau * kappa - dtau_a * dkappa_a
            dtau, dkappa, alpha = _direction(
                V, P, R, A3, L, 1.0 - sigma, d_tk, True, rg, tau, kappa, denom, _DXS, _DSS)
            step = min(1.0, _STEP * alpha)
            if not (math.isfinite(step) and math.isfinite(dtau) and math.isfinite(dkappa)):
                tau = np.nan
                continue
            for j in range(q):
                for i in range(d):
                    V[_U, j, i] += step * V[_DX, j, i]
                    V[_S, j, i] += step * V[_DS, j, i]
            for k in range(r):
                R[_Y, k] += step * R[_DY, k]
            tau += step * dtau
            kappa += step * dkappa
