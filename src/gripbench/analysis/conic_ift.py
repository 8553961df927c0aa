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

from gripbench.analysis.kkt_factor import KKTFactor

__all__ = ["ConeProgram", "ConicSolution", "KKTPoint", "ift_jacobian", "polish", "refine",
           "solve_cone_program"]

STRICT_MARGIN = 1e-6
"""Below this (relative) distance of ``v`` from a cone's boundary strict complementarity is
taken to fail (Clarabel solves to about 1e-10, so a complementary pair that both vanish sits
near its square root)."""
SINGULAR = 1e-9
"""Relative singular value below which the KKT Jacobian counts as singular."""
ROUNDOFF = 1e-14
"""Residual of the KKT conditions (relative to ``max(1, |v|_inf)``) at which the Newton
polish stops: round-off (a further step changes the point by about 1e-16)."""
CHORD = 1e-3
"""A Newton step that cuts the KKT residual by this factor or more is followed by a chord
step (the same LU factors) rather than a fresh factorization."""
RCOND_LU = 1e-6
"""Estimated reciprocal condition number (1-norm, of the kept rows' system) from which the
LU factors are trusted. ``cond_2 <= size * cond_1`` and LAPACK's estimate is within a small
factor of ``cond_1``, so above it the SVD's cut at :data:`SINGULAR` would not call the
system singular either; below it the kept rows' SVD decides."""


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


class _ConeIndex:
    """Row indices of a cone list, second-order blocks grouped by size (for vectorized maps)."""

    def __init__(self, cones: list[tuple[str, int]]) -> None:
        zero: list[int] = []
        nonneg: list[int] = []
        soc: dict[int, list[list[int]]] = {}
        row = 0
        for kind, size in cones:
            rows = list(range(row, row + size))
            if kind == "zero":
                zero.extend(rows)
            elif kind == "nonneg":
                nonneg.extend(rows)
            else:
                soc.setdefault(size, []).append(rows)
            row += size
        self.rows = row
        self.zero = np.array(zero, dtype=int)
        self.nonneg = np.array(nonneg, dtype=int)
        self.soc = [np.array(blocks, dtype=int) for blocks in soc.values()]
        # flat positions in a (rows, rows) matrix: the diagonal of the zero and non-negative
        # rows, and each second-order group's (b, k, k) blocks
        self.zero_diag = self.zero * (row + 1)
        self.nonneg_diag = self.nonneg * (row + 1)
        self.soc_flat = [(b[:, :, None] * row + b[:, None, :]).ravel() for b in self.soc]


_INDEX: dict[tuple[tuple[str, int], ...], _ConeIndex] = {}


def _index(cones: list[tuple[str, int]]) -> _ConeIndex:
    key = tuple(cones)
    index = _INDEX.get(key)
    if index is None:
        index = _INDEX[key] = _ConeIndex(cones)
    return index


def _soc_parts(V: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                         np.ndarray]:
    """Per row of ``V`` (b, k): ``t``, ``|y|``, ``y / |y|`` (0 at 0), inside and polar masks."""
    t, Y = V[:, 0], V[:, 1:]
    r = np.sqrt(np.einsum("bi,bi->b", Y, Y))
    U = Y / np.where(r > 0.0, r, 1.0)[:, None]
    return t, r, U, r <= t, r <= -t


def _soc_derivatives(V: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``dPi_SOC`` of each row of ``V`` (b, k) as (b, k, k), and each row's margin (b,)."""
    k = V.shape[1]
    t, r, U, inside, polar = _soc_parts(V)
    mid = ~inside & ~polar
    ratio = np.where(mid, t / np.where(r > 0.0, r, 1.0), 0.0)
    out = np.empty((len(V), k, k))
    out[:, 0, 0] = np.where(inside, 1.0, np.where(polar, 0.0, 0.5))
    edge = np.where(mid, 0.5, 0.0)[:, None] * U
    out[:, 0, 1:] = edge
    out[:, 1:, 0] = edge
    diag = np.where(inside, 1.0, np.where(polar, 0.0, 0.5 * (1.0 + ratio)))
    out[:, 1:, 1:] = (-0.5 * ratio)[:, None, None] * (U[:, :, None] * U[:, None, :])
    out[:, 1:, 1:] += diag[:, None, None] * np.eye(k - 1)
    return out, np.abs(r - np.abs(t))


def projection_derivative(cones: list[tuple[str, int]], v: np.ndarray
                          ) -> tuple[np.ndarray, list[int], float]:
    """``dPi_{K*}(v)`` (block diagonal), the rows of blocks where ``Pi`` has a kink, the margin.

    The margin is the smallest distance of ``v`` from a kink of ``Pi`` (relative to
    ``max(1, |v|_inf)``): how far the solution is from a change of active set.
    """
    index = _index(cones)
    D = np.zeros((len(v), len(v)))
    flat = D.reshape(-1)
    kinks: list[int] = []
    margins = [np.inf]
    scale = max(1.0, float(np.abs(v).max(initial=0.0)))
    flat[index.zero_diag] = 1.0
    if index.nonneg.size:
        block = v[index.nonneg]
        flat[index.nonneg_diag] = block > 0
        kinks.extend(index.nonneg[np.abs(block) <= STRICT_MARGIN * scale].tolist())
        margins.append(float(np.abs(block).min()))
    for blocks, positions in zip(index.soc, index.soc_flat):
        Db, margin = _soc_derivatives(v[blocks])
        flat[positions] = Db.reshape(-1)
        kinks.extend(blocks[margin <= STRICT_MARGIN * scale, 0].tolist())
        margins.append(float(margin.min()))
    return D, sorted(int(k) for k in kinks), min(margins) / scale


def project(cones: list[tuple[str, int]], v: np.ndarray) -> np.ndarray:
    """``Pi_{K*}(v)``: the projection onto the dual cone (the zero cone's dual is free)."""
    index = _index(cones)
    out = v.copy()
    if index.nonneg.size:
        out[index.nonneg] = np.maximum(v[index.nonneg], 0.0)
    for blocks in index.soc:
        t, r, U, inside, polar = _soc_parts(v[blocks])
        half = 0.5 * (t + r)
        out[blocks[:, 0]] = np.where(inside, t, np.where(polar, 0.0, half))
        out[blocks[:, 1:]] = np.where(inside, r, np.where(polar, 0.0, half))[:, None] * U
    return out


def _residual(prog: ConeProgram, x: np.ndarray, v: np.ndarray) -> np.ndarray:
    z = project(prog.cones, v)
    return np.concatenate([prog.P @ x + prog.q + prog.A.T @ z, prog.A @ x + z - v - prog.b])


@dataclass
class KKTPoint:
    """``dPi(v)`` at a polished point, its kinks and margin, and the KKT Jacobian's factors."""

    D: np.ndarray
    kinks: list[int]
    margin: float
    factor: KKTFactor


def polish(prog: ConeProgram, sol: ConicSolution, steps: int = 3) -> tuple[float, KKTPoint]:
    """Newton-polish ``sol`` in place (see :func:`refine`); return the residual and the point.

    After a step that cut the residual by :data:`CHORD` or more the next step reuses the
    same factors (a chord step: the Jacobian moved by about the step, so it still contracts
    by about as much); a chord step that does not reach round-off is followed by fresh
    factors. The returned :class:`KKTPoint` holds ``dPi`` and the LU factors of the KKT
    Jacobian at the final ``v``, for :func:`ift_jacobian` (factors are rebuilt only where
    ``dPi`` changed: on the optimal basis of an LP it does not).
    """
    x, v = sol.x.copy(), sol.z - sol.s
    n = len(x)
    res = _residual(prog, x, v)
    norm = float(np.linalg.norm(res))
    D, kinks, margin = projection_derivative(prog.cones, v)
    factor = KKTFactor(prog.P, prog.A, D)
    fresh = True  # the factors are those at the current v

    def refresh() -> None:
        nonlocal D, kinks, margin, factor, fresh
        D_new, kinks, margin = projection_derivative(prog.cones, v)
        if not np.array_equal(D_new, D):
            factor = KKTFactor(prog.P, prog.A, D_new)
        D, fresh = D_new, True

    taken = 0
    while taken < steps and norm > ROUNDOFF * max(1.0, float(np.abs(v).max(initial=0.0))):
        step = factor.solve(res) if factor.ok else factor.lstsq(res, SINGULAR)[0]
        x_new, v_new = x - step[:n], v - step[n:]
        res_new = _residual(prog, x_new, v_new)
        norm_new = float(np.linalg.norm(res_new))
        if not norm_new < norm:
            if fresh:
                break
            refresh()  # the chord step did not help: a Newton step from here
            continue
        taken += 1
        chord = fresh and norm_new <= CHORD * norm
        x, v, res, norm = x_new, v_new, res_new, norm_new
        if chord:
            fresh = False
        else:
            refresh()
    if not fresh:
        refresh()
    z = project(prog.cones, v)
    sol.x, sol.z, sol.s = x, z, z - v
    sol.value = float(0.5 * x @ prog.P @ x + prog.q @ x)
    return norm, KKTPoint(D, kinks, margin, factor)


def refine(prog: ConeProgram, sol: ConicSolution, steps: int = 3) -> float:
    """Polish ``sol`` in place by Newton steps on ``F(x, v) = 0``; return the final residual.

    Inside a region of fixed active cones ``F`` is smooth and Newton converges
    quadratically from the interior-point answer, to round-off: the multipliers the
    envelope theorem uses are then exact, not those of a central-path point at 1e-10
    (whose error the KKT system's condition number magnifies). A step that does not reduce
    the residual is not taken.
    """
    return polish(prog, sol, steps)[0]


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
    method: str = "lu"


def ift_jacobian(prog: ConeProgram, sol: ConicSolution, dP: np.ndarray | None, dA: np.ndarray,
                 db: np.ndarray, point: KKTPoint | None = None) -> IFTResult:
    """Differentiate the solution along ``p`` parameter directions.

    Parameters
    ----------
    prog, sol : the program and its solution.
    dP : ndarray (p, n, n) or None
        Derivatives of ``P`` (None: ``P`` does not depend on the parameters).
    dA : ndarray (p, rows, n)
    db : ndarray (p, rows)
    point : KKTPoint, optional
        The factors at ``sol`` from :func:`polish` (else computed here).

    Returns
    -------
    IFTResult
        ``dx`` (p, n), ``dz`` (p, rows); ``kinks`` the rows where strict complementarity
        fails, ``singular`` whether the KKT Jacobian is (then ``dx`` is the least-squares,
        minimum-norm solution of the linearized conditions), with the null space of the
        Jacobian in ``null_x`` (k, n) and ``null_z`` (k, rows) and ``inconsistency``, the
        relative residual of the least-squares solution (0 for a consistent system).
        ``method`` says how it was solved: ``"lu"`` (the kept rows' LU factors, where their
        estimated reciprocal condition number is at least :data:`RCOND_LU`) or ``"svd"``
        (the kept rows' singular value decomposition, cut at :data:`SINGULAR`; the dropped
        rows follow exactly).
    """
    n, rows = prog.A.shape[1], prog.A.shape[0]
    if point is None:
        D, kinks, margin = projection_derivative(prog.cones, sol.z - sol.s)
        point = KKTPoint(D, kinks, margin, KKTFactor(prog.P, prog.A, D))
    D = point.D
    rhs1 = np.einsum("pri,r->pi", dA, sol.z)
    if dP is not None:
        rhs1 = rhs1 + np.einsum("pij,j->pi", dP, sol.x)
    rhs2 = np.einsum("pri,i->pr", dA, sol.x) - db
    rhs = -np.hstack([rhs1, rhs2]).T  # (n + rows, p)
    if point.factor.ok and point.factor.rcond >= RCOND_LU:
        sol_xv = point.factor.solve(rhs)
        dx, dv = sol_xv[:n].T, sol_xv[n:].T
        empty = np.zeros((0, n)), np.zeros((0, rows))
        return IFTResult(dx, dv @ D.T, point.kinks, False, *empty, 0.0, point.margin)
    sol_xv, null, inconsistency = point.factor.lstsq(rhs, SINGULAR)
    singular = len(null) > 0
    dx = sol_xv[:n].T
    dv = sol_xv[n:].T
    return IFTResult(dx, dv @ D.T, point.kinks, singular, null[:, :n], null[:, n:] @ D.T,
                     inconsistency if singular else 0.0, point.margin, "svd")


def envelope(prog: ConeProgram, sol: ConicSolution, dP: np.ndarray | None, dA: np.ndarray,
             db: np.ndarray) -> np.ndarray:
    """Return the value's derivative along each parameter, ``1/2 x'dPx + z'(dA x - db)``."""
    d = np.einsum("r,pri,i->p", sol.z, dA, sol.x) - db @ sol.z
    if dP is not None:
        d = d + 0.5 * np.einsum("i,pij,j->p", sol.x, dP, sol.x)
    return d
