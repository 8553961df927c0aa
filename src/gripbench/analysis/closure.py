"""Force closure, linearized or exact: ``gb.force_closure`` and ``gb.force_closure_margin``.

A grasp is force-closure when its contact forces can balance every external wrench. The
linearized test is the paper's (the origin strictly inside the convex hull of the primitive
wrenches, :mod:`gripbench.model.closure`); the exact one solves an SOCP over the exact cones
(:mod:`gripbench.analysis.exact_closure`). Because the polyhedral cones are inscribed, a
linearized yes implies an exact yes.
"""

from __future__ import annotations

from gripbench.errors import InputError
from gripbench.model.closure import checked_closure_tol, linearized_closure_margin
from gripbench.model.grasp import Grasp

__all__ = ["force_closure", "force_closure_margin"]


def force_closure_margin(
    grasp: Grasp, J: int = 10, K: int = 1, exact: bool = False
) -> float:
    """Force-closure margin of a grasp; positive exactly when the grasp is force-closure.

    Parameters
    ----------
    grasp : Grasp
    J, K : int
        Linearization resolution (ignored when ``exact``).
    exact : bool
        Use the exact conic test
        (:func:`~gripbench.analysis.exact_closure.exact_force_closure_margin`)
        instead of the linearized one
        (:func:`~gripbench.model.closure.linearized_closure_margin`).

    Returns
    -------
    float
        Linearized: ``N t*`` of the LP documented in :mod:`gripbench.model.closure` (in
        (-inf, 1]), or ``0.0`` when ``rank W < 6``. Exact: the conic margin documented in
        :mod:`gripbench.analysis.exact_closure`.
    """
    if not isinstance(grasp, Grasp):
        raise InputError(f"force-closure tests need a gripbench.Grasp, got {grasp!r}")
    if exact:
        from gripbench.analysis.exact_closure import exact_force_closure_margin

        return exact_force_closure_margin(grasp)
    return linearized_closure_margin(grasp, J=J, K=K)


def force_closure(
    grasp: Grasp, J: int = 10, K: int = 1, exact: bool = False, tol: float = 1e-9
) -> bool:
    """Whether the grasp is force-closure (linearized at ``(J, K)``, or ``exact``).

    A grasp is force-closure when its contact forces can balance every external wrench;
    the linearized test is the paper's: the origin is an interior point of ``Q``. Because
    the polyhedral cones are inscribed, a linearized yes implies an exact yes.

    ``tol`` is the margin (:func:`force_closure_margin`, at most 1) the grasp must exceed:
    a number in ``[0, 1)``, else :class:`~gripbench.InputError` (a negative one would call
    grasps without the rank force-closure, whose margin is 0).
    """
    tol = checked_closure_tol(tol)
    return force_closure_margin(grasp, J=J, K=K, exact=exact) > tol
