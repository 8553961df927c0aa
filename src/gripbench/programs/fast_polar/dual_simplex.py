"""A small dense dual simplex for the linearized DFD in six dimensions.

The primal LP of the linearized DFD, in row-scaled form, is

    minimize 1^T lambda   subject to   Ws lambda = z,   lambda >= 0      (Ws: 6 x N)

A *basis* is six column indices ``B`` with ``Ws_B`` invertible. Its polar point is
``u = Ws_B^{-T} 1`` and its basic values ``x = Ws_B^{-1} z``. The basis is *dual feasible*
when ``Ws^T u <= 1`` (``u`` is a vertex of the polar polytope ``Q*``; the six wrenches of
``B`` span a facet, or a simplex inside a facet, of ``conv(Ws)``), and *optimal* when also
``x >= 0``. Then ``lambda_B = x`` and ``1^T x = z^T u`` is the polar LP's value: the pair
``(x, u)`` is its own certificate of optimality.

Along a smooth trajectory the optimal basis of one wrench is dual feasible, and usually
optimal or a pivot or two away, for the next: :func:`dual_simplex` starts from it, keeps
``Ws^T u <= 1`` at every pivot and stops when ``x >= 0``. Dantzig's rule (most negative
``x``, largest pivot among ratio-test ties) is used first; after ``bland_after`` pivots it
switches to Bland's rule (smallest indices), which cannot cycle on the degenerate faces
that symmetric grasps have.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

__all__ = [
    "SimplexResult",
    "basis_from_vertex",
    "certify",
    "dual_simplex",
]

X_TOL = 1e-12
"""A basic value ``x_i >= -X_TOL * ||x||_1`` counts as non-negative."""
FEAS_TOL = 1e-11
"""A polar point is feasible when ``max Ws^T u <= 1 + FEAS_TOL``."""
PIVOT_TOL = 1e-9
"""Entries of the pivot row smaller than this (relative to its largest) are not pivots."""
RATIO_TIE = 1e-12
"""Ratio-test values within this of the minimum are ties."""


@dataclass
class SimplexResult:
    """Outcome of :func:`dual_simplex`.

    Attributes
    ----------
    basis : ndarray of int, shape (6,)
    inverse : ndarray, shape (6, 6)
        ``Ws_B^{-1}``, freshly inverted at the end.
    x : ndarray, shape (6,)
        Basic values ``Ws_B^{-1} z``.
    u : ndarray, shape (6,)
        Polar point ``Ws_B^{-T} 1`` (row-scaled space).
    pivots : int
    optimal : bool
        True when ``(x, u)`` passed :func:`certify`.
    message : str
    """

    basis: np.ndarray
    inverse: np.ndarray
    x: np.ndarray
    u: np.ndarray
    pivots: int
    optimal: bool
    message: str = ""


def certify(Ws: np.ndarray, x: np.ndarray, u: np.ndarray) -> bool:
    """Whether ``x >= 0`` and ``Ws^T u <= 1`` within :data:`X_TOL` and :data:`FEAS_TOL`."""
    scale = max(float(np.abs(x).sum()), 1e-300)
    if float(x.min()) < -X_TOL * scale:
        return False
    return float((u @ Ws).max()) <= 1.0 + FEAS_TOL


def _invert(Ws: np.ndarray, basis: np.ndarray) -> np.ndarray | None:
    try:
        inv = np.linalg.inv(Ws[:, basis])
    except np.linalg.LinAlgError:
        return None
    return inv if np.all(np.isfinite(inv)) else None


def dual_simplex(
    Ws: np.ndarray,
    z: np.ndarray,
    basis: np.ndarray,
    inverse: np.ndarray | None = None,
    *,
    max_pivots: int = 200,
    bland_after: int = 30,
) -> SimplexResult:
    """Dual simplex from a dual-feasible basis to the optimum of ``min 1^T l, Ws l = z, l>=0``.

    Parameters
    ----------
    Ws : ndarray, shape (6, N)
        Row-scaled primitive wrenches.
    z : ndarray, shape (6,)
        Row-scaled right-hand side (``-w_ext`` scaled).
    basis : ndarray of int, shape (6,)
        A dual-feasible starting basis (``Ws^T u <= 1``).
    inverse : ndarray, shape (6, 6), optional
        ``Ws_B^{-1}`` if known.
    max_pivots : int
    bland_after : int
        Pivots with Dantzig's rule before switching to Bland's rule.

    Returns
    -------
    SimplexResult
        ``optimal=False`` when the pivot limit was hit, a basis became singular, or the
        LP is infeasible (no pivot in a row with negative ``x``: ``z`` is outside
        ``cone(Ws)``).
    """
    basis = np.array(basis, dtype=np.intp)
    inv = _invert(Ws, basis) if inverse is None else np.array(inverse, dtype=float)
    if inv is None:
        return SimplexResult(basis, np.full((6, 6), np.nan), np.full(6, np.nan),
                             np.full(6, np.nan), 0, False, "singular starting basis")
    pivots = 0
    fresh = inverse is None
    while True:
        x = inv @ z
        xl = x.tolist()
        threshold = -X_TOL * max(sum(abs(v) for v in xl), 1e-300)
        negative = [i for i, v in enumerate(xl) if v < threshold]
        if not negative:
            if not fresh:  # re-invert once and look again before claiming optimality
                inv = _invert(Ws, basis)
                fresh = True
                if inv is None:
                    break
                continue
            u = inv.sum(axis=0)  # Ws_B^{-T} 1
            ok = certify(Ws, x, u)
            msg = "" if ok else "final basis is not dual feasible"
            return SimplexResult(basis, inv, x, u, pivots, ok, msg)
        if pivots >= max_pivots:
            return SimplexResult(basis, inv, x, inv.sum(axis=0), pivots, False,
                                 f"pivot limit {max_pivots} reached")
        bland = pivots >= bland_after
        if bland:
            r = min(negative, key=lambda i: basis[i])
        else:
            r = min(negative, key=xl.__getitem__)
        # reduced costs d = 1 - Ws^T u and the pivot row alpha = (Ws_B^{-1} Ws)_r at once
        both = np.stack((inv.sum(axis=0), inv[r])) @ Ws
        alpha = both[1]
        alpha[basis] = 0.0  # basic columns: exactly 0 (and 1 at r, never a candidate)
        cand = np.flatnonzero(alpha < -PIVOT_TOL * float(np.abs(alpha).max()))
        if cand.size == 0:
            return SimplexResult(basis, inv, x, inv.sum(axis=0), pivots, False,
                                 "infeasible: the wrench is outside the primitive cone")
        step = np.maximum(1.0 - both[0, cand], 0.0) / -alpha[cand]
        ties = cand[step <= float(step.min()) + RATIO_TIE]
        q = int(ties.min()) if bland else int(ties[np.argmin(alpha[ties])])
        col = inv @ Ws[:, q]
        new_r = inv[r] / col[r]
        inv -= np.outer(col, new_r)
        inv[r] = new_r
        basis[r] = q
        fresh = False
        pivots += 1
    return SimplexResult(basis, np.full((6, 6), np.nan), np.full(6, np.nan),
                         np.full(6, np.nan), pivots, False, "singular basis after a pivot")


def basis_from_vertex(Ws: np.ndarray, u: np.ndarray, tol: float = 1e-9) -> np.ndarray | None:
    """Six linearly independent columns on the face ``Ws^T u = 1`` of a polar vertex ``u``.

    Returns None when the face does not have rank six (``u`` is not a vertex).
    """
    face = np.flatnonzero(u @ Ws >= 1.0 - tol)
    if face.size < 6:
        return None
    _, _, perm = scipy.linalg.qr(Ws[:, face], pivoting=True, mode="economic")
    basis = np.sort(face[perm[:6]])
    inv = _invert(Ws, basis)
    if inv is None or np.linalg.cond(Ws[:, basis]) > 1e12:
        return None
    return basis
