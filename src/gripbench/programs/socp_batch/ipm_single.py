"""The interior-point method of :mod:`.ipm_kernel` for one wrench, without lanes.

:func:`.ipm_kernel.hsde_kernel` runs :data:`~.ipm_kernel.LANES` wrenches side by side:
every operation loops over the lanes innermost, and that loop's overhead, paid once per
cone entry and equilibrium row, is what a batch shares among its wrenches. One wrench in
one lane pays all of it alone (about 8x a batch's time per wrench). This kernel runs the
same method (homogeneous self-dual embedding, Nesterov-Todd scaling, Mehrotra's
predictor-corrector, the same start, static regularization, step rule, iterative refinement
and stopping tests) for a single right-hand side, with the cone entries innermost and the
equilibrium rows flattened over the cones, so that its loops run over whole vectors.

Layout: the vectors of one wrench's variables in one flat work array ``F``
(rows, q * d + p), the cones' entries cone-major and then the orthant entries (one loop runs
over both, :mod:`.single_algebra`), per-cone scalars in ``P`` (rows, q) and equality-row
vectors in ``R`` (rows, r), addressed by the row numbers of :mod:`.ipm_layout` (the lane
kernel's, without the lane axis); the output row has the columns of :mod:`.ipm_columns`
(the orthant entries after the cones). Cones and orthant entries are those of the lane
kernel (:class:`.conic_form.ConeSplit`: the ``nonneg`` rows as orthant entries, the cones
padded to their own largest dimension), and ``A^T dy`` is formed from ``A^T y1`` and the
kept ``A^T y2`` as there, so both take the same steps. The helpers live by job in
:mod:`.single_algebra` and :mod:`.single_newton`, inlined here when the kernel compiles.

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
    R_Y2,
    SC_ALPHA,
    SC_DENOM,
    SC_DKAPPA,
    SC_DTAU,
    SC_DTK,
    SC_ETAD,
    SC_KAPPA,
    SC_RG,
    SC_ROWS,
    SC_TAU,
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
    V_U,
    V_WC,
    V_X2,
    V_YS,
)
from gripbench.programs.socp_batch.single_algebra import (
    apply_w,
    chol_solve,
    dot,
    into_cone,
    mul_a,
    mul_at,
)
from gripbench.programs.socp_batch.single_newton import (
    corrector_target,
    direction,
    scaling,
    schur_factor,
)

INLINED_MODULES = ("ipm_columns", "ipm_layout", "single_algebra", "single_newton")
"""The modules of this package whose code numba builds into :func:`solve_packed` (helpers
inlined, constants frozen). numba's cache checks the source of this file only, so an edit
of one of them must change :data:`INLINED_SHA256` (the kernel tests say when and to what),
or a process would load the kernel compiled from the old code."""
INLINED_SHA256 = "757a79dac0a77541"
"""The first 16 hex digits of the sha256 of those modules' sources, in that order."""

before_compile(__file__)  # one line on stderr if numba is about to compile this module

__all__ = ["INLINED_MODULES", "INLINED_SHA256", "aja", "single_kernel", "single_pack",
           "solve_packed"]


@njit(**KERNEL_FLAGS, inline="always")
def single_kernel(A: np.ndarray, c: np.ndarray, AJA: np.ndarray, q: int, d: int,
                  b: np.ndarray, tol: float, max_iter: int, out: np.ndarray) -> None:
    """Run the homogeneous interior-point method for one unit right-hand side ``b`` (r,).

    Parameters
    ----------
    A : ndarray, shape (r, q * d + p)
        Whitened equilibrium rows over the flat variables: the ``q`` cones of dimension
        ``d`` cone-major, then the ``p`` orthant entries (``q`` or ``p`` may be 0).
    c : ndarray, shape (q * d + p,)
        Cost in the same variables.
    AJA : ndarray, shape (r, r, q)
        ``A_j J A_j^T`` per cone (:func:`aja`).
    q, d : int
        The number of cones and their dimension.
    b : ndarray, shape (r,)
        Right-hand side of unit norm.
    tol : float
    max_iter : int
    out : ndarray, shape (OUT_U + q * d + p,)
        One output row (the columns of :mod:`.ipm_columns`, the orthant entries after
        the cones), written whole: nan where the stop gives no value.
    """
    r, nv = A.shape
    nu = q + (nv - q * d) + 1.0
    F = np.zeros((V_ROWS, nv))
    P = np.zeros((P_ROWS, q))
    R = np.zeros((R_ROWS, r))
    M = np.zeros((r, r))
    L = np.zeros((r, r))
    AW = np.zeros((r, q))
    sc = np.zeros(SC_ROWS)
    out[:] = np.nan
    for e in range(nv):
        F[V_C, e] = c[e]
    cnorm = max(math.sqrt(dot(c, c)), 1e-300)
    for k in range(r):
        R[R_B, k] = b[k]
    # ECOS's start: y = A c, s = c - A^T y and u = A^T b, pushed into the cones
    mul_a(R[R_Y], A, c)
    mul_at(F[V_S], A, R[R_Y])
    for e in range(nv):
        F[V_S, e] = c[e] - F[V_S, e]
    into_cone(F[V_S], q, d)
    mul_at(F[V_U], A, b)
    into_cone(F[V_U], q, d)
    tau = 1.0
    kappa = 1.0
    steps = 0
    while True:
        cu = dot(c, F[V_U])
        by = dot(b, R[R_Y])
        mul_a(R[R_RP], A, F[V_U])
        for k in range(r):
            R[R_RP, k] -= b[k] * tau
        mul_at(F[V_YS], A, R[R_Y])
        for e in range(nv):
            F[V_YS, e] += F[V_S, e]
            F[V_RD, e] = F[V_YS, e] - c[e] * tau
        rg = by - cu - kappa
        ys_norm = math.sqrt(dot(F[V_YS], F[V_YS]))
        pres = math.sqrt(dot(R[R_RP], R[R_RP])) / max(tau, math.sqrt(dot(F[V_U], F[V_U])))
        dres = math.sqrt(dot(F[V_RD], F[V_RD])) / max(tau * cnorm, ys_norm)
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
                for e in range(nv):
                    out[OUT_U + e] = F[V_U, e] / tau
                out[OUT_OBJ] = cu / tau
            elif infeasible:
                out[OUT_CODE] = 1.0
                out[OUT_GAP] = ys_norm / by
            else:
                out[OUT_CODE] = 2.0
            return
        mu = (dot(F[V_U], F[V_S]) + tau * kappa) / nu
        scaling(F, P, d)
        factored = schur_factor(F, P, A, AJA, AW, M, L, d)
        # the tau column: M y2 = b + A W^-2 c
        apply_w(F[V_WC], F[V_JW], F[V_C], P[P_IE2], d)
        mul_a(R[R_RY], A, F[V_WC])
        for k in range(r):
            R[R_RY, k] += b[k]
        chol_solve(L, R[R_Y2], R[R_RY])
        mul_at(F[V_ATY2], A, R[R_Y2])
        apply_w(F[V_X2], F[V_JW], F[V_ATY2], P[P_IE2], d)
        for e in range(nv):
            F[V_X2, e] -= F[V_WC, e]
        sc[SC_TAU] = tau
        sc[SC_KAPPA] = kappa
        sc[SC_RG] = rg
        sc[SC_DENOM] = dot(b, R[R_Y2]) - dot(c, F[V_X2]) + kappa / tau
        # predictor (affine) step: W d_s = -s, i.e. d_s = -lam
        for e in range(nv):
            F[V_DSV, e] = -F[V_LAM, e]
        sc[SC_ETAD] = 1.0
        sc[SC_DTK] = -tau * kappa
        direction(F, P, R, A, L, sc, False, V_DXS_A, V_DSS_A, d)
        dtau_a = sc[SC_DTAU]
        dkappa_a = sc[SC_DKAPPA]
        sigma = (1.0 - min(sc[SC_ALPHA], 1.0)) ** 3
        # corrector: centring plus Mehrotra's second-order term
        corrector_target(F, P, sigma * mu, d)
        sc[SC_DTK] = sigma * mu - tau * kappa - dtau_a * dkappa_a
        sc[SC_ETAD] = 1.0 - sigma
        direction(F, P, R, A, L, sc, True, V_DXS, V_DSS, d)
        dtau = sc[SC_DTAU]
        dkappa = sc[SC_DKAPPA]
        step = min(1.0, STEP * sc[SC_ALPHA])
        steps += 1
        if not (math.isfinite(step) and math.isfinite(dtau) and math.isfinite(dkappa)) \
                or not factored:
            tau = np.nan  # a breakdown: stops the wrench as not converged
            continue
        for e in range(nv):
            F[V_U, e] += step * F[V_DX, e]
            F[V_S, e] += step * F[V_DS, e]
        for k in range(r):
            R[R_Y, k] += step * R[R_DY, k]
        tau += step * dtau
        kappa += step * dkappa


def aja(A3: np.ndarray) -> np.ndarray:
    """``A_j J A_j^T`` per cone, (r, r, q), of the rows ``A3`` (r, q, d) (numpy)."""
    sign = -np.ones(A3.shape[2])
    sign[0] = 1.0
    return np.einsum("kji,i,mji->kmj", A3, sign, A3)


def single_pack(A3: np.ndarray, c3: np.ndarray, Ao: np.ndarray, co: np.ndarray,
                rhs_map: np.ndarray, null_map: np.ndarray, row_scale: np.ndarray,
                force_map_v: np.ndarray) -> np.ndarray:
    """One flat array of a grasp's constants for :func:`solve_packed` (one array to pass).

    Takes the cones' rows ``A3`` (r, q, d) and cost ``c3`` (q, d), the orthant entries'
    ``Ao`` (r, p) and ``co`` (p,), and ``force_map_v`` (4 m, q * d + p), the forces from
    the kernel's variables. In order: ``q, d, p``, the rows over the flat variables
    (r, q * d + p), the cost (q * d + p,), :func:`aja` (r, r, q), ``rhs_map`` (r, 6),
    ``null_map`` (6, 6), ``row_scale`` (6,) and ``force_map_v``.
    """
    r, q, d = A3.shape
    dims = np.array([q, d, Ao.shape[1]], dtype=float)
    rows = np.hstack([A3.reshape(r, q * d), Ao])
    cost = np.concatenate([c3.ravel(), co])
    parts = (dims, rows, cost, aja(A3), rhs_map, null_map, row_scale, force_map_v)
    return np.ascontiguousarray(np.concatenate([np.ravel(x) for x in parts]), dtype=float)


@njit(**KERNEL_FLAGS)
def solve_packed(pack: np.ndarray, r: int, w: np.ndarray, tol: float, max_iter: int,
                 out: np.ndarray, forces: np.ndarray) -> float:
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
    q, d, no = int(pack[0]), int(pack[1]), int(pack[2])
    nv = q * d + no
    nf = forces.shape[0]
    at = 3
    A = pack[at:at + r * nv].reshape(r, nv)
    at += r * nv
    c = pack[at:at + nv]
    at += nv
    AJA = pack[at:at + r * r * q].reshape(r, r, q)
    at += r * r * q
    rhs = pack[at:at + 6 * r].reshape(r, 6)
    at += 6 * r
    null = pack[at:at + 36].reshape(6, 6)
    at += 36
    row_scale = pack[at:at + 6]
    at += 6
    fmap = pack[at:at + nf * nv].reshape(nf, nv)
    rows = np.empty(6)
    for i in range(6):
        rows[i] = -w[i] / row_scale[i]
    whole = math.sqrt(dot(rows, rows))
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
    bnorm = math.sqrt(dot(b, b))
    for k in range(r):
        b[k] /= bnorm
    single_kernel(A, c, AJA, q, d, b, tol, max_iter, out)
    if out[OUT_CODE] != 0.0:
        return np.nan
    out[OUT_OBJ] *= bnorm
    size = 0.0
    for f in range(nf):
        acc = 0.0
        for e in range(nv):
            acc += fmap[f, e] * out[OUT_U + e]
        forces[f] = acc * bnorm
        size += abs(forces[f])
    return size
