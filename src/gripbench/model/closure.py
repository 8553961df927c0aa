"""The linearized force-closure test: the origin strictly inside ``conv W``.

The origin is an interior point of ``Q = conv(W)`` (eq. 16) exactly when
``rank W = 6`` and the origin is a strictly positive combination of all the columns. The
margin is the optimum of the LP

    maximize t   subject to   W lambda = 0,  1^T lambda = 1,  lambda >= t

scaled by the number of primitive wrenches ``N`` so that it lies in (-inf, 1]: 1 means the
uniform combination balances, ``> 0`` means force closure (with rank 6). The equality
``W lambda = 0`` is unchanged by scaling the rows of ``W``, so the verdict and the margin do
not depend on the units (mm or m, N or kN).

The public tests ``gb.force_closure`` and ``gb.force_closure_margin``, which also run the
exact conic test, are in :mod:`gripbench.analysis.closure` (the exact test solves an SOCP,
a program of :mod:`gripbench.programs`, a layer above the model).
"""

from __future__ import annotations

import numpy as np

from gripbench.errors import InputError, NotForceClosureError, SolverError
from gripbench.model.grasp import Grasp
from gripbench.model.wrenches import row_normalized, wrench_rank
from gripbench.validation import as_scalar

__all__ = ["checked_closure_tol", "linearized_closure_margin", "require_force_closure",
           "wrench_rank"]


def linearized_closure_margin(grasp: Grasp, J: int = 10, K: int = 1) -> float:
    """Linearized force-closure margin; positive exactly when the linearized grasp is closed.

    Parameters
    ----------
    grasp : Grasp
    J, K : int
        Linearization resolution.

    Returns
    -------
    float
        ``N t*`` from the LP above (in (-inf, 1]), ``0.0`` when ``rank W < 6``, ``-inf``
        when the origin is not even in ``conv W``.

    Raises
    ------
    InputError
        When ``grasp`` is not a :class:`~gripbench.Grasp`.
    SolverError
        When HiGHS neither solves the LP nor proves it infeasible.
    """
    if not isinstance(grasp, Grasp):
        raise InputError(f"force-closure tests need a gripbench.Grasp, got {grasp!r}")
    from scipy.optimize import linprog  # scipy.optimize is slow to import; load on use

    W = grasp.primitive_wrenches(J, K)
    n_prim = W.shape[1]
    if wrench_rank(W) < 6:
        return 0.0
    # Substitute lambda = t + mu (mu >= 0, t >= 0): the bounds lambda >= t, lambda >= 0
    # become plain variable bounds, so the LP has 7 rows whatever N (a dense N x N block
    # of inequalities took tens of seconds at N ~ 2500). Variables x = [mu (N), t].
    Wn = row_normalized(W)
    c = np.zeros(n_prim + 1)
    c[-1] = -1.0
    A_eq = np.zeros((7, n_prim + 1))
    A_eq[:6, :n_prim] = Wn
    A_eq[:6, -1] = Wn.sum(axis=1)
    A_eq[6, :n_prim] = 1.0
    A_eq[6, -1] = n_prim
    b_eq = np.zeros(7)
    b_eq[6] = 1.0
    res = linprog(c, A_eq=A_eq, b_eq=b_eq, bounds=(0, None), method="highs")
    if res.status == 2:  # infeasible: origin not even in conv(W)
        return -np.inf
    if res.status != 0:
        raise SolverError(f"force-closure LP failed: {res.message}")
    return float(n_prim * res.x[-1])


def checked_closure_tol(tol: object) -> float:
    """Return the force-closure ``tol`` as a float in ``[0, 1)``.

    Parameters
    ----------
    tol : object
        The margin a grasp must exceed to count as force-closure.

    Returns
    -------
    float

    Raises
    ------
    InputError
        When ``tol`` is not a number in ``[0, 1)`` (a negative one would call grasps
        without the rank force-closure, whose margin is 0).
    """
    value = as_scalar(tol, "force_closure tol", lower=0.0, strict=False)
    if value >= 1.0:
        raise InputError(f"force_closure tol must be < 1 (the margin is at most 1), got {tol!r}")
    return value


def require_force_closure(grasp: Grasp, J: int, K: int, who: str, instead: str) -> float:
    """Raise :class:`NotForceClosureError` unless the grasp is linearized force-closure.

    ``who`` names what needs it (in the message), ``instead`` what to use otherwise.
    Returns the margin.
    """
    margin = linearized_closure_margin(grasp, J=J, K=K)
    if margin <= 0:
        raise NotForceClosureError(
            f"the grasp is not force-closure under the (J={J}, K={K}) linearization "
            f"(margin {margin:.3g}); {who} needs one. {instead}"
        )
    return margin
