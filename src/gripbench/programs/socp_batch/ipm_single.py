"""The interior-point method of :mod:`.ipm_kernel` for one wrench, without lanes.

:func:`.ipm_kernel.hsde_kernel` runs :data:`~.ipm_kernel.LANES` wrenches side by side:
every operation loops over the lanes innermost, and that loop's overhead, paid once per
cone entry and equilibrium row, is what a batch shares among its wrenches. One wrench in
one lane pays all of it alone (about 8x a batch's time per wrench). This kernel runs the
same method (homogeneous self-dual embedding, Nesterov-Todd scaling, Mehrotra's
predictor-corrector, the same start, static regularization, step rule, iterative refinement
and stopping tests) for a single right-hand side, with the cone entries innermost and the
equilibrium rows flattened over the cones, so that its loops run over whole vectors.

Layout: cone vectors in ``V`` (rows, q, d), per-cone scalars in ``P`` (rows, q) and
equality-row vectors in ``R`` (rows, r), addressed by the row constants below; the output
row has the columns of :mod:`.ipm_columns`.

:func:`solve_packed` is the entry: one call per wrench, the grasp's constants in one array
(:func:`single_pack`), the forces computed in the same call. numba compiles it on its first
call ever and caches the machine code beside this file (``cache=True``).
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

__all__ = ["aja", "single_kernel", "single_pack", "solve_packed"]

_REG = 1e-15
_STEP = 0.99

# rows of the cone-vector work array V
_U, _S, _RD, _YS, _V, _JV, _JW, _LAM, _LB, _X2, _WC, _DX, _DS = range(13)
_DXS, _DSS, _DXS_A, _DSS_A, _T1, _T2, _T3, _DSV, _C = range(13, 22)
_NV = 22
# rows of the per-cone scalars P
_ETA, _IETA, _IE2, _LN, _LBD, _PT = range(6)
_NP = 6
# rows of the equality-row vectors R
_Y, _RP, _Y2, _DY, _RY, _EY, _B = range(7)
_NR = 7
# the scalars of _direction (its inputs, then its outputs)
_SC_ETAD, _SC_DTK, _SC_TAU, _SC_KAPPA, _SC_RG, _SC_DENOM = range(6)
_SC_DTAU, _SC_DKAPPA, _SC_ALPHA = range(6, 9)
_NSC = 9

_FLAGS = {"cache": True, "nogil": True, "error_model": "numpy",
          "fastmath": {"reassoc", "contract", "nsz"}}
_jit = njit(**_FLAGS, inline="always")


@_jit
def _dot(x: np.ndarray, y: np.ndarray) -> float:
    """``x^T y`` of two flat vectors."""
    acc = 0.0
    for e in range(x.shape[0]):
        acc += x[e] * y[e]
    return acc


@_jit
def _det(x: np.ndarray, j: int) -> float:
    """``x_0^2 - ||x_1||^2`` of cone ``j`` of ``x`` (q, d), as a product."""
    nrm = 0.0
    for i in range(1, x.shape[1]):
        nrm += x[j, i] * x[j, i]
    s = math.sqrt(nrm)
    return (x[j, 0] - s) * (x[j, 0] + s)


@_jit
def _apply(out: np.ndarray, a: np.ndarray, z: np.ndarray, scale: np.ndarray) -> None:
    """``out = scale (2 a (a^T z) - J z)`` per cone: W, W^-1 or W^-2."""
    for j in range(a.shape[0]):
        t = 0.0
        for i in range(a.shape[1]):
            t += a[j, i] * z[j, i]
        out[j, 0] = scale[j] * (2.0 * t * a[j, 0] - z[j, 0])
        for i in range(1, a.shape[1]):
            out[j, i] = scale[j] * (2.0 * t * a[j, i] + z[j, i])


@_jit
def _at(out: np.ndarray, A: np.ndarray, y: np.ndarray) -> None:
    """``out = A^T y`` for ``A`` (r, q * d) and flat ``out``."""
    for e in range(A.shape[1]):
        out[e] = A[0, e] * y[0]
    for k in range(1, A.shape[0]):
        yk = y[k]
        for e in range(A.shape[1]):
            out[e] += A[k, e] * yk


@_jit
def _a(out: np.ndarray, A: np.ndarray, x: np.ndarray) -> None:
    """``out = A x`` for ``A`` (r, q * d) and flat ``x``."""
    for k in range(A.shape[0]):
        acc = 0.0
        for e in range(A.shape[1]):
            acc += A[k, e] * x[e]
        out[k] = acc


@_jit
def _cholesky(M: np.ndarray, L: np.ndarray, shift: float) -> bool:
    """Factor ``M + shift * max(diag M) I`` into ``L``; whether every pivot was positive.

    The diagonal of ``L`` holds the factor's inverse diagonal (see :func:`_chol_solve`).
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


@_jit
def _chol_solve(L: np.ndarray, out: np.ndarray, rhs: np.ndarray) -> None:
    """``out = M^-1 rhs`` from the factor of :func:`_cholesky` (inverse diagonal)."""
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


@_jit
def _max_step(V: np.ndarray, P: np.ndarray, dirn: int) -> float:
    """Return the largest ``t`` keeping ``lam + t V[dirn]`` in every cone (inf: none).

    ECOS's line search, as :func:`.ipm_kernel._max_step`.
    """
    d = V.shape[2]
    top = -np.inf
    for j in range(V.shape[1]):
        prod = V[_LB, j, 0] * V[dirn, j, 0]
        for i in range(1, d):
            prod -= V[_LB, j, i] * V[dirn, j, i]
        f = (prod + V[dirn, j, 0]) * P[_LBD, j]
        nrm = 0.0
        for i in range(1, d):
            e = V[dirn, j, i] - f * V[_LB, j, i]
            nrm += e * e
        top = max(top, (math.sqrt(nrm) - prod) / P[_LN, j])
    return 1.0 / top if top > 0.0 else np.inf


@_jit
def _jordan(out: np.ndarray, a: np.ndarray, b: np.ndarray) -> None:
    """``out = a o b`` per cone (the Jordan product)."""
    for j in range(a.shape[0]):
        acc = 0.0
        for i in range(a.shape[1]):
            acc += a[j, i] * b[j, i]
        for i in range(1, a.shape[1]):
            out[j, i] = a[j, 0] * b[j, i] + b[j, 0] * a[j, i]
        out[j, 0] = acc


@_jit
def _scaling(V: np.ndarray, P: np.ndarray) -> None:
    """Nesterov-Todd scalings ``W = eta (2 v v^T - J)`` of every cone, and ``lam = W u``."""
    q, d = V.shape[1], V.shape[2]
    for j in range(q):
        un = math.sqrt(_det(V[_U], j))
        sn = math.sqrt(_det(V[_S], j))
        dot = 0.0
        for i in range(d):
            dot += V[_U, j, i] * V[_S, j, i]
        two_gamma = 2.0 * math.sqrt(0.5 + 0.5 * dot / (un * sn))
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
    _apply(V[_LAM], V[_V], V[_U], P[_ETA])
    for j in range(q):
        ln = math.sqrt(_det(V[_LAM], j))
        P[_LN, j] = ln
        for i in range(d):
            V[_LB, j, i] = V[_LAM, j, i] / ln
        P[_LBD, j] = 1.0 / (V[_LB, j, 0] + 1.0)


@_jit
def _schur_factor(V: np.ndarray, P: np.ndarray, A3: np.ndarray, AJA: np.ndarray,
                  AW: np.ndarray, M: np.ndarray, L: np.ndarray) -> bool:
    """Factor ``A W^-2 A^T`` plus a static regularization into ``L``; whether it exists.

    As :func:`.ipm_kernel._schur_factor`: the regularization starts at ``1e-15`` of the
    largest diagonal entry and is raised while a pivot is not positive, up to ``1e-9``.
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
    reg = _REG
    while reg <= 1e-9:
        if _cholesky(M, L, reg):
            return True
        reg *= 1e3
    return False


@_jit
def _direction(V: np.ndarray, P: np.ndarray, R: np.ndarray, A: np.ndarray, L: np.ndarray,
               sc: np.ndarray, refine: bool, dxs: int, dss: int) -> None:
    """One Newton direction for the targets ``V[_DSV]`` and ``sc[_DTK]`` (see the batch one).

    ``sc`` holds the scalars: the right-hand sides' scale ``eta_d``, ``dtk``, ``tau``,
    ``kappa``, ``rg``, ``denom``; the direction's ``dtau``, ``dkappa`` and step bound
    ``alpha`` are written into it.
    """
    q, d = V.shape[1], V.shape[2]
    nd = q * d
    flat = V.reshape(V.shape[0], nd)
    etad = sc[_SC_ETAD]
    _apply(V[_T1], V[_V], V[_DSV], P[_ETA])  # W d_s
    for e in range(nd):
        flat[_T1, e] += etad * flat[_RD, e]
    _apply(V[_T2], V[_JW], V[_T1], P[_IE2])  # qv = W^-2 (eta rd + W d_s)
    _a(R[_RY], A, flat[_T2])
    for k in range(R.shape[1]):
        R[_RY, k] = -etad * R[_RP, k] - R[_RY, k]
    _chol_solve(L, R[_DY], R[_RY])  # y1
    _at(flat[_T1], A, R[_DY])
    _apply(V[_DX], V[_JW], V[_T1], P[_IE2])
    for e in range(nd):
        flat[_DX, e] += flat[_T2, e]  # x1
    dtau = (-etad * sc[_SC_RG] + _dot(flat[_C], flat[_DX]) - _dot(R[_B], R[_DY])
            + sc[_SC_DTK] / sc[_SC_TAU]) / sc[_SC_DENOM]
    for e in range(nd):
        flat[_DX, e] += dtau * flat[_X2, e]
    for k in range(R.shape[1]):
        R[_DY, k] += dtau * R[_Y2, k]
    if refine:  # one step of iterative refinement of the primal rows
        _a(R[_RY], A, flat[_DX])
        for k in range(R.shape[1]):
            R[_RY, k] = -(R[_RY, k] - R[_B, k] * dtau + etad * R[_RP, k])
        _chol_solve(L, R[_EY], R[_RY])
        _at(flat[_T1], A, R[_EY])
        _apply(V[_T2], V[_JW], V[_T1], P[_IE2])  # e_x
        e_tau = (_dot(flat[_C], flat[_T2]) - _dot(R[_B], R[_EY])) / sc[_SC_DENOM]
        dtau += e_tau
        for e in range(nd):
            flat[_DX, e] += flat[_T2, e] + e_tau * flat[_X2, e]
        for k in range(R.shape[1]):
            R[_DY, k] += R[_EY, k] + e_tau * R[_Y2, k]
    dkappa = (sc[_SC_DTK] - sc[_SC_KAPPA] * dtau) / sc[_SC_TAU]
    _at(flat[_T1], A, R[_DY])
    for e in range(nd):
        flat[_DS, e] = flat[_C, e] * dtau - etad * flat[_RD, e] - flat[_T1, e]
    _apply(V[dxs], V[_V], V[_DX], P[_ETA])
    _apply(V[dss], V[_JV], V[_DS], P[_IETA])
    alpha = min(_max_step(V, P, dxs), _max_step(V, P, dss))
    if dtau < 0.0:
        alpha = min(alpha, -sc[_SC_TAU] / dtau)
    if dkappa < 0.0:
        alpha = min(alpha, -sc[_SC_KAPPA] / dkappa)
    sc[_SC_DTAU] = dtau
    sc[_SC_DKAPPA] = dkappa
    sc[_SC_ALPHA] = alpha



@_jit
def _corrector_target(V: np.ndarray, sigma_mu: float) -> None:
    """Write ``z`` with ``lam o z = -lam o lam - dxs_a o dss_a + sigma mu e`` into V[_DSV]."""
    q, d = V.shape[1], V.shape[2]
    _jordan(V[_T1], V[_LAM], V[_LAM])
    _jordan(V[_T2], V[_DXS_A], V[_DSS_A])
    for j in range(q):
        pt = _det(V[_LAM], j)
        for i in range(d):
            V[_T3, j, i] = -V[_T1, j, i] - V[_T2, j, i]
        V[_T3, j, 0] += sigma_mu
        z0 = V[_LAM, j, 0] * V[_T3, j, 0]
        for i in range(1, d):
            z0 -= V[_LAM, j, i] * V[_T3, j, i]
        z0 /= pt
        for i in range(1, d):
            V[_DSV, j, i] = (V[_T3, j, i] - z0 * V[_LAM, j, i]) / V[_LAM, j, 0]
        V[_DSV, j, 0] = z0


@_jit
def _into_cone(x: np.ndarray) -> None:
    """Shift every cone of ``x`` (q, d) along ``e`` into its interior where it is not."""
    for j in range(x.shape[0]):
        nrm = 0.0
        for i in range(1, x.shape[1]):
            nrm += x[j, i] * x[j, i]
        gap = math.sqrt(nrm) - x[j, 0]
        if gap >= 0.0:
            x[j, 0] += 1.0 + gap


@_jit
def single_kernel(A3: np.ndarray, c3: np.ndarray, AJA: np.ndarray, b: np.ndarray, tol: float,
                  max_iter: int, out: np.ndarray) -> None:
    """Run the homogeneous interior-point method for one unit right-hand side ``b`` (r,).

    Parameters
    ----------
    A3 : ndarray, shape (r, q, d)
        Whitened equilibrium rows, cone-major (as :func:`.ipm_kernel.hsde_kernel`'s).
    c3 : ndarray, shape (q, d)
        Cost in cone variables.
    AJA : ndarray, shape (r, r, q)
        ``A_j J A_j^T`` per cone (:func:`aja`).
    b : ndarray, shape (r,)
        Right-hand side of unit norm.
    tol : float
    max_iter : int
    out : ndarray, shape (OUT_U + q * d,)
        One output row (the columns of :mod:`.ipm_columns`), written whole: nan where
        the stop gives no value.
    """
    r, q, d = A3.shape
    nd = q * d
    A = A3.reshape(r, nd)  # (r, q * d): the rows flattened over the cones
    nu = q + 1.0
    V = np.zeros((_NV, q, d))
    flat = V.reshape(_NV, nd)
    P = np.zeros((_NP, q))
    R = np.zeros((_NR, r))
    M = np.zeros((r, r))
    L = np.zeros((r, r))
    AW = np.zeros((r, q))
    sc = np.zeros(_NSC)
    out[:] = np.nan
    c = c3.reshape(nd)
    for e in range(nd):
        flat[_C, e] = c[e]
    cnorm = max(math.sqrt(_dot(c, c)), 1e-300)
    for k in range(r):
        R[_B, k] = b[k]
    # ECOS's start: y = A c, s = c - A^T y and u = A^T b, pushed into the cones
    _a(R[_Y], A, c)
    _at(flat[_S], A, R[_Y])
    for e in range(nd):
        flat[_S, e] = c[e] - flat[_S, e]
    _into_cone(V[_S])
    _at(flat[_U], A, b)
    _into_cone(V[_U])
    tau = 1.0
    kappa = 1.0
    steps = 0
    while True:
        cu = _dot(c, flat[_U])
        by = _dot(b, R[_Y])
        _a(R[_RP], A, flat[_U])
        for k in range(r):
            R[_RP, k] -= b[k] * tau
        _at(flat[_YS], A, R[_Y])
        for e in range(nd):
            flat[_YS, e] += flat[_S, e]
            flat[_RD, e] = flat[_YS, e] - c[e] * tau
        rg = by - cu - kappa
        ys_norm = math.sqrt(_dot(flat[_YS], flat[_YS]))
        pres = math.sqrt(_dot(R[_RP], R[_RP])) / max(tau, math.sqrt(_dot(flat[_U], flat[_U])))
        dres = math.sqrt(_dot(flat[_RD], flat[_RD])) / max(tau * cnorm, ys_norm)
        gap = abs(cu - by) / max(max(abs(cu), abs(by)), 1e-300)
        optimal = pres <= tol and dres <= tol and gap <= tol
        infeasible = by > 0.0 and ys_norm <= tol * by and not optimal
        if optimal or infeasible or not math.isfinite(tau) or steps == max_iter:
            out[OUT_ITER] = steps
            if optimal:
                out[OUT_CODE] = 0.0
                out[OUT_PRES] = pres
                out[OUT_DRES] = dres
                out[OUT_GAP] = gap
                for e in range(nd):
                    out[OUT_U + e] = flat[_U, e] / tau
                out[OUT_OBJ] = cu / tau
            elif infeasible:
                out[OUT_CODE] = 1.0
                out[OUT_GAP] = ys_norm / by
            else:
                out[OUT_CODE] = 2.0
            return
        mu = (_dot(flat[_U], flat[_S]) + tau * kappa) / nu
        _scaling(V, P)
        factored = _schur_factor(V, P, A3, AJA, AW, M, L)
        # the tau column: M y2 = b + A W^-2 c
        _apply(V[_WC], V[_JW], V[_C], P[_IE2])
        _a(R[_RY], A, flat[_WC])
        for k in range(r):
            R[_RY, k] += b[k]
        _chol_solve(L, R[_Y2], R[_RY])
        _at(flat[_T1], A, R[_Y2])
        _apply(V[_X2], V[_JW], V[_T1], P[_IE2])
        for e in range(nd):
            flat[_X2, e] -= flat[_WC, e]
        sc[_SC_TAU] = tau
        sc[_SC_KAPPA] = kappa
        sc[_SC_RG] = rg
        sc[_SC_DENOM] = _dot(b, R[_Y2]) - _dot(c, flat[_X2]) + kappa / tau
        # predictor (affine) step: W d_s = -s, i.e. d_s = -lam
        for e in range(nd):
            flat[_DSV, e] = -flat[_LAM, e]
        sc[_SC_ETAD] = 1.0
        sc[_SC_DTK] = -tau * kappa
        _direction(V, P, R, A, L, sc, False, _DXS_A, _DSS_A)
        dtau_a = sc[_SC_DTAU]
        dkappa_a = sc[_SC_DKAPPA]
        sigma = (1.0 - min(sc[_SC_ALPHA], 1.0)) ** 3
        # corrector: centring plus Mehrotra's second-order term
        _corrector_target(V, sigma * mu)
        sc[_SC_DTK] = sigma * mu - tau * kappa - dtau_a * dkappa_a
        sc[_SC_ETAD] = 1.0 - sigma
        _direction(V, P, R, A, L, sc, True, _DXS, _DSS)
        dtau = sc[_SC_DTAU]
        dkappa = sc[_SC_DKAPPA]
        step = min(1.0, _STEP * sc[_SC_ALPHA])
        steps += 1
        if not (math.isfinite(step) and math.isfinite(dtau) and math.isfinite(dkappa)) \
                or not factored:
            tau = np.nan  # a breakdown: stops the wrench as not converged
            continue
        for e in range(nd):
            flat[_U, e] += step * flat[_DX, e]
            flat[_S, e] += step * flat[_DS, e]
        for k in range(r):
            R[_Y, k] += step * R[_DY, k]
        tau += step * dtau
        kappa += step * dkappa


def aja(A3: np.ndarray) -> np.ndarray:
    """``A_j J A_j^T`` per cone, (r, r, q), of the rows ``A3`` (r, q, d) (numpy)."""
    sign = -np.ones(A3.shape[2])
    sign[0] = 1.0
    return np.einsum("kji,i,mji->kmj", A3, sign, A3)


def single_pack(A3: np.ndarray, c3: np.ndarray, rhs_map: np.ndarray, null_map: np.ndarray,
                row_scale: np.ndarray, force_map_cones: np.ndarray) -> np.ndarray:
    """One flat array of a grasp's constants for :func:`solve_packed` (one array to pass).

    In order: ``A3`` (r, q, d), ``c3`` (q, d), :func:`aja` (r, r, q), ``rhs_map`` (r, 6),
    ``null_map`` (6, 6), ``row_scale`` (6,) and ``force_map_cones`` (4 m, q * d).
    """
    parts = (A3, c3, aja(A3), rhs_map, null_map, row_scale, force_map_cones)
    return np.ascontiguousarray(np.concatenate([np.ravel(x) for x in parts]), dtype=float)


@njit(**_FLAGS)
def solve_packed(pack: np.ndarray, r: int, q: int, d: int, w: np.ndarray, tol: float,
                 max_iter: int, out: np.ndarray, forces: np.ndarray) -> float:
    """Solve one mapped wrench ``w`` (6,) from the constants of :func:`single_pack`.

    What :func:`.batch_ipm.solve_conic_batch` does for one wrench, compiled: the zero and
    off-range tests, the unit right-hand side, :func:`single_kernel`, and the forces
    ``forces`` (4 m,) scaled back (nan unless optimal). ``out`` is the output row (see
    :func:`single_kernel`), its objective scaled back.

    Returns
    -------
    float
        ``sum |forces|`` (for :func:`gripbench.programs.socp.within.near_edge`); nan unless optimal.
    """
    nd = q * d
    nf = forces.shape[0]
    at = 0
    A3 = pack[at:at + r * nd].reshape(r, q, d)
    at += r * nd
    c3 = pack[at:at + nd].reshape(q, d)
    at += nd
    AJA = pack[at:at + r * r * q].reshape(r, r, q)
    at += r * r * q
    rhs = pack[at:at + 6 * r].reshape(r, 6)
    at += 6 * r
    null = pack[at:at + 36].reshape(6, 6)
    at += 36
    row_scale = pack[at:at + 6]
    at += 6
    fmap = pack[at:at + nf * nd].reshape(nf, nd)
    rows = np.empty(6)
    for i in range(6):
        rows[i] = -w[i] / row_scale[i]
    whole = math.sqrt(_dot(rows, rows))
    off = 0.0
    for i in range(6):
        acc = 0.0
        for k in range(6):
            acc += rows[k] * null[k, i]
        off += acc * acc
    forces[:] = np.nan
    if whole == 0.0 or math.sqrt(off) > tol * whole:
        out[:] = np.nan
        out[OUT_ITER] = 0.0
        out[OUT_GAP] = 0.0
        if whole == 0.0:  # zero forces balance the zero wrench
            out[OUT_CODE] = 0.0
            out[OUT_OBJ] = 0.0
            out[OUT_PRES] = 0.0
            out[OUT_DRES] = 0.0
            forces[:] = 0.0
            return 0.0
        # a part no force can produce: unbalanceable without iterating
        out[OUT_CODE] = 1.0
        return np.nan
    b = np.empty(r)
    for k in range(r):
        acc = 0.0
        for i in range(6):
            acc += rhs[k, i] * w[i]
        b[k] = acc
    bnorm = math.sqrt(_dot(b, b))
    for k in range(r):
        b[k] /= bnorm
    single_kernel(A3, c3, AJA, b, tol, max_iter, out)
    if out[OUT_CODE] != 0.0:
        return np.nan
    out[OUT_OBJ] *= bnorm
    size = 0.0
    for f in range(nf):
        acc = 0.0
        for e in range(nd):
            acc += fmap[f, e] * out[OUT_U + e]
        forces[f] = acc * bnorm
        size += abs(forces[f])
    return size
