"""The objective of the exact (conic) formulation, for both SOCP backends.

Given the cone model of :mod:`.cone_blocks` (variables ``x``, forces ``f = E x``), each
objective of :mod:`gripbench.programs.objectives` becomes ``min 1/2 x'^T P x' + q^T x'`` over
``x' = [x, extra]`` plus, possibly, extra nonnegative cone rows:

==============  ============================  ===========================================
objective       variables ``x'``              objective and extra rows
==============  ============================  ===========================================
sum_normal      ``x``                         ``q`` = 1 on every ``f_n``; ``P = 0``
max_normal      ``[x, t]``                    ``q`` = 1 on ``t``; rows ``t - f_n,i >= 0``
norm2           ``x``                         ``P = 2 (S E)^T (S E)``, ``q = 0``
==============  ============================  ===========================================

with ``S = diag(1, 1, 1, 1 / spin_scale)`` per contact, so that ``x^T P x / 2`` is
``sum_i ||S f_i||^2``. With ``P != 0`` the problem is a conic QP (Clarabel takes it as is).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from gripbench.programs.objectives import force_weights
from gripbench.programs.socp.cone_blocks import SOCPModel

__all__ = ["ExactObjective", "exact_objective"]


@dataclass(frozen=True, eq=False)
class ExactObjective:
    """One objective written over the widened variables ``x' = [x, extra]``.

    Attributes
    ----------
    n_vars : int
        Length of ``x'`` (the model's variables plus ``n_extra``).
    n_extra : int
        Extra variables appended after the model's (``t`` for ``max_normal``).
    P : scipy.sparse.csc_matrix, shape (n_vars, n_vars)
        Quadratic term of ``1/2 x'^T P x'`` (zero for the linear objectives).
    q : ndarray, shape (n_vars,)
    weighted_forces : scipy.sparse.csr_matrix, shape (4 m, n_vars)
        ``S E`` widened: ``||weighted_forces @ x'||^2`` is the ``norm2`` objective.
    extra_rows : scipy.sparse.csr_matrix, shape (r, n_vars)
        Rows that must be ``>= 0`` (``r = 0`` unless ``max_normal``).
    """

    n_vars: int
    n_extra: int
    P: sp.csc_matrix
    q: np.ndarray
    weighted_forces: sp.csr_matrix
    extra_rows: sp.csr_matrix

    @property
    def quadratic(self) -> bool:
        """Whether the objective has a quadratic term."""
        return self.P.nnz > 0

    def widen(self, D: sp.spmatrix) -> sp.csr_matrix:
        """``D`` (rows, model variables) with zero columns for the extra variables."""
        return sp.hstack([sp.csr_matrix(D), sp.csr_matrix((D.shape[0], self.n_extra))],
                         format="csr")


def exact_objective(model: SOCPModel, objective: str, spin_scale: float = 1.0) -> ExactObjective:
    """Write ``objective`` over the variables of ``model``.

    Parameters
    ----------
    model : SOCPModel
    objective : {"sum_normal", "max_normal", "norm2"}
    spin_scale : float
        Length dividing the spin moment in ``norm2``.

    Returns
    -------
    ExactObjective
    """
    n = model.n_vars
    m = len(model.normal_index)
    n_extra = 1 if objective == "max_normal" else 0
    total = n + n_extra
    weights = sp.diags(np.tile(force_weights(spin_scale), m))
    weighted = sp.hstack(
        [weights @ model.force_map, sp.csr_matrix((4 * m, n_extra))], format="csr"
    )
    P = sp.csc_matrix((total, total))
    q = np.zeros(total)
    rows = sp.csr_matrix((0, total))
    if objective == "sum_normal":
        q[:n] = model.cost
    elif objective == "max_normal":
        q[n] = 1.0
        pick = sp.csr_matrix((np.ones(m), (np.arange(m), model.normal_index)), shape=(m, total))
        rows = sp.csr_matrix(
            sp.csr_matrix((np.ones(m), (np.arange(m), np.full(m, n))), shape=(m, total)) - pick
        )
    elif objective == "norm2":
        P = sp.csc_matrix(2.0 * (weighted.T @ weighted))
    else:  # pragma: no cover - callers validate with require_objective first
        raise ValueError(objective)
    return ExactObjective(total, n_extra, P, q, weighted, rows)
