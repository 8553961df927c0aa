"""A vectorized primal-dual interior-point method for many exact-DFD SOCPs at once.

The exact DFD of one wrench (see :mod:`.socp_model`) has six equality rows and ``m`` small
cones. The cone blocks of :func:`~.socp_model.build_socp_model` have one row per variable
and are invertible together, so the change of variables ``u = D x`` (``D`` the stacked
blocks) turns the problem into the standard conic form

    minimize  c^T u   subject to   A u = b,   u in K = K_1 x ... x K_q,

with ``A = S G E D^-1`` whitened to orthonormal rows (``S`` the equilibrium row scale),
``c = D^-T cost``, ``b`` the whitened wrench normalized to unit norm, and every ``K_j`` a
second-order cone (each ``nonneg`` row is a cone of dimension 1). All cones are padded to
one dimension ``d``: a cone of dimension ``d_j < d`` takes ``d - d_j`` entries with zero
columns in ``A`` and zero cost, which the iterates keep exactly zero, so the padded problem
is the original one.

The method is the homogeneous self-dual embedding (Ye, Todd and Mizuno; as in ECOS and
CVXOPT) with Nesterov-Todd scaling and Mehrotra's predictor-corrector:

    A u - b tau = 0,   A^T y + s - c tau = 0,   b^T y - c^T u - kappa = 0,
    u, s in K,   tau, kappa >= 0.

The scaling of each cone is closed-form (``W_j = eta_j (2 v_j v_j^T - J)``), so a Newton
step reduces to the ``r x r`` Schur complement ``A W^-2 A^T`` (``r <= 6``) per wrench.
The ``n`` wrenches step together: every array keeps the wrench axis last (cone arrays are
``(d, q, n)``), the Schur complements of all wrenches come from one matrix product with
the per-cone ``W^-2`` blocks, and their Cholesky factors are computed column by column
over the wrench axis. A wrench leaves the working arrays when it stops.

Stopping (per wrench, on ``u / tau``): primal and dual residuals and the relative duality
gap all ``<= tol`` (optimal); or ``b^T y > 0`` with ``||A^T y + s|| <= tol b^T y``, a Farkas
certificate that no forces in the cones balance the wrench (unbalanceable); or
``max_iter`` or a numerical breakdown (not converged).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InputError
from .socp_model import SOCPModel

__all__ = [
    "IPM_FAILED",
    "IPM_OPTIMAL",
    "IPM_UNBALANCEABLE",
    "BatchResult",
    "ConicData",
    "conic_data",
    "solve_conic_batch",
]

IPM_OPTIMAL, IPM_UNBALANCEABLE, IPM_FAILED = 0, 1, 2
"""Codes of :attr:`BatchResult.code`: converged, infeasibility certificate, not converged."""

_RANK_TOL = 1e-10
_REG = 1e-15
_STEP = 0.99


@dataclass(frozen=True, eq=False)
class ConicData:
    """A grasp's exact DFD in padded standard conic form (see the module docstring).

    Cone variables are ordered component-major: entry ``i * q + j`` is component ``i`` of
    cone ``j``.

    Attributes
    ----------
    A : ndarray, shape (r, d * q)
        Whitened equilibrium rows (orthonormal).
    c : ndarray, shape (d * q,)
        Cost (the total normal force) in cone variables.
    q, d : int
        Number of cones and padded cone dimension.
    rhs_map : ndarray, shape (r, 6)
        ``b = rhs_map @ w_ext`` (sign, row scale and whitening).
    null_map : ndarray, shape (6, 6)
        Projection of the row-scaled ``-w_ext`` onto the wrenches no force can produce
        (nonzero only for a rank-deficient ``G E``).
    row_scale : ndarray, shape (6,)
        The equilibrium row scale ``S``.
    force_map : ndarray, shape (4 m, d * q)
        Stacked contact forces ``f.ravel() = force_map @ u``.
    schur_map : ndarray, shape (r * r, d * d * q)
        ``A W^-2 A^T`` (flattened) is ``schur_map @ W^-2`` for the stacked per-cone blocks
        ``W^-2[a, b, j]``.
    """

    A: np.ndarray
    c: np.ndarray
    q: int
    d: int
    rhs_map: np.ndarray
    null_map: np.ndarray
    row_scale: np.ndarray
    force_map: np.ndarray
    schur_map: np.ndarray
    schur_sign: np.ndarray

    @property
    def rank(self) -> int:
        """Number of independent equilibrium rows."""
        return self.A.shape[0]


def _cone_layout(kinds: list[tuple[str, int]]) -> np.ndarray:
    """Rows of ``D`` in the padded layout: index (d, q), -1 for padding."""
    dims: list[int] = []
    starts: list[int] = []
    offset = 0
    for kind, size in kinds:
        if kind == "nonneg":
            dims += [1] * size
            starts += list(range(offset, offset + size))
        else:
            dims.append(size)
            starts.append(offset)
        offset += size
    index = np.full((max(dims), len(dims)), -1)
    for j, (start, dim) in enumerate(zip(starts, dims)):
        index[:dim, j] = np.arange(start, start + dim)
    return index


def _pairs_as_soc2(D: np.ndarray, kinds: list[tuple[str, int]]) -> tuple[np.ndarray, list]:
    """Rewrite each two-row ``nonneg`` block as one cone of dimension 2.

    ``x, y >= 0`` is ``((x + y) / 2, (y - x) / 2)`` in the second-order cone of dimension 2,
    so the soft-linear spin rows ``f_n - a -+ g >= 0`` become ``(f_n - a, g)``: one cone
    instead of two, which pads better next to the friction cones.
    """
    D = D.copy()
    out = []
    offset = 0
    for kind, size in kinds:
        if kind == "nonneg" and size == 2:
            lo, hi = D[offset].copy(), D[offset + 1].copy()
            D[offset], D[offset + 1] = 0.5 * (lo + hi), 0.5 * (hi - lo)
            out.append(("soc", 2))
        else:
            out.append((kind, size))
        offset += size
    return D, out


def conic_data(model: SOCPModel) -> ConicData:
    """Build the padded standard conic form of a grasp's exact model.

    Parameters
    ----------
    model : SOCPModel

    Returns
    -------
    ConicData

    Raises
    ------
    InputError
        If the cone blocks do not define the variables one to one (``D`` not square and
        invertible), which the change of variables needs.
    """
    D_sparse, kinds = model.stacked_cones()
    D, kinds = _pairs_as_soc2(D_sparse.toarray(), kinds)
    if D.shape[0] != D.shape[1] or np.linalg.matrix_rank(D) < D.shape[0]:
        raise InputError(
            "the batch SOCP backend needs cone blocks with one row per variable "
            f"(got {D.shape[0]} rows for {D.shape[1]} variables, or a singular map)"
        )
    D_inv = np.linalg.inv(D)
    row_scale = model.equilibrium_row_scale()
    A0 = (model.equilibrium / row_scale[:, None]) @ D_inv  # (6, rows of D)
    index = _cone_layout(kinds)
    d, q = index.shape
    flat = index.ravel()
    real = flat >= 0

    def padded(M: np.ndarray) -> np.ndarray:
        out = np.zeros((*M.shape[:-1], d * q))
        out[..., real] = M[..., flat[real]]
        return out

    U, sing, _ = np.linalg.svd(A0, full_matrices=True)
    rank = int(np.sum(sing > _RANK_TOL * sing[0])) if sing[0] > 0 else 0
    whiten = (U[:, :rank] / sing[:rank]).T  # (r, 6)
    A = padded(whiten @ A0)
    A3 = A.reshape(rank, d, q)
    schur = np.einsum("iaj,kbj->ikabj", A3, A3).reshape(rank * rank, d * d * q)
    schur_sign = np.einsum("iaj,a,kaj->ikj", A3, _sign(d).ravel(), A3).reshape(rank * rank, q)
    arrays = ConicData(
        A=A,
        c=padded(D_inv.T @ model.cost),
        q=q,
        d=d,
        rhs_map=-whiten / row_scale[None, :],
        null_map=U[:, rank:] @ U[:, rank:].T,
        row_scale=row_scale,
        force_map=padded(np.asarray(model.force_map @ D_inv)),
        schur_map=schur,
        schur_sign=schur_sign,
    )
    for name in ("A", "c", "rhs_map", "null_map", "row_scale", "force_map", "schur_map",
                 "schur_sign"):
        getattr(arrays, name).setflags(write=False)
    return arrays


@dataclass(frozen=True, eq=False)
class BatchResult:
    """What :func:`solve_conic_batch` found for each of ``n`` wrenches.

    Attributes
    ----------
    code : ndarray of int, shape (n,)
        :data:`IPM_OPTIMAL`, :data:`IPM_UNBALANCEABLE` or :data:`IPM_FAILED`.
    forces : ndarray, shape (n, m, 4)
        Contact forces in the wrench's units (nan unless optimal).
    objective : ndarray, shape (n,)
        The total normal force ``c^T u`` (nan unless optimal).
    iterations : ndarray of int, shape (n,)
        Newton steps taken.
    primal_residual, dual_residual, gap : ndarray, shape (n,)
        The certificate at the stop, relative: ``||A u - b|| / ||b||``,
        ``||A^T y + s - c|| / ||c||`` and ``|c^T u - b^T y| / max(|c^T u|, |b^T y|)``;
        for an unbalanceable wrench ``gap`` is the Farkas ratio ``||A^T y + s|| / b^T y``
        and the residuals are nan.
    """

    code: np.ndarray
    forces: np.ndarray
    objective: np.ndarray
    iterations: np.ndarray
    primal_residual: np.ndarray
    dual_residual: np.ndarray
    gap: np.ndarray


def solve_conic_batch(
    data: ConicData, wrenches: np.ndarray, *, tol: float = 1e-9, max_iter: int = 50
) -> BatchResult:
    """Solve the exact DFD for every row of ``wrenches`` (n, 6) together.

    Each wrench is normalized to unit norm (after the row scaling and whitening) before
    the iterations and its forces are scaled back, so wrenches of any magnitude share a
    batch. A zero wrench needs zero forces; a wrench with a part that ``G E`` cannot
    produce (rank-deficient grasps) is unbalanceable without iterating.

    Parameters
    ----------
    data : ConicData
    wrenches : ndarray, shape (n, 6)
        External wrenches (validated, finite).
    tol : float
        Relative tolerance of the residuals, the duality gap and the infeasibility
        certificate.
    max_iter : int
        Newton steps before a wrench is given up as not converged.

    Returns
    -------
    BatchResult
    """
    W_ext = np.asarray(wrenches, dtype=float)
    n = len(W_ext)
    out = {
        "code": np.full(n, IPM_FAILED),
        "u": np.full((data.d * data.q, n), np.nan),
        "objective": np.full(n, np.nan),
        "iterations": np.zeros(n, dtype=int),
        "primal_residual": np.full(n, np.nan),
        "dual_residual": np.full(n, np.nan),
        "gap": np.full(n, np.nan),
    }
    rows = -W_ext / data.row_scale
    whole = np.linalg.norm(rows, axis=1)
    off_range = np.linalg.norm(rows @ data.null_map, axis=1) > tol * whole
    zero = whole == 0
    B = data.rhs_map @ W_ext.T  # (r, n)
    bnorm = np.linalg.norm(B, axis=0)
    out["code"][off_range] = IPM_UNBALANCEABLE
    out["gap"][off_range] = 0.0
    out["code"][zero] = IPM_OPTIMAL
    out["u"][:, zero] = 0.0
    for key in ("objective", "primal_residual", "dual_residual", "gap"):
        out[key][zero] = 0.0
    live = np.flatnonzero(~off_range & ~zero)
    if live.size:
        _iterate(data, B[:, live] / bnorm[live], live, tol, max_iter, out)
        out["u"][:, live] *= bnorm[live]
        out["objective"][live] *= bnorm[live]
    forces = (data.force_map @ out.pop("u")).T.reshape(n, -1, 4)
    return BatchResult(forces=forces, **out)


def _sign(d: int) -> np.ndarray:
    """Return the diagonal of ``J = diag(1, -1, ..., -1)`` as a (d, 1, 1) column."""
    out = -np.ones((d, 1, 1))
    out[0] = 1.0
    return out


def _det(u: np.ndarray) -> np.ndarray:
    """``u_0^2 - ||u_1||^2`` per cone (q, n), as a product to keep precision at the boundary."""
    r = np.sqrt((u[1:] * u[1:]).sum(axis=0))
    return (u[0] - r) * (u[0] + r)


def _circ(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Jordan product ``u o v`` per cone."""
    out = u[0] * v + v[0] * u
    out[0] = (u * v).sum(axis=0)
    return out


def _inv_circ(lam: np.ndarray, r: np.ndarray) -> np.ndarray:
    """``z`` with ``lam o z = r`` per cone (``lam`` in the interior)."""
    z0 = (lam[0] * r[0] - (lam[1:] * r[1:]).sum(axis=0)) / _det(lam)
    z = (r - z0 * lam) / lam[0]
    z[0] = z0
    return z


def _max_step(sc: _Scaling, dirn: np.ndarray) -> np.ndarray:
    """Largest ``t`` with ``lam + t dirn`` in every cone, per wrench (inf if unbounded).

    With ``rho = P(lam^-1/2) dirn`` (the direction seen from ``lam`` scaled to ``e``),
    ``lam + t dirn`` stays in cone ``j`` while ``1 + t (rho_0 - ||rho_1||) >= 0`` (the line
    search of ECOS); ``sc`` holds ``lam / sqrt(det(lam))`` and ``sqrt(det(lam))``.
    """
    lb = sc.lam_bar
    prod = lb[0] * dirn[0] - (lb[1:] * dirn[1:]).sum(axis=0)
    rho1 = dirn[1:] - ((prod + dirn[0]) * sc.lam_bar_den) * lb[1:]
    worst = ((np.sqrt((rho1 * rho1).sum(axis=0)) - prod) / sc.lam_norm).max(axis=0)
    out = np.full(worst.shape, np.inf)
    np.divide(1.0, worst, out=out, where=worst > 0)
    return out


def _apply(block: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Per-cone matrices (d, d, q, n) times vectors (d, q, n)."""
    return (block * z).sum(axis=1)


def _inverse_spd(M: np.ndarray) -> np.ndarray:
    """Inverses of symmetric positive definite (r, r, n) matrices, over the last axis.

    Cholesky ``M = L L^T`` column by column, ``X = L^-1`` row by row, ``M^-1 = X^T X``:
    a few dozen array operations for all ``n`` matrices, after which each solve is one
    product (non-positive-definite matrices give nan, which stops those wrenches).
    """
    r = M.shape[0]
    L = np.zeros_like(M)
    for j in range(r):
        col = M[j:, j] - (L[j:, :j] * L[j, :j]).sum(axis=1)
        L[j, j] = np.sqrt(col[0])
        L[j + 1 :, j] = col[1:] / L[j, j]
    X = np.zeros_like(M)
    diag_inv = 1.0 / L[np.arange(r), np.arange(r)]  # (r, n)
    for i in range(r):
        X[i, i] = diag_inv[i]
        if i:
            X[i, :i] = -(L[i, :i, None] * X[:i, :i]).sum(axis=0) * diag_inv[i]
    return (X[:, :, None] * X[:, None, :]).sum(axis=0)


def _solve(M_inv: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """``M^-1 rhs`` for rhs (r, n) or (r, k, n)."""
    if rhs.ndim == 2:
        return (M_inv * rhs[None]).sum(axis=1)
    return (M_inv[:, :, None] * rhs[None]).sum(axis=1)


class _Scaling:
    """Nesterov-Todd scalings ``W`` of every cone (d, q, n), closed form.

    ``W = eta (2 v v^T - J)`` maps ``u`` and ``s`` to the same point ``lam = W u =
    W^-1 s``; applications are rank-one updates (a dense ``W^-2`` loses its small
    eigenvalues to rounding near the end).
    """

    def __init__(self, u: np.ndarray, s: np.ndarray, sign: np.ndarray) -> None:
        un = np.sqrt(_det(u))
        sn = np.sqrt(_det(s))
        ub = u / un
        sb = s / sn
        gamma = np.sqrt(0.5 + 0.5 * (ub * sb).sum(axis=0))
        w = (sb + sign * ub) / (2.0 * gamma)  # P(w) ub = sb, det(w) = 1
        v = w.copy()
        v[0] += 1.0
        v /= np.sqrt(2.0 * v[0])
        self.sign = sign
        self.eta = np.sqrt(sn / un)
        self.ie2 = un / sn  # eta^-2
        self.jw = sign * w
        self.v = v
        self.jv = sign * v
        self.lam = self.W(u)
        self.lam_norm = np.sqrt(_det(self.lam))
        self.lam_bar = self.lam / self.lam_norm
        self.lam_bar_den = 1.0 / (self.lam_bar[0] + 1.0)

    def W(self, z: np.ndarray) -> np.ndarray:
        """``W z``."""
        return self.eta * (2.0 * self.v * (self.v * z).sum(axis=0) - self.sign * z)

    def W_inv(self, z: np.ndarray) -> np.ndarray:
        """``W^-1 z``."""
        return (2.0 * self.jv * (self.jv * z).sum(axis=0) - self.sign * z) / self.eta

    def W_inv2(self, z: np.ndarray) -> np.ndarray:
        """``W^-2 z``."""
        return self.ie2 * (2.0 * self.jw * (self.jw * z).sum(axis=0) - self.sign * z)


class _Newton:
    """The Newton system of one iteration for the wrenches still running.

    ``solve`` returns a direction for right-hand sides scaled by ``eta`` (1 for the
    affine step, ``1 - sigma`` for the combined one) and complementarity targets
    ``d_s`` (scaled) and ``d_tk``; the Schur complements are factored once per iteration.
    """

    def __init__(self, data: ConicData, AT: np.ndarray, it: _Iterate, sc: _Scaling) -> None:
        self.data, self.AT, self.it, self.sc = data, AT, it, sc
        A, d, q, r, n = data.A, data.d, data.q, data.rank, it.n
        outer = (2.0 * sc.ie2) * sc.jw[:, None] * sc.jw[None]
        M = (data.schur_map @ outer.reshape(-1, n) - data.schur_sign @ sc.ie2).reshape(r, r, n)
        # static regularization: degenerate optima make M singular to rounding
        diag = np.arange(r)
        M[diag, diag] += _REG * M[diag, diag].max(axis=0)
        self.M_inv = _inverse_spd(M)
        self.shape = (d, q, n)
        c3 = data.c.reshape(d, q, 1)
        self.wc = sc.W_inv2(c3)
        # the tau column: M y2 = b + A W^-2 c
        self.y2 = _solve(self.M_inv, it.b + A @ self.wc.reshape(-1, n))
        self.x2 = sc.W_inv2((AT @ self.y2).reshape(self.shape)) - self.wc
        self.denom = (it.b * self.y2).sum(axis=0) - data.c @ self.x2.reshape(-1, n) \
            + it.kappa / it.tau

    def solve(self, eta: Any, d_s: np.ndarray, d_tk: np.ndarray,
              refine: bool) -> tuple[np.ndarray, ...]:
        """Direction ``(dx, dy, dtau, dkappa, ds)`` and its scaled parts and step bound."""
        it, sc, A, AT, c = self.it, self.sc, self.data.A, self.AT, self.data.c
        n = it.n
        qv = sc.W_inv2(eta * it.rd.reshape(self.shape) + sc.W(d_s))
        y1 = _solve(self.M_inv, -eta * it.rp - A @ qv.reshape(-1, n))
        x1 = sc.W_inv2((AT @ y1).reshape(self.shape)) + qv
        dtau = (-eta * it.rg + c @ x1.reshape(-1, n) - (it.b * y1).sum(axis=0)
                + d_tk / it.tau) / self.denom
        dx = x1 + dtau * self.x2
        dy = y1 + dtau * self.y2
        if refine:  # one step of iterative refinement of the primal rows
            err = A @ dx.reshape(-1, n) - it.b * dtau + eta * it.rp
            e_y = _solve(self.M_inv, -err)
            e_x = sc.W_inv2((AT @ e_y).reshape(self.shape))
            e_tau = (c @ e_x.reshape(-1, n) - (it.b * e_y).sum(axis=0)) / self.denom
            dtau = dtau + e_tau
            dx = dx + e_x + e_tau * self.x2
            dy = dy + e_y + e_tau * self.y2
        dkappa = (d_tk - it.kappa * dtau) / it.tau
        ds = (c[:, None] * dtau - eta * it.rd - AT @ dy).reshape(self.shape)  # dual rows
        dxs = sc.W(dx)
        dss = sc.W_inv(ds)
        alpha = np.minimum(_max_step(sc, dxs), _max_step(sc, dss))
        alpha = np.minimum(alpha, np.where(dtau < 0, -it.tau / dtau, np.inf))
        alpha = np.minimum(alpha, np.where(dkappa < 0, -it.kappa / dkappa, np.inf))
        return dx, dy, dtau, dkappa, ds, dxs, dss, alpha


def _into_cone(x: np.ndarray) -> np.ndarray:
    """``x`` shifted along ``e`` into every cone's interior (by ``1 + ||x_1|| - x_0``)."""
    gap = np.sqrt((x[1:] * x[1:]).sum(axis=0)) - x[0]
    x[0] += np.where(gap >= 0, 1.0 + gap, 0.0)
    return x


class _Iterate:
    """The iterates ``(u, s, y, tau, kappa)`` of the running wrenches and their residuals."""

    def __init__(self, data: ConicData, b: np.ndarray, index: np.ndarray) -> None:
        d, q, n = data.d, data.q, b.shape[1]
        self.index, self.b = index, b
        # ECOS's start: least-norm u and least-squares s (A has orthonormal rows), pushed
        # into the cones' interior
        self.u = _into_cone((data.A.T @ b).reshape(d, q, n))
        y = np.broadcast_to((data.A @ data.c)[:, None], (data.rank, n))
        self.s = _into_cone(np.broadcast_to((data.c - data.A.T @ y[:, 0]).reshape(d, q, 1),
                                            (d, q, n)).copy())
        self.y = y.copy()
        self.tau = np.ones(n)
        self.kappa = np.ones(n)

    @property
    def n(self) -> int:
        """Number of running wrenches."""
        return len(self.index)

    def residuals(self, data: ConicData, AT: np.ndarray) -> dict[str, np.ndarray]:
        """Residuals, the relative certificate and the stopping tests' inputs."""
        n = self.n
        U = self.u.reshape(-1, n)
        cu = data.c @ U
        by = (self.b * self.y).sum(axis=0)
        self.rp = data.A @ U - self.b * self.tau
        ys = AT @ self.y + self.s.reshape(-1, n)
        self.rd = ys - data.c[:, None] * self.tau
        self.rg = by - cu - self.kappa
        cnorm = max(float(np.linalg.norm(data.c)), 1e-300)
        ys_norm = np.sqrt((ys * ys).sum(axis=0))  # the Farkas residual ||A^T y + s||
        # residuals relative to the size of what they balance (tau cancels)
        return {
            "cu": cu,
            "by": by,
            "pres": np.sqrt((self.rp * self.rp).sum(axis=0))
            / np.maximum(self.tau, np.sqrt((U * U).sum(axis=0))),
            "dres": np.sqrt((self.rd * self.rd).sum(axis=0))
            / np.maximum(self.tau * cnorm, ys_norm),
            "gap": np.abs(cu - by) / np.maximum(np.maximum(np.abs(cu), np.abs(by)), 1e-300),
            "cert": ys_norm,
        }

    def keep(self, mask: np.ndarray) -> None:
        """Drop the wrenches that stopped."""
        for name in ("index", "tau", "kappa", "rg"):
            setattr(self, name, getattr(self, name)[mask])
        for name in ("b", "y", "rp", "rd"):
            setattr(self, name, getattr(self, name)[:, mask])
        self.u, self.s = self.u[..., mask], self.s[..., mask]


def _record(out: dict[str, np.ndarray], it: _Iterate, res: dict[str, np.ndarray],
            optimal: np.ndarray, infeasible: np.ndarray, done: np.ndarray, steps: int) -> None:
    """Write the stopped wrenches' results into ``out``."""
    where = it.index[done]
    good, bad = optimal[done], infeasible[done]
    out["code"][where] = np.where(good, IPM_OPTIMAL,
                                  np.where(bad, IPM_UNBALANCEABLE, IPM_FAILED))
    out["iterations"][where] = steps
    out["primal_residual"][where] = np.where(good, res["pres"][done], np.nan)
    out["dual_residual"][where] = np.where(good, res["dres"][done], np.nan)
    out["gap"][where] = np.where(
        good, res["gap"][done], np.where(bad, res["cert"][done] / res["by"][done], np.nan))
    opt = optimal & done
    out["u"][:, it.index[opt]] = it.u.reshape(-1, it.n)[:, opt] / it.tau[opt]
    out["objective"][it.index[opt]] = res["cu"][opt] / it.tau[opt]


def _iterate(data: ConicData, b: np.ndarray, index: np.ndarray, tol: float, max_iter: int,
             out: dict[str, np.ndarray]) -> None:
    """Run the homogeneous interior-point iterations for unit right-hand sides ``b`` (r, n)."""
    AT = np.ascontiguousarray(data.A.T)
    sign = _sign(data.d)
    nu = data.q + 1
    it = _Iterate(data, b, index)
    with np.errstate(all="ignore"):
        for step_no in range(max_iter + 1):
            res = it.residuals(data, AT)
            optimal = (res["pres"] <= tol) & (res["dres"] <= tol) & (res["gap"] <= tol)
            infeasible = (res["by"] > 0) & (res["cert"] <= tol * res["by"]) & ~optimal
            done = optimal | infeasible | ~np.isfinite(it.tau)  # nan tau: a breakdown
            if step_no == max_iter:
                done[:] = True
            if done.any():
                _record(out, it, res, optimal, infeasible, done, step_no)
                if done.all():
                    return
                it.keep(~done)
            mu = ((it.u * it.s).sum(axis=(0, 1)) + it.tau * it.kappa) / nu
            sc = _Scaling(it.u, it.s, sign)
            newton = _Newton(data, AT, it, sc)
            lam = sc.lam
            # predictor (affine) step: W d_s = -s
            *_, dtau_a, dkappa_a, _, dxs_a, dss_a, alpha_a = newton.solve(
                1.0, -lam, -it.tau * it.kappa, refine=False)
            sigma = (1.0 - np.minimum(alpha_a, 1.0)) ** 3
            # corrector: centring plus Mehrotra's second-order term
            target = -_circ(lam, lam) - _circ(dxs_a, dss_a)
            target[0] += sigma * mu
            d_s = _inv_circ(lam, target)
            d_tk = sigma * mu - it.tau * it.kappa - dtau_a * dkappa_a
            dx, dy, dtau, dkappa, ds, _, _, alpha = newton.solve(1.0 - sigma, d_s, d_tk,
                                                                 refine=True)
            step = np.minimum(1.0, _STEP * alpha)
            broken = ~(np.isfinite(step) & np.isfinite(dtau) & np.isfinite(dkappa))
            step[broken] = 0.0
            it.u = it.u + step * dx
            it.s = it.s + step * ds
            it.y = it.y + step * dy
            it.tau = it.tau + step * dtau
            it.kappa = it.kappa + step * dkappa
            it.tau[broken] = np.nan
