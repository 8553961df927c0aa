"""Derivatives of a conic program's solution: the implicit function theorem on its KKT system.

The program is Clarabel's ``min 1/2 x'Px + q'x  s.t.  A x + s = b, s in K`` with ``K`` a
product of a zero cone (equalities), non-negative orthants and second-order cones, its dual
``z in K*``. With ``v = z - s`` (Moreau: ``z = Pi(v)``, ``s = Pi(v) - v`` for the
self-dual cones; the zero cone's dual is free, ``z = v``) the optimality conditions are

    F(x, v) = [P x + q + A' Pi(v);  A x + Pi(v) - v - b] = 0,

a system that is differentiable wherever ``Pi`` is, i.e. where strict complementarity
holds (no ``v`` on a cone's boundary). Where its Jacobian
``[[P, A' D], [A, D - I]]`` (``D = dPi(v)``) is also invertible (a unique primal-dual
solution), ``d(x, v) = -F_{x,v}^-1 F_theta``: the LP on its optimal basis, the QP on its
active set, the SOCP on its active cones are the special cases. The value's derivative is
the envelope theorem: ``dV = 1/2 x' dP x + z' (dA x - db)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import sparse

__all__ = ["ConeProgram", "ConicSolution", "ift_jacobian", "solve_cone_program"]

STRICT_MARGIN = 1e-6
"""Below this (relative) distance of ``v`` from a cone's boundary strict complementarity is
taken to fail (Clarabel solves to about 1e-10, so a complementary pair that both vanish sits
near its square root)."""
SINGULAR = 1e-9
"""Relative singular value below which the KKT Jacobian counts as singular."""


@dataclass
class ConeProgram:
    """A conic program in Clarabel's form (dense; the programs here are small).

    Attributes
    ----------
    P : ndarray (n, n)
    q : ndarray (n,)
    A : ndarray (rows, n)
    b : ndarray (rows,)
    cones : list of (kind, size)
        In row order: ``"zero"``, ``"nonneg"`` or ``"soc"``.
    """

    P: np.ndarray
    q: np.ndarray
    A: np.ndarray
    b: np.ndarray
    cones: list[tuple[str, int]] = field(default_factory=list)


@dataclass
class ConicSolution:
    """A solved program: primal ``x``, slack ``s``, dual ``z``, value and Clarabel's status."""

    x: np.ndarray
    s: np.ndarray
    z: np.ndarray
    value: float
    status: str
    iterations: int


def solve_cone_program(prog: ConeProgram, tol: float = 1e-10, keep: dict | None = None
                       ) -> ConicSolution:
    """Solve ``prog`` with Clarabel at tight tolerances; return its primal-dual solution.

    With ``keep`` (a dict owned by the caller) the Clarabel solver is kept there and, when
    only ``b`` changed since (the wrench), updated instead of set up again.
    """
    import clarabel

    solver = None if keep is None else keep.get("solver")
    if keep is not None and solver is not None and np.array_equal(keep["A"], prog.A) \
            and np.array_equal(keep["P"], prog.P):
        solver.update(b=prog.b)
    else:
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        settings.presolve_enable = False  # so that update(b=...) stays allowed
        settings.tol_gap_abs = settings.tol_gap_rel = tol
        settings.tol_feas = settings.tol_ktratio = tol
        settings.max_iter = 400
        cones = []
        for kind, size in prog.cones:
            if kind == "zero":
                cones.append(clarabel.ZeroConeT(size))
            elif kind == "nonneg":
                cones.append(clarabel.NonnegativeConeT(size))
            else:
                cones.append(clarabel.SecondOrderConeT(size))
        solver = clarabel.DefaultSolver(
            sparse.csc_matrix(np.triu(prog.P)), prog.q, sparse.csc_matrix(prog.A), prog.b,
            cones, settings,
        )
        if keep is not None:
            keep.update(solver=solver, A=prog.A.copy(), P=prog.P.copy())
    out = solver.solve()
    x, s, z = np.array(out.x), np.array(out.s), np.array(out.z)
    value = float(0.5 * x @ prog.P @ x + prog.q @ x)
    return ConicSolution(x, s, z, value, str(out.status), int(out.iterations))


def _soc_projection_derivative(v: np.ndarray) -> tuple[np.ndarray, float]:
    """``dPi_SOC(v)`` and the distance of ``v`` from the cone's two boundaries."""
    t, y = v[0], v[1:]
    r = float(np.linalg.norm(y))
    k = len(v)
    margin = abs(r - abs(t))
    if r <= t:
        return np.eye(k), margin
    if r <= -t:
        return np.zeros((k, k)), margin
    u = y / r
    D = np.empty((k, k))
    D[0, 0] = 1.0
    D[0, 1:] = D[1:, 0] = u
    D[1:, 1:] = (1.0 + t / r) * np.eye(k - 1) - (t / r) * np.outer(u, u)
    return 0.5 * D, margin


def projection_derivative(cones: list[tuple[str, int]], v: np.ndarray
                          ) -> tuple[np.ndarray, list[int], float]:
    """``dPi_{K*}(v)`` (block diagonal), the rows of blocks where ``Pi`` has a kink, the margin.

    The margin is the smallest distance of ``v`` from a kink of ``Pi`` (relative to
    ``max(1, |v|_inf)``): how far the solution is from a change of active set.
    """
    n = len(v)
    D = np.zeros((n, n))
    kinks: list[int] = []
    margins = [np.inf]
    scale = max(1.0, float(np.abs(v).max(initial=0.0)))
    row = 0
    for kind, size in cones:
        block = v[row: row + size]
        if kind == "zero":
            D[row: row + size, row: row + size] = np.eye(size)
        elif kind == "nonneg":
            D[row: row + size, row: row + size] = np.diag((block > 0).astype(float))
            kinks.extend(row + np.flatnonzero(np.abs(block) <= STRICT_MARGIN * scale))
            margins.append(float(np.abs(block).min(initial=np.inf)))
        else:
            Db, margin = _soc_projection_derivative(block)
            D[row: row + size, row: row + size] = Db
            if margin <= STRICT_MARGIN * scale:
                kinks.append(row)
            margins.append(margin)
        row += size
    return D, [int(k) for k in kinks], min(margins) / scale


def project(cones: list[tuple[str, int]], v: np.ndarray) -> np.ndarray:
    """``Pi_{K*}(v)``: the projection onto the dual cone (the zero cone's dual is free)."""
    out = v.copy()
    row = 0
    for kind, size in cones:
        block = v[row: row + size]
        if kind == "nonneg":
            out[row: row + size] = np.maximum(block, 0.0)
        elif kind == "soc":
            t, r = block[0], float(np.linalg.norm(block[1:]))
            if r <= t:
                pass
            elif r <= -t:
                out[row: row + size] = 0.0
            else:
                scale = 0.5 * (1.0 + t / r)
                out[row] = 0.5 * (t + r)
                out[row + 1: row + size] = scale * block[1:]
        row += size
    return out


def _residual(prog: ConeProgram, x: np.ndarray, v: np.ndarray) -> np.ndarray:
    z = project(prog.cones, v)
    return np.concatenate([prog.P @ x + prog.q + prog.A.T @ z, prog.A @ x + z - v - prog.b])


def refine(prog: ConeProgram, sol: ConicSolution, steps: int = 3) -> float:
    """Polish ``sol`` in place by Newton steps on ``F(x, v) = 0``; return the final residual.

    Inside a region of fixed active cones ``F`` is smooth and Newton converges
    quadratically from the interior-point answer, to round-off: the multipliers the
    envelope theorem uses are then exact, not those of a central-path point at 1e-10
    (whose error the KKT system's condition number magnifies). A step that does not reduce
    the residual is not taken.
    """
    x, v = sol.x.copy(), sol.z - sol.s
    n = len(x)
    res = _residual(prog, x, v)
    norm = float(np.linalg.norm(res))
    for _ in range(steps):
        D, _, _ = projection_derivative(prog.cones, v)
        M = np.block([[prog.P, prog.A.T @ D], [prog.A, D - np.eye(len(v))]])
        try:
            step = np.linalg.solve(M, res)
        except np.linalg.LinAlgError:
            break
        x_new, v_new = x - step[:n], v - step[n:]
        res_new = _residual(prog, x_new, v_new)
        norm_new = float(np.linalg.norm(res_new))
        if not norm_new < norm:
            break
        x, v, res, norm = x_new, v_new, res_new, norm_new
        if norm <= 1e-15:
            break
    z = project(prog.cones, v)
    sol.x, sol.z, sol.s = x, z, z - v
    sol.value = float(0.5 * x @ prog.P @ x + prog.q @ x)
    return norm


@dataclass
class IFTResult:
    """Derivatives of ``x`` and ``z`` along parameter directions, with the smoothness verdict."""

    dx: np.ndarray
    dz: np.ndarray
    kinks: list[int]
    singular: bool
    null_x: np.ndarray
    null_z: np.ndarray
    inconsistency: float
    margin: float


def ift_jacobian(prog: ConeProgram, sol: ConicSolution, dP: np.ndarray | None, dA: np.ndarray,
                 db: np.ndarray) -> IFTResult:
    """Differentiate the solution along ``p`` parameter directions.

    Parameters
    ----------
    prog, sol : the program and its solution.
    dP : ndarray (p, n, n) or None
        Derivatives of ``P`` (None: ``P`` does not depend on the parameters).
    dA : ndarray (p, rows, n)
    db : ndarray (p, rows)

    Returns
    -------
    IFTResult
        ``dx`` (p, n), ``dz`` (p, rows); ``kinks`` the rows where strict complementarity
        fails, ``singular`` whether the KKT Jacobian is (then ``dx`` is the least-squares,
        minimum-norm solution of the linearized conditions), with the null space of the
        Jacobian in ``null_x`` (k, n) and ``null_z`` (k, rows) and ``inconsistency``, the
        relative residual of the least-squares solution (0 for a consistent system).
    """
    n, rows = prog.A.shape[1], prog.A.shape[0]
    v = sol.z - sol.s
    D, kinks, margin = projection_derivative(prog.cones, v)
    M = np.block([[prog.P, prog.A.T @ D], [prog.A, D - np.eye(rows)]])
    rhs1 = np.einsum("pri,r->pi", dA, sol.z)
    if dP is not None:
        rhs1 = rhs1 + np.einsum("pij,j->pi", dP, sol.x)
    rhs2 = np.einsum("pri,i->pr", dA, sol.x) - db
    rhs = -np.hstack([rhs1, rhs2]).T  # (n + rows, p)
    U, sig, Vt = np.linalg.svd(M)
    cut = SINGULAR * sig[0]
    singular = bool(sig[-1] <= cut)
    inv = np.where(sig > cut, 1.0 / np.where(sig > cut, sig, 1.0), 0.0)
    sol_xv = Vt.T @ (inv[:, None] * (U.T @ rhs))
    dx = sol_xv[:n].T
    dv = sol_xv[n:].T
    dz = dv @ D.T
    null = Vt[sig <= cut]
    inconsistency = 0.0
    if singular:
        resid = M @ sol_xv - rhs
        inconsistency = float(np.linalg.norm(resid) / max(np.linalg.norm(rhs), 1e-300))
    return IFTResult(dx, dz, kinks, singular, null[:, :n], null[:, n:] @ D.T, inconsistency,
                     margin)


def envelope(prog: ConeProgram, sol: ConicSolution, dP: np.ndarray | None, dA: np.ndarray,
             db: np.ndarray) -> np.ndarray:
    """Return the value's derivative along each parameter, ``1/2 x'dPx + z'(dA x - db)``."""
    d = np.einsum("r,pri,i->p", sol.z, dA, sol.x) - db @ sol.z
    if dP is not None:
        d = d + 0.5 * np.einsum("i,pij,j->p", sol.x, dP, sol.x)
    return d
