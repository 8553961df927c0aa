"""A vectorized primal-dual interior-point method for many exact-DFD SOCPs at once.

It solves the padded standard conic form of :mod:`.conic_form`,
``minimize c^T u subject to A u = b, u in K``, for ``n`` right-hand sides together, with
the cone algebra of :mod:`.cone_algebra` (the numpy engine: every ``nonneg`` row a padded
cone of dimension 1). The compiled engine (:mod:`.ipm_kernel`, :mod:`.ipm_single`) runs the
same method on the same problem with those rows as orthant entries beside the cones
(:class:`.conic_form.ConeSplit`), which is the same iteration up to rounding: the
Nesterov-Todd scaling of a cone of dimension 1 is the orthant's ``sqrt(s / u)``.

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

from gripbench.programs.socp.cone_blocks import map_wrenches
from gripbench.programs.socp_batch.cone_algebra import (
    Scaling,
    into_cone,
    inverse_spd,
    jordan_divide,
    jordan_product,
    max_step,
    sign_diagonal,
    spd_solve,
)
from gripbench.programs.socp_batch.conic_form import ConicData, conic_data
from gripbench.programs.socp_batch.ipm_columns import (
    OUT_CODE,
    OUT_DRES,
    OUT_GAP,
    OUT_ITER,
    OUT_OBJ,
    OUT_PRES,
    OUT_U,
)

__all__ = [
    "ENGINES",
    "IPM_FAILED",
    "IPM_OPTIMAL",
    "IPM_UNBALANCEABLE",
    "BatchResult",
    "ConicData",
    "conic_data",
    "one_pack",
    "one_result",
    "one_row_size",
    "solve_conic_batch",
    "solve_conic_one",
]

IPM_OPTIMAL, IPM_UNBALANCEABLE, IPM_FAILED = 0, 1, 2
"""Codes of :attr:`BatchResult.code`: converged, infeasibility certificate, not converged."""

_REG = 1e-15
_STEP = 0.99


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


ENGINES = ("compiled", "numpy")
"""How :func:`solve_conic_batch` iterates: one compiled loop per wrench (:mod:`.ipm_kernel`),
or all wrenches together as numpy array operations (the reference)."""


def solve_conic_batch(
    data: ConicData, wrenches: np.ndarray, *, tol: float = 1e-9, max_iter: int = 50,
    engine: str = "compiled",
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
    engine : {"compiled", "numpy"}
        The same method either way (see :data:`ENGINES`); the two agree to rounding.

    Returns
    -------
    BatchResult
    """
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")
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
    mapped = map_wrenches(data.wrench_map, W_ext)  # exact products about the centroid
    rows = -mapped / data.row_scale
    whole = np.linalg.norm(rows, axis=1)
    off_range = np.linalg.norm(rows @ data.null_map, axis=1) > tol * whole
    zero = whole == 0
    B = data.rhs_map @ mapped.T  # (r, n)
    bnorm = np.linalg.norm(B, axis=0)
    out["code"][off_range] = IPM_UNBALANCEABLE
    out["gap"][off_range] = 0.0
    out["code"][zero] = IPM_OPTIMAL
    out["u"][:, zero] = 0.0
    for key in ("objective", "primal_residual", "dual_residual", "gap"):
        out[key][zero] = 0.0
    live = np.flatnonzero(~off_range & ~zero)
    if live.size:
        run = _iterate_compiled if engine == "compiled" else _iterate
        run(data, B[:, live] / bnorm[live], live, tol, max_iter, out)
        out["u"][:, live] *= bnorm[live]
        out["objective"][live] *= bnorm[live]
    forces = (data.force_map @ out.pop("u")).T.reshape(n, -1, 4)
    return BatchResult(forces=forces, **out)


def solve_conic_one(data: ConicData, w_ext: np.ndarray, *, tol: float = 1e-9,
                    max_iter: int = 50, pack: np.ndarray | None = None,
                    identity_map: bool = False) -> BatchResult:
    """:func:`solve_conic_batch` for one wrench (6,) by the lane-free compiled kernel.

    The same normalization, zero and off-range tests, method and certificates as
    :func:`solve_conic_batch` (engine ``"compiled"``), without the lanes
    (:func:`.ipm_single.solve_packed`); the result has ``n = 1``. ``pack`` is
    :func:`one_pack` of ``data`` (built here when not given: a caller that solves many
    keeps it); ``identity_map`` says that ``data.wrench_map`` is the identity, which skips
    mapping.
    """
    from gripbench.programs.socp_batch.ipm_single import solve_packed

    w = np.asarray(w_ext, dtype=float)
    mapped = w if identity_map else map_wrenches(data.wrench_map, w[None])[0]
    row = np.empty(one_row_size(data))
    forces = np.empty(data.force_map.shape[0])
    solve_packed(one_pack(data) if pack is None else pack, data.rank,
                 np.ascontiguousarray(mapped), float(tol), int(max_iter), row, forces)
    return one_result(row, forces)


def one_pack(data: ConicData) -> np.ndarray:
    """Return the constants of ``data`` as :func:`.ipm_single.solve_packed` takes them."""
    from gripbench.programs.socp_batch.ipm_single import single_pack

    split = data.split
    return single_pack(split.A_cones, split.c_cones, split.A_orth, split.c_orth,
                       data.rhs_map, data.null_map, data.row_scale,
                       data.force_map @ split.to_u)


def one_row_size(data: ConicData) -> int:
    """Length of one output row of the compiled kernels."""
    return OUT_U + data.split.size


def one_result(row: np.ndarray, forces: np.ndarray) -> BatchResult:
    """Return the :class:`BatchResult` (n = 1) of one output row and its forces (4 m,)."""
    return BatchResult(
        code=np.array([int(row[OUT_CODE])]), forces=forces.reshape(1, -1, 4),
        objective=row[OUT_OBJ:OUT_OBJ + 1].copy(), iterations=np.array([int(row[OUT_ITER])]),
        primal_residual=row[OUT_PRES:OUT_PRES + 1].copy(),
        dual_residual=row[OUT_DRES:OUT_DRES + 1].copy(), gap=row[OUT_GAP:OUT_GAP + 1].copy(),
    )


def _iterate_compiled(data: ConicData, b: np.ndarray, index: np.ndarray, tol: float,
                      max_iter: int, out: dict[str, np.ndarray]) -> None:
    """Run :func:`.ipm_kernel.hsde_kernel` for unit right-hand sides ``b`` (r, n)."""
    from gripbench.programs.socp_batch.ipm_kernel import LANES, hsde_kernel

    split, n = data.split, b.shape[1]
    rows = kernel_rows(n, split.size)
    hsde_kernel(split.A_cones, split.c_cones, split.A_orth, split.c_orth,
                np.ascontiguousarray(b.T), float(tol), int(max_iter), min(LANES, n), rows)
    code = rows[:, OUT_CODE].astype(int)
    out["code"][index] = code
    out["iterations"][index] = rows[:, OUT_ITER].astype(int)
    opt = code == IPM_OPTIMAL
    out["u"][:, index[opt]] = split.to_u @ rows[opt, OUT_U:].T
    for key, col in (("objective", OUT_OBJ), ("primal_residual", OUT_PRES),
                     ("dual_residual", OUT_DRES), ("gap", OUT_GAP)):
        out[key][index] = rows[:, col]


def kernel_rows(n: int, size: int) -> np.ndarray:
    """Output rows of :func:`.ipm_kernel.hsde_kernel` before it runs: failed, nan, no steps.

    Shape ``(n, OUT_U + size)``, ``size`` the variables of one wrench
    (:attr:`.conic_form.ConeSplit.size`).
    """
    rows = np.full((n, OUT_U + size), np.nan)
    rows[:, OUT_CODE] = IPM_FAILED
    rows[:, OUT_ITER] = 0.0
    return rows


class _Newton:
    """The Newton system of one iteration for the wrenches still running.

    ``solve`` returns a direction for right-hand sides scaled by ``eta`` (1 for the
    affine step, ``1 - sigma`` for the combined one) and complementarity targets
    ``d_s`` (scaled) and ``d_tk``; the Schur complements are factored once per iteration.
    """

    def __init__(self, data: ConicData, AT: np.ndarray, it: _Iterate, sc: Scaling) -> None:
        self.data, self.AT, self.it, self.sc = data, AT, it, sc
        A, d, q, r, n = data.A, data.d, data.q, data.rank, it.n
        outer = (2.0 * sc.ie2) * sc.jw[:, None] * sc.jw[None]
        M = (data.schur_map @ outer.reshape(-1, n) - data.schur_sign @ sc.ie2).reshape(r, r, n)
        # static regularization: degenerate optima make M singular to rounding
        diag = np.arange(r)
        M[diag, diag] += _REG * M[diag, diag].max(axis=0)
        self.M_inv = inverse_spd(M)
        self.shape = (d, q, n)
        c3 = data.c.reshape(d, q, 1)
        self.wc = sc.W_inv2(c3)
        # the tau column: M y2 = b + A W^-2 c
        self.y2 = spd_solve(self.M_inv, it.b + A @ self.wc.reshape(-1, n))
        self.x2 = sc.W_inv2((AT @ self.y2).reshape(self.shape)) - self.wc
        self.denom = (it.b * self.y2).sum(axis=0) - data.c @ self.x2.reshape(-1, n) \
            + it.kappa / it.tau

    def solve(self, eta: Any, d_s: np.ndarray, d_tk: np.ndarray,
              refine: bool) -> tuple[np.ndarray, ...]:
        """Direction ``(dx, dy, dtau, dkappa, ds)`` and its scaled parts and step bound."""
        it, sc, A, AT, c = self.it, self.sc, self.data.A, self.AT, self.data.c
        n = it.n
        qv = sc.W_inv2(eta * it.rd.reshape(self.shape) + sc.W(d_s))
        y1 = spd_solve(self.M_inv, -eta * it.rp - A @ qv.reshape(-1, n))
        x1 = sc.W_inv2((AT @ y1).reshape(self.shape)) + qv
        dtau = (-eta * it.rg + c @ x1.reshape(-1, n) - (it.b * y1).sum(axis=0)
                + d_tk / it.tau) / self.denom
        dx = x1 + dtau * self.x2
        dy = y1 + dtau * self.y2
        if refine:  # one step of iterative refinement of the primal rows
            err = A @ dx.reshape(-1, n) - it.b * dtau + eta * it.rp
            e_y = spd_solve(self.M_inv, -err)
            e_x = sc.W_inv2((AT @ e_y).reshape(self.shape))
            e_tau = (c @ e_x.reshape(-1, n) - (it.b * e_y).sum(axis=0)) / self.denom
            dtau = dtau + e_tau
            dx = dx + e_x + e_tau * self.x2
            dy = dy + e_y + e_tau * self.y2
        dkappa = (d_tk - it.kappa * dtau) / it.tau
        ds = (c[:, None] * dtau - eta * it.rd - AT @ dy).reshape(self.shape)  # dual rows
        dxs = sc.W(dx)
        dss = sc.W_inv(ds)
        alpha = np.minimum(max_step(sc, dxs), max_step(sc, dss))
        alpha = np.minimum(alpha, np.where(dtau < 0, -it.tau / dtau, np.inf))
        alpha = np.minimum(alpha, np.where(dkappa < 0, -it.kappa / dkappa, np.inf))
        return dx, dy, dtau, dkappa, ds, dxs, dss, alpha


class _Iterate:
    """The iterates ``(u, s, y, tau, kappa)`` of the running wrenches and their residuals."""

    def __init__(self, data: ConicData, b: np.ndarray, index: np.ndarray) -> None:
        d, q, n = data.d, data.q, b.shape[1]
        self.index, self.b = index, b
        # ECOS's start: least-norm u and least-squares s (A has orthonormal rows), pushed
        # into the cones' interior
        self.u = into_cone((data.A.T @ b).reshape(d, q, n))
        y = np.broadcast_to((data.A @ data.c)[:, None], (data.rank, n))
        self.s = into_cone(np.broadcast_to((data.c - data.A.T @ y[:, 0]).reshape(d, q, 1),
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
    sign = sign_diagonal(data.d)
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
            sc = Scaling(it.u, it.s, sign)
            newton = _Newton(data, AT, it, sc)
            lam = sc.lam
            # predictor (affine) step: W d_s = -s
            *_, dtau_a, dkappa_a, _, dxs_a, dss_a, alpha_a = newton.solve(
                1.0, -lam, -it.tau * it.kappa, refine=False)
            sigma = (1.0 - np.minimum(alpha_a, 1.0)) ** 3
            # corrector: centring plus Mehrotra's second-order term
            target = -jordan_product(lam, lam) - jordan_product(dxs_a, dss_a)
            target[0] += sigma * mu
            d_s = jordan_divide(lam, target)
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
