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

Certified LP bounds. Every box LP's value is a weak-duality bound computed from HiGHS's
multipliers (:class:`~.polar_box_lp.PolarBoxLP`), not HiGHS's objective,
so a solve stopped at its tolerances cannot make the lower bound too high; the LPs run on
variables scaled to columns of size 1. The bounds are as exact as those floating-point sums
and the cut points the oracle returns.
"""

from __future__ import annotations

import heapq
import itertools
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from gripbench.analysis.polar_box_lp import PolarBoxLP
from gripbench.errors import SolverError

__all__ = ["STOPS", "Bracket", "Oracle", "Progress", "bracket_min_support"]

Oracle = Callable[[np.ndarray], tuple[np.ndarray, list[np.ndarray]]]
"""``oracle(U)`` for rows ``U`` (n, 6): ``h(U)`` (n,) and, per group, support points (n, 6)."""

Progress = Callable[[int, float, float], None]
"""``progress(n_lps, lower, upper)``, called after every LP of the branch and bound."""

STOPS = ("converged", "max_boxes", "time_limit")
"""Why a bracket stopped (:attr:`Bracket.stop`): ``tol`` reached, or one of the bounds."""

_BOX = 1e6
"""Half-width of the first box in the LP's scaled variables (:class:`PolarBoxLP`): a polar body
reaching half of it means the origin is (numerically) on the boundary of the set."""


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
        Whether ``upper - lower <= tol * upper`` was reached within the bounds.
    n_lps : int
        Number of LPs solved.
    n_points : int
        Points in the final inner model ``X`` (all groups).
    stop : str
        One of :data:`STOPS`: ``"converged"``, or the bound it stopped at.
    seconds : float
        Wall time of the bracket.
    """

    lower: float
    upper: float
    direction: np.ndarray
    converged: bool
    n_lps: int
    n_points: int
    stop: str = "converged"
    seconds: float = 0.0


def bracket_min_support(
    groups: Sequence[np.ndarray],
    oracle: Oracle,
    *,
    combine: Literal["max", "sum"] = "max",
    tol: float = 1e-6,
    exact_model: bool = False,
    max_boxes: int = 20000,
    time_limit: float | None = None,
    progress: Progress | None = None,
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
    time_limit : float, optional
        Give up after this many seconds (checked between LPs; valid, not converged).
    progress : callable, optional
        Called as ``progress(n_lps, lower, upper)`` after every LP of the branch and bound.
    """
    started = time.perf_counter()
    lp = PolarBoxLP(groups, combine)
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

    lo, hi = -_BOX * lp.d, _BOX * lp.d  # u = d v: the box +-_BOX in scaled variables
    box_lo, box_hi = np.empty(6), np.empty(6)
    for k, sign in itertools.product(range(6), (1.0, -1.0)):
        cost = np.zeros(6)
        cost[k] = sign
        value, u = lp.maximize(cost, lo, hi)
        n_lps += 1
        if not np.isfinite(value) or value >= 0.5 * hi[k]:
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

    stop = "converged"
    while heap:
        r2 = r2_bound()
        lower = 1.0 / np.sqrt(r2) if r2 > 0 else np.inf
        if progress is not None:
            progress(n_lps, min(lower, upper), upper)
        if upper - lower <= tol * upper:
            break
        if n_lps >= max_boxes:
            stop = "max_boxes"
            break
        if time_limit is not None and time.perf_counter() - started >= time_limit:
            stop = "time_limit"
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
    converged = bool(upper - lower <= tol * upper)
    return Bracket(
        lower=float(lower),
        upper=float(upper),
        direction=best_u,
        converged=converged,
        n_lps=n_lps,
        n_points=lp.n_points,
        stop="converged" if converged else stop,
        seconds=time.perf_counter() - started,
    )
