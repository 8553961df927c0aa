"""The box LPs of the support bracket, each with a bound certified by weak duality.

:func:`.support_bracket.bracket_min_support` bounds ``max |u|^2`` over the polar
body ``P = {u : x . u <= 1, x in X}`` with one LP per box ``lo <= u <= hi``. Its lower bound
on epsilon is only as good as those LP values: an LP stopped at HiGHS's tolerances, or
solved on badly scaled data, returns a value *below* its true maximum, and the bracket
then claims a lower bound above the true epsilon (the README flask at
``torque_scale=1e-7``: lower = upper = 0.018410, while a direction has support 0.017845).

So :class:`PolarBoxLP` returns, for each LP, an upper bound that holds whatever the
solver's accuracy: for ``max c . u`` over ``A z <= b`` (rows ``x . u <= 1``, and for sums
``x . u <= s_g``, ``sum_g s_g <= 1``) and the box ``l <= z <= h``, any multipliers
``y >= 0`` give

    max c . z  <=  y . b + sum_j max(r_j l_j, r_j h_j),     r = c - A^T y,

(weak duality; the box terms take whatever sign ``r`` has). HiGHS's row duals, clipped to
``y >= 0``, are the multipliers; the bound is evaluated in floating point from the stored
rows, so it is as exact as those sums.

Scaling. The variables are scaled, ``u_j = d_j v_j`` with ``d_j = 1 / max_x |x_j|`` over the
first points, so that every column of the LP has entries of size 1, and each cost is scaled
to unit norm in them (its bound scaled back): at ``torque_scale`` 1e-10 or 3e5 the scaled
torques are 1e10 times the forces (or 1e-5), beyond what HiGHS's own scaling evens out, and
its solves failed ("Solve error"); a cost of 1e-9 in the scaled variables is below HiGHS's
absolute dual tolerance, and its multipliers were then no certificate at all.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from gripbench.errors import SolverError

__all__ = ["PolarBoxLP"]


class PolarBoxLP:
    """``P = {u : h_X(u) <= 1}`` kept in one HiGHS model; boxes change bounds and costs.

    Parameters
    ----------
    groups : sequence of ndarray, each (n_g, 6)
        The first points of ``X`` (of each summand for ``combine="sum"``).
    combine : {"max", "sum"}
        One polytope (``x . u <= 1``) or a Minkowski sum (``x . u <= s_g``,
        ``sum_g s_g <= 1``).
    """

    def __init__(self, groups: Sequence[np.ndarray], combine: str) -> None:
        import highspy

        INF = highspy.kHighsInf
        self._inf = INF
        self.combine = combine
        self.n_groups = len(groups) if combine == "sum" else 0
        self.n_var = 6 + self.n_groups
        self.n_points = 0
        stacked = np.vstack([np.asarray(g, dtype=float).reshape(-1, 6) for g in groups])
        extent = np.abs(stacked).max(axis=0) if len(stacked) else np.ones(6)
        self.d = 1.0 / np.where(extent > 0, extent, 1.0)  # u = d * v
        self._A = np.empty((64, self.n_var))  # scaled rows in HiGHS's order (grown by doubling)
        self._b = np.empty(64)
        self._n_rows = 0
        self.highs = highspy.Highs()
        self.highs.setOptionValue("output_flag", False)
        self.highs.setOptionValue("presolve", "off")  # warm starts from the last basis
        lower = np.concatenate([np.full(6, -INF), np.zeros(self.n_groups)])
        upper = np.concatenate([np.full(6, INF), np.ones(self.n_groups)])  # s_g <= 1: implied
        self.highs.addCols(
            self.n_var, np.zeros(self.n_var), lower, upper, 0, np.array([], dtype=np.int32),
            np.array([], dtype=np.int32), np.array([]),
        )
        if combine == "sum":  # sum_g s_g <= 1
            idx = np.arange(6, self.n_var, dtype=np.int32)
            self.highs.addRow(-INF, 1.0, len(idx), idx, np.ones(len(idx)))
            self._keep(np.concatenate([np.zeros(6), np.ones(self.n_groups)]), 1.0)
        for g, pts in enumerate(groups):
            for x in np.asarray(pts, dtype=float).reshape(-1, 6):
                self.add(g, x)

    def _keep(self, row: np.ndarray, b: float) -> None:
        if self._n_rows == len(self._b):
            self._A = np.vstack([self._A, np.empty_like(self._A)])
            self._b = np.concatenate([self._b, np.empty_like(self._b)])
        self._A[self._n_rows] = row
        self._b[self._n_rows] = b
        self._n_rows += 1

    def add(self, g: int, x: np.ndarray) -> None:
        """Add the cut ``x . u <= 1`` (``x . u <= s_g`` for sums)."""
        xs = np.asarray(x, dtype=float) * self.d
        row = np.zeros(self.n_var)
        row[:6] = xs
        if self.combine == "sum":
            row[6 + g] = -1.0
            idx = np.array([0, 1, 2, 3, 4, 5, 6 + g], dtype=np.int32)
            self.highs.addRow(-self._inf, 0.0, 7, idx, np.append(xs, -1.0))
            self._keep(row, 0.0)
        else:
            idx = np.arange(6, dtype=np.int32)
            self.highs.addRow(-self._inf, 1.0, 6, idx, xs)
            self._keep(row, 1.0)
        self.n_points += 1

    def _matrix(self) -> tuple[np.ndarray, np.ndarray]:
        return self._A[: self._n_rows], self._b[: self._n_rows]

    def _bounds(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Scaled column bounds (all variables) of the box ``lo <= u <= hi``."""
        return (np.concatenate([lo / self.d, np.zeros(self.n_groups)]),
                np.concatenate([hi / self.d, np.ones(self.n_groups)]))

    def certified_bound(self, cost: np.ndarray, y: np.ndarray, lo: np.ndarray,
                        hi: np.ndarray) -> float:
        """Weak-duality upper bound on ``max cost . u`` over ``P`` in the box, from ``y``.

        ``y`` are multipliers of the rows (any sign given; clipped to ``y >= 0``).
        """
        A, b = self._matrix()
        y = np.maximum(np.asarray(y, dtype=float), 0.0)
        c = np.concatenate([np.asarray(cost, dtype=float) * self.d, np.zeros(self.n_groups)])
        r = c - A.T @ y
        low, high = self._bounds(lo, hi)
        with np.errstate(invalid="ignore"):  # 0 * inf: a zero reduced cost on a free side
            box = np.where(r > 0, r * high, np.where(r < 0, r * low, 0.0))
        return float(y @ b + np.sum(box))

    def maximize(
        self, cost: np.ndarray, lo: np.ndarray, hi: np.ndarray
    ) -> tuple[float, np.ndarray]:
        """``max cost . u`` over ``P`` within the box: a certified upper bound and a point u.

        The bound is ``-inf`` when HiGHS finds the box empty (no point of ``P`` in it).
        """
        import highspy

        cost = np.asarray(cost, dtype=float)
        size = float(np.linalg.norm(cost * self.d))
        if size == 0:
            return 0.0, np.zeros(6)
        cost = cost / size  # a unit cost in the scaled variables: see the module docstring
        cols = np.arange(6, dtype=np.int32)
        low, high = self._bounds(lo, hi)
        self.highs.changeColsBounds(6, cols, low[:6], high[:6])
        self.highs.changeColsCost(6, cols, -cost * self.d)
        self.highs.run()
        status = self.highs.getModelStatus()
        if status == highspy.HighsModelStatus.kInfeasible:
            return -np.inf, np.zeros(6)
        if status != highspy.HighsModelStatus.kOptimal:
            value, u = self._fresh_solve(cost, lo, hi, self.highs.modelStatusToString(status))
            return value * size, u
        solution = self.highs.getSolution()
        z = np.asarray(solution.col_value)
        y = -np.asarray(solution.row_dual)  # HiGHS: row duals <= 0 on "<=" rows (minimizing)
        return self.best_bound(cost, z, y, lo, hi) * size, z[:6] * self.d

    def best_bound(self, cost: np.ndarray, z: np.ndarray, y: np.ndarray, lo: np.ndarray,
                   hi: np.ndarray) -> float:
        """Return the smaller bound: from the solver's multipliers or from polished ones.

        Polished: non-negative least squares (``scipy.optimize.nnls``) for multipliers of
        the rows active at the solver's point ``z`` that make the reduced costs zero. The
        solver's own multipliers are only as dual feasible as its tolerances (and its
        internal scaling) make them; a bound multiplies their error by the box's width.
        """
        from scipy.optimize import nnls

        bound = self.certified_bound(cost, y, lo, hi)
        A, b = self._matrix()
        c_full = np.concatenate([np.asarray(cost, dtype=float) * self.d,
                                 np.zeros(self.n_groups)])
        value = float(c_full @ z)
        if bound - value <= 1e-12 * max(abs(value), 1e-300):
            return bound  # the solver's multipliers certify its value: nothing to polish
        slack = b - A @ z
        active = np.flatnonzero((slack <= 1e-7 * (1.0 + np.abs(b))) | (y > 0))
        if active.size:
            try:
                coef, _ = nnls(A[active].T, c_full, maxiter=50 * active.size)
            except RuntimeError:  # no convergence: keep the solver's multipliers
                return bound
            polished = np.zeros(len(b))
            polished[active] = coef
            bound = min(bound, self.certified_bound(cost, polished, lo, hi))
        return bound

    def _fresh_solve(
        self, cost: np.ndarray, lo: np.ndarray, hi: np.ndarray, why: str
    ) -> tuple[float, np.ndarray]:
        """Solve the same LP from scratch (the kept model's warm start can stall)."""
        from scipy.optimize import linprog

        self.highs.clearSolver()
        A, b = self._matrix()
        c = np.zeros(self.n_var)
        c[:6] = -np.asarray(cost, dtype=float) * self.d
        low, high = self._bounds(lo, hi)
        res = linprog(c, A_ub=A, b_ub=b, bounds=list(zip(low, high)), method="highs")
        if res.status == 2:
            return -np.inf, np.zeros(6)
        if res.status != 0:
            raise SolverError(f"support-bracket LP failed (HiGHS: {why}; then {res.message})")
        y = -np.asarray(res.ineqlin.marginals)  # scipy: marginals <= 0 on A_ub rows
        z = np.asarray(res.x)
        return self.best_bound(cost, z, y, lo, hi), z[:6] * self.d
