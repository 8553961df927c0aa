"""The work arrays of the compiled interior-point kernels: their rows, flags and constants.

Both kernels, :mod:`.ipm_kernel` (wrenches in lanes) and :mod:`.ipm_single` (one wrench),
keep their vectors in a few stacked work arrays addressed by the row numbers defined here,
once, for both: the lane kernel's cone vectors ``V`` (rows, q, d, lanes) and orthant entries
``X`` (rows, p, lanes), the single kernel's flat vectors ``F`` (rows, q * d + p) of both,
per-cone scalars ``P`` (rows, q[, lanes]), equality-row vectors ``R`` (rows, r[, lanes]),
the lane kernel's per-wrench scalars ``S`` (rows, lanes) and the single kernel's Newton
scalars ``SC`` (rows). A row name starts with the array it indexes (``V_U`` is the row of
``u`` in ``V``); ``X`` and ``F`` take the rows of ``V``, their entries those of the same
vector (``X[V_U]`` is the orthant part of ``u``), except the scaling's: an orthant entry's
scaling is the diagonal ``sqrt(s / u)``, which row ``V_V`` holds, ``V_JV`` its inverse and
``V_JW`` its inverse square ``u / s``. No numba here: the numbers are frozen into the
kernels when they compile.
"""

from __future__ import annotations

__all__ = [
    "KERNEL_FLAGS", "P_ETA", "P_IE2", "P_IETA", "P_LBD", "P_LN", "P_PT", "P_ROWS", "REG",
    "R_B", "R_DY", "R_EY", "R_ROWS", "R_RP", "R_RY", "R_Y", "R_Y0", "R_Y2", "SC_ALPHA",
    "SC_DENOM", "SC_DKAPPA", "SC_DTAU", "SC_DTK", "SC_ETAD", "SC_KAPPA", "SC_RG", "SC_ROWS",
    "SC_TAU", "STEP", "S_A2", "S_ALPHA", "S_BY", "S_CU", "S_DENOM", "S_DKAPPA", "S_DKAPPA_A",
    "S_DTAU", "S_DTAU_A", "S_DTK", "S_ETAD", "S_KAPPA", "S_MU", "S_OK", "S_RG", "S_ROWS",
    "S_SIGMA", "S_T", "S_T2S", "S_TAU", "V_ATY2", "V_C", "V_DS", "V_DSS", "V_DSS_A", "V_DSV",
    "V_DX", "V_DXS", "V_DXS_A", "V_JV", "V_JW", "V_LAM", "V_LB", "V_RD", "V_ROWS", "V_S",
    "V_S0", "V_T1", "V_T2", "V_T3", "V_U", "V_V", "V_WC", "V_X2", "V_YS",
]

KERNEL_FLAGS = {"cache": True, "nogil": True, "error_model": "numpy",
                "fastmath": {"reassoc", "contract", "nsz"}}
"""numba's options for every kernel and helper: compiled, cached; sums may be reassociated
(vectorized), never assumed free of nan/inf."""

REG = 1e-15
"""The static regularization of the Schur complement, relative to its largest diagonal
entry, at the start (raised 1e3-fold while a pivot is not positive, up to 1e-9)."""
STEP = 0.99
"""The fraction of the largest step to the cones' boundary taken."""

# rows of the cone-vector work array V: the iterate u, s; residual, A^T y + s; the scaling
# v, J v, J w; lam = W u and lam / sqrt(det lam); the tau column; the directions, scaled
# and not; temporaries; the corrector's target; the cost; the lane kernel's shared start s;
# A^T y2 of the tau column, kept (A^T dy is A^T y1 plus a multiple of it)
V_U, V_S, V_RD, V_YS, V_V, V_JV, V_JW, V_LAM, V_LB, V_X2, V_WC, V_DX, V_DS = range(13)
V_DXS, V_DSS, V_DXS_A, V_DSS_A, V_T1, V_T2, V_T3, V_DSV, V_C, V_S0, V_ATY2 = range(13, 24)
V_ROWS = 24
# rows of the per-cone scalars P: eta, 1 / eta, eta^-2, sqrt(det lam), 1 / (lam_bar_0 + 1),
# a temporary
P_ETA, P_IETA, P_IE2, P_LN, P_LBD, P_PT = range(6)
P_ROWS = 6
# rows of the equality-row vectors R: y, the primal residual, the tau column's y, dy, a
# right-hand side, the refinement's dy, the lane kernel's shared start y, b
R_Y, R_RP, R_Y2, R_DY, R_RY, R_EY, R_Y0, R_B = range(8)
R_ROWS = 8
# rows of the lane kernel's per-wrench scalars S
S_TAU, S_KAPPA, S_ETAD, S_DTK, S_RG, S_DENOM, S_DTAU, S_DKAPPA, S_ALPHA, S_MU = range(10)
S_SIGMA, S_DTAU_A, S_DKAPPA_A, S_CU, S_BY, S_T, S_T2S, S_A2, S_OK = range(10, 19)
S_ROWS = 19
# the single kernel's Newton scalars SC (the direction's inputs, then its outputs)
SC_ETAD, SC_DTK, SC_TAU, SC_KAPPA, SC_RG, SC_DENOM = range(6)
SC_DTAU, SC_DKAPPA, SC_ALPHA = range(6, 9)
SC_ROWS = 9
