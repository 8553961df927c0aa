"""A certified bracket on the smallest value of a support function over the unit sphere.

For a compact convex set ``C`` in ``R^6`` with the origin in its interior, the radius of the
largest origin-centred ball inside ``C`` is ``eps = min_{|u| = 1} h(u)``, where
``h(u) = max_{x in C} u . x`` is the support function. :func:`bracket_min_support` brackets
``eps`` with an oracle that evaluates ``h`` (and returns the points attaining it) and small
LPs (HiGHS); it builds no convex hull.

Polar form. ``h`` is positively homogeneous, so ``eps = 1 / R`` with
``R = max {|u| : u in C°}`` and the polar body ``C° = {u : h(u) <= 1}``.

Upper bound on ``eps``. Every direction ``u`` gives ``eps <= h(u) / |u|``: the smallest
value over the directions tried (the points the LPs below return).

Lower bound on ``eps``: branch and bound over boxes for ``R``. For points ``X`` of ``C``
(an inscribed polytope) the polytope ``P = {u : x . u <= 1, x in X}`` contains ``C°``. On a
box ``lo <= u <= hi`` the concave envelope of ``|u|^2`` is the linear function
``sum_j (lo_j + hi_j) u_j - lo_j hi_j``, so the LP

    maximize  sum_j (lo_j + hi_j) u_j - lo_j hi_j   subject to   X u <= 1,  lo <= u <= hi

bounds ``|u|^2`` over ``C°`` in the box from above; its gap is at most
``sum_j (hi_j - lo_j)^2 / 4``. The first box is the bounding box of ``P`` (twelve LPs).
Boxes are split in half along their widest side, the box with the largest bound first; a
box whose bound falls below ``(1 / upper)^2`` holds no better point and is dropped. The
largest bound over all boxes, open or dropped, bounds ``R^2``: ``eps >= 1 / sqrt(bound)``.

Refinement of ``X`` (Kelley cuts). At each LP solution ``u*`` the oracle gives ``h(u*)``;
when ``h(u*) > 1`` the point of ``C`` attaining it joins ``X``, cutting ``u*`` off ``P``, so
``P`` tightens around ``C°`` exactly where the maximum is sought. When the oracle is ``h_X``
itself (a polytope given by its points: ``exact_model``) no point is added and the bracket is
that of the polytope's own ``eps``. Bounds stay valid at every step: cuts only shrink ``P``,
so earlier box bounds remain upper bounds.

Sums. For a Minkowski sum ``C = sum_g conv({0} u C_g)`` (``combine="sum"``) the support
function is ``sum_g max(0, h_g(u))``; ``P`` gets one variable ``s_g >= max(0, x . u)``
(``x in X_g``) per group and the row ``sum_g s_g <= 1``.

The bounds are as exact as the LP solutions (HiGHS's default tolerances, about 1e-9 in the
constraints).
"""

from __future__ import annotations

import heapq
import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from .errors import SolverError

__all__ = ["Bracket", "Oracle", "bracket_min_support"]

Oracle = Callable[[np.ndarray], tuple[np.ndarray, list[np.ndarray]]]
"""``oracle(U)`` for rows ``U`` (n, 6): ``h(U)`` (n,) and, per group, support points (n, 6)."""


@dataclass(frozen=True)
class Bracket:
    """Result of :func:`bracket_min_support`.

    Attributes
    ----------
    lower, upper : float
        Bounds ``lower <= min_{|u|=1} h(u) <= upper``.
    direction : ndarray, shape (6,)
        A unit direction with ``h(direction) = upper``.
    converged : bool
        Whether ``upper - lower <= tol * upper`` was reached within ``max_boxes``.
    n_lps : int
        Number of LPs solved.
    n_points : int
        Points in the final inner model ``X`` (all groups).
    """

    lower: float
    upper: float
    direction: np.ndarray
    converged: bool
    n_lps: int
    n_points: int


class _PolarLP:
    """``P = {u : h_X(u) <= 1}`` kept in one HiGHS model; boxes change bounds and costs."""

    def __init__(self, groups: Sequence[np.ndarray], combine: str) -> None:
        import highspy

        from .programs._highs import INF

        self._inf = INF
        self.combine = combine
        self.n_groups = len(groups) if combine == "sum" else 0
        self.n_var = 6 + self.n_groups
        self.n_points = 0
        self.rows: list[np.ndarray] = []  # the cuts, kept for the fallback solve
        self.highs = highspy.Highs()
        self.highs.setOptionValue("output_flag", False)
        self.highs.setOptionValue("presolve", "off")  # warm starts from the last basis
        lower = np.concatenate([np.full(6, -INF), np.zeros(self.n_groups)])
        upper = np.full(self.n_var, INF)
        self.highs.addCols(
            self.n_var, np.zeros(self.n_var), lower, upper, 0, np.array([], dtype=np.int32),
            np.array([], dtype=np.int32), np.array([]),
        )
        if combine == "sum":  # sum_g s_g <= 1
            idx = np.arange(6, self.n_var, dtype=np.int32)
            self.highs.addRow(-INF, 1.0, len(idx), idx, np.ones(len(idx)))
        for g, pts in enumerate(groups):
            for x in np.asarray(pts, dtype=float).reshape(-1, 6):
                self.add(g, x)

    def add(self, g: int, x: np.ndarray) -> None:
        """Add the cut ``x . u <= 1`` (``x . u <= s_g`` for sums)."""
        row = np.zeros(self.n_var)
        row[:6] = x
        if self.combine == "sum":
            row[6 + g] = -1.0
            idx = np.array([0, 1, 2, 3, 4, 5, 6 + g], dtype=np.int32)
            self.highs.addRow(-self._inf, 0.0, 7, idx, np.append(x, -1.0))
        else:
            idx = np.arange(6, dtype=np.int32)
            self.highs.addRow(-self._inf, 1.0, 6, idx, np.asarray(x, dtype=float))
        self.rows.append(row)
        self.n_points += 1

    def maximize(
        self, cost: np.ndarray, lo: np.ndarray, hi: np.ndarray
    ) -> tuple[float, np.ndarray]:
        """``max cost . u`` over ``P`` within the box; returns (value, u)."""
        import highspy

        cols = np.arange(6, dtype=np.int32)
        self.highs.changeColsBounds(6, cols, lo, hi)
        self.highs.changeColsCost(6, cols, -np.asarray(cost, dtype=float))
        self.highs.run()
        status = self.highs.getModelStatus()
        if status == highspy.HighsModelStatus.kInfeasible:
            return -np.inf, np.zeros(6)
        if status != highspy.HighsModelStatus.kOptimal:
            return self._fresh_solve(cost, lo, hi, self.highs.modelStatusToString(status))
        u = np.asarray(self.highs.getSolution().col_value[:6])
        return float(cost @ u), u

    def _fresh_solve(
        self, cost: np.ndarray, lo: np.ndarray, hi: np.ndarray, why: str
    ) -> tuple[float, np.ndarray]:
        """Solve the same LP from scratch (the kept model's warm start can stall)."""
        from scipy.optimize import linprog

        self.highs.clearSolver()
        A = np.vstack(self.rows)
        b = np.where(np.any(A[:, 6:] != 0, axis=1), 0.0, 1.0)
        c = np.zeros(self.n_var)
        c[:6] = -np.asarray(cost, dtype=float)
        bounds = [(float(a), float(z)) for a, z in zip(lo, hi)] + [(0.0, None)] * self.n_groups
        if self.n_groups:
            A = np.vstack([A, np.concatenate([np.zeros(6), np.ones(self.n_groups)])])
            b = np.append(b, 1.0)
        res = linprog(c, A_ub=A, b_ub=b, bounds=bounds, method="highs")
        if res.status == 2:
            return -np.inf, np.zeros(6)
        if res.status != 0:
            raise SolverError(f"support-bracket LP failed (HiGHS: {why}; then {res.message})")
        u = np.asarray(res.x[:6])
        return float(cost @ u), u


def bracket_min_support(
    groups: Sequence[np.ndarray],
    oracle: Oracle,
    *,
    combine: Literal["max", "sum"] = "max",
    tol: float = 1e-6,
    exact_model: bool = False,
    max_boxes: int = 20000,
) -> Bracket:
    """Bracket ``min_{|u|=1} h(u)`` (see the module docstring).

    Parameters
    ----------
    groups : sequence of ndarray, each (n_g, 6)
        Points of the set (of each summand for ``combine="sum"``): the inner model ``X``.
        Their hull (sum) must contain the origin in its interior.
    oracle : callable
        ``oracle(U) -> (h(U), [support points of each group at U])``.
    combine : {"max", "sum"}
        ``h = max_g h_g`` (one convex hull) or ``h = sum_g max(0, h_g)`` (Minkowski sum).
    tol : float
        Stop when ``upper - lower <= tol * upper``.
    exact_model : bool
        The groups are the whole set (``h = h_X``): never add points.
    max_boxes : int
        Give up after this many box LPs (the bracket stays valid, not converged).
    """
    lp = _PolarLP(groups, combine)
    n_groups = len(groups)
    upper = np.inf
    best_u = np.zeros(6)
    n_lps = 0

    def visit(u: np.ndarray) -> None:
        """Update the upper bound from ``u`` and cut it off when it lies outside ``C°``."""
        nonlocal upper, best_u
        norm = float(np.linalg.norm(u))
        if norm == 0:
            return
        h, points = oracle(u[None, :])
        if h[0] / norm < upper:
            upper, best_u = float(h[0] / norm), u / norm
        if not exact_model and h[0] > 1.0 + 1e-9:
            groups_hit = range(n_groups) if combine == "sum" else (0,)
            for g in groups_hit:
                x = points[g][0]
                if combine == "max" or float(x @ u) > 0:
                    lp.add(g, x)

    big = 1e12
    lo, hi = np.full(6, -big), np.full(6, big)
    box_lo, box_hi = np.empty(6), np.empty(6)
    for k, sign in itertools.product(range(6), (1.0, -1.0)):
        cost = np.zeros(6)
        cost[k] = sign
        value, u = lp.maximize(cost, lo, hi)
        n_lps += 1
        if not np.isfinite(value) or value >= 0.5 * big:
            raise SolverError("the inner model does not contain the origin in its interior")
        if sign > 0:
            box_hi[k] = value
        else:
            box_lo[k] = -value
        visit(u)

    def box_bound(lo: np.ndarray, hi: np.ndarray) -> float:
        nonlocal n_lps
        value, u = lp.maximize(lo + hi, lo, hi)
        n_lps += 1
        visit(u)
        return value - float(lo @ hi)

    heap: list[tuple[float, int, np.ndarray, np.ndarray]] = []
    counter = itertools.count()
    first = box_bound(box_lo, box_hi)
    heapq.heappush(heap, (-first, next(counter), box_lo, box_hi))
    dropped = -np.inf  # largest bound among dropped boxes

    def r2_bound() -> float:
        return max(-heap[0][0] if heap else -np.inf, dropped)

    while heap:
        r2 = r2_bound()
        lower = 1.0 / np.sqrt(r2) if r2 > 0 else np.inf
        if upper - lower <= tol * upper or n_lps >= max_boxes:
            break
        neg_bound, _, lo, hi = heapq.heappop(heap)
        target = (1.0 / upper) ** 2
        if -neg_bound <= target * (1.0 + tol):
            dropped = max(dropped, -neg_bound)
            continue
        k = int(np.argmax(hi - lo))
        mid = 0.5 * (lo[k] + hi[k])
        left_hi, right_lo = hi.copy(), lo.copy()
        left_hi[k] = mid
        right_lo[k] = mid
        for child_lo, child_hi in ((lo, left_hi), (right_lo, hi)):
            bound = min(box_bound(child_lo, child_hi), -neg_bound)
            if bound <= target * (1.0 + tol):
                dropped = max(dropped, bound)
            else:
                heapq.heappush(heap, (-bound, next(counter), child_lo, child_hi))
    r2 = r2_bound()
    lower = min(1.0 / np.sqrt(r2) if r2 > 0 else upper, upper)
    return Bracket(
        lower=float(lower),
        upper=float(upper),
        direction=best_u,
        converged=bool(upper - lower <= tol * upper),
        n_lps=n_lps,
        n_points=lp.n_points,
    )
