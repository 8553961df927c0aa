"""Exact (conic) force-closure test.

A grasp is force-closure when the contact forces allowed by the exact cones ``C_i`` can
balance every external wrench, i.e. ``G(C) = R^6`` with ``C = C_1 x ... x C_m``. For a
convex cone this holds exactly when

1. the transmitted directions span the wrench space: ``rank(G E) = 6``, where the columns
   of ``G E`` are the wrenches of the components each contact can transmit (the normal
   for a frictionless contact, plus the two tangents for friction, plus the spin moment
   for a soft finger with ``mu_s > 0``), and
2. some forces in the relative interior of the cones balance to zero: ``G f = 0``.

(The relative interior of ``G(C)`` is ``G`` of the relative interior of ``C``; with full
rank it is the interior, and a convex cone with the origin in its interior is all of
``R^6``.) Condition 2 is measured by the SOCP

    maximize t   subject to   G f = 0,   sum_i f_n,i = 1,   f_i - t e_n in C_i  (every i)

with ``e_n = [1, 0, 0, 0]``: every contact force stays inside its cone by at least ``t``
along its normal (``f_i - t e_n in C_i`` with ``t > 0`` is the same as ``f_i`` in the
relative interior of ``C_i``, because ``e_n`` is). Since ``t <= f_n,i`` for every contact,
``t <= 1/m``.

Margin. :func:`exact_force_closure_margin` returns ``m t*`` in ``(-inf, 1]``: positive
exactly when the grasp is force-closure; ``1`` exactly when the equal-share forces
``f_i = e_n / m`` balance; ``0.0`` when the rank condition fails; ``-inf`` when no forces
with total normal force 1 balance at all, even ignoring the cones (``t`` may be negative,
and a cone shifted by a low enough ``t`` admits any force, for a frictionless contact even
a pulling one).

Units. The margin is a fraction of the total normal force, so it does not depend on the
force unit; ``G f = 0`` is unchanged by scaling its rows, so it does not depend on the
length unit either (provided ``mu_s``, a length, is given in the same unit as the
positions), nor on the object frame (a rigid motion of all contacts).

Relation to the linearized test. The polyhedral cones are inscribed in the exact ones and
span the same directions, so a linearized yes implies an exact yes. Quantitatively, each
contact's edges sum to ``l_i e_n`` (the rings of eq. (9) are symmetric), so the linearized
optimum ``lambda >= t_lin`` gives a feasible point of the SOCP with ``t = t_lin min_i l_i``:
the exact margin is at least ``(m min_i l_i / N)`` times the linearized margin ``N t_lin``
(at least the linearized margin itself when all contacts have the same number of edges).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from gripbench.errors import SolverError
from gripbench.model.grasp import Grasp
from gripbench.model.wrenches import row_normalized, wrench_rank
from gripbench.programs.socp.cone_blocks import build_socp_model

__all__ = ["exact_force_closure_margin", "transmitted_wrenches"]


def transmitted_wrenches(grasp: Grasp) -> np.ndarray:
    """Return the wrenches (6, n) of the force components the contacts can transmit (``G E``)."""
    return np.asarray(build_socp_model(grasp).equilibrium)


def exact_force_closure_margin(grasp: Grasp) -> float:
    """Exact conic force-closure margin; positive exactly when the grasp is force-closure.

    Parameters
    ----------
    grasp : Grasp

    Returns
    -------
    float
        ``m t*`` from the SOCP in the module docstring, in ``(-inf, 1]``; ``0.0`` when the
        transmitted directions have rank below 6; ``-inf`` when the SOCP is infeasible
        (no ``f`` at all with ``G f = 0`` and total normal force 1).

    Raises
    ------
    SolverError
        If Clarabel stops without solving the SOCP or proving it infeasible.
    """
    model = build_socp_model(grasp)
    GE = np.asarray(model.equilibrium)
    if wrench_rank(GE) < 6:
        return 0.0
    # Clarabel is loaded on first use (``import gripbench`` loads no solver).
    import clarabel

    from gripbench.programs.socp.clarabel_data import clarabel_cones, clarabel_settings

    n = model.n_vars
    # variables [x (n), t]; cones: G E x = 0 (6), sum f_n = 1 (1), D x + t d in K
    D, kinds = model.stacked_cones()
    d = model.shift_column()
    A_eq = np.zeros((7, n + 1))
    A_eq[:6, :n] = row_normalized(GE)
    A_eq[6, model.normal_index] = 1.0
    A_cone = sp.hstack([D, sp.csr_matrix(d[:, None])])
    A = sp.vstack([sp.csr_matrix(A_eq), -A_cone], format="csc")
    b = np.zeros(A.shape[0])
    b[6] = 1.0
    q = np.zeros(n + 1)
    q[-1] = -1.0
    settings = clarabel_settings({"presolve_enable": True})
    try:
        solver = clarabel.DefaultSolver(
            sp.csc_matrix((n + 1, n + 1)), q, A, b, clarabel_cones([("zero", 7), *kinds]),
            settings,
        )
        result = solver.solve()
    except Exception as exc:
        raise SolverError(f"exact force-closure SOCP failed: {exc}") from exc
    status = str(result.status)
    if status == "PrimalInfeasible":
        return -np.inf
    if status != "Solved":
        raise SolverError(f"exact force-closure SOCP stopped with Clarabel status {status}")
    return float(grasp.m * result.x[-1])
