"""The norm2 QP over the linearized cones, described once for both QP backends.

    minimize   sum_i ||S f_i||^2
    subject to W lambda = -w_ext,   f = E lambda,   lambda >= 0

with ``E`` the edge matrix of the linearization (eq. 11) and ``S = diag(1, 1, 1,
1 / spin_scale)`` per contact. The forces are variables of their own, ``z = [lambda, f]``:
the objective is then the diagonal ``1/2 z^T P z`` with ``P = diag(0, 2 S^2)``, which an
ADMM solver such as OSQP converges on several times faster than on the equivalent dense
``2 (S E)^T (S E)`` over ``lambda`` alone (measured on the flask at J = 16, K = 4). ``P``
is positive semidefinite, not definite (the optimal forces are unique, the coefficients
need not be), so solvers that demand a positive definite ``P`` fail on it.

The equality is conditioned in two exact steps: torques are taken about the contacts'
centroid ``c`` instead of the object origin (both sides mapped by ``[F; T] -> [F; T - c x
F]``, which is invertible), then the rows are scaled to unit norm (forces in N and torques
in N mm weigh alike in the solvers' residuals). Without the first step an object origin far
from the contacts makes the torque rows nearly ``c x`` the force rows, and OSQP declares
feasible problems primal infeasible. Only the right-hand side changes from wrench to wrench.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..grasp import Grasp, Linearization
from ..objectives import force_weights
from ..solution import Status
from .base import RawResult

__all__ = ["LinearizedQP", "centroid_shift", "linearized_norm2_qp", "unreachable_result"]


def centroid_shift(grasp: Grasp) -> np.ndarray:
    """Return the 6 x 6 map ``[F; T] -> [F; T - c x F]``: torques about the contacts' centroid."""
    c = np.mean([contact.position for contact in grasp.contacts], axis=0)
    skew = np.array([[0.0, -c[2], c[1]], [c[2], 0.0, -c[0]], [-c[1], c[0], 0.0]])
    shift = np.eye(6)
    shift[3:, :3] = -skew
    return shift


ZERO_ROW = 1e-12
"""An equilibrium row (after the centroid shift) below this relative norm is all zero."""


@dataclass(frozen=True, eq=False)
class LinearizedQP:
    """``min 1/2 z^T P z  s.t.  A z = b(w_ext), z >= lb`` over ``z = [lambda, f]``.

    Attributes
    ----------
    P : scipy.sparse.csc_matrix, shape (n, n)
    A : scipy.sparse.csc_matrix, shape (r + 4 m, n)
        The ``r`` reachable scaled equilibrium rows ``[W / ||W_r||, 0]`` over the link rows
        ``[E, -I]``.
    lb : ndarray, shape (n,)
        ``0`` for the coefficients, ``-inf`` for the forces.
    rows : ndarray of int, shape (r,)
        The equilibrium rows some primitive wrench reaches (a planar frictionless grasp's
        torques about its centroid are reached by none: those rows are ``0 = b``, kept out
        of the solver, whose residual of an all-zero row would be the round-off of ``b``).
    row_scale : ndarray, shape (r,)
        ``1 / ||(shift W)_r||`` of the kept rows.
    n_coefficients : int
        ``N``: ``z[:N]`` is ``lambda``.
    shift : ndarray, shape (6, 6)
    length_scale : float
        The grasp's length scale (torques of a normalized wrench are up to it).
    """

    P: sp.csc_matrix
    A: sp.csc_matrix
    lb: np.ndarray
    rows: np.ndarray
    row_scale: np.ndarray
    n_coefficients: int
    shift: np.ndarray
    length_scale: float = 1.0

    @property
    def n(self) -> int:
        """Number of variables ``N + 4 m``."""
        return self.P.shape[0]

    @property
    def n_equilibrium(self) -> int:
        """Number of equilibrium rows given to the solver (the first rows of ``A``)."""
        return len(self.rows)

    def equilibrium_rhs(self, w_ext: np.ndarray) -> np.ndarray:
        """Return the right-hand side of the kept equilibrium rows for ``w_ext``."""
        b = -(self.shift @ np.asarray(w_ext, dtype=float))
        return b[self.rows] * self.row_scale

    def rhs(self, w_ext: np.ndarray) -> np.ndarray:
        """Right-hand side ``b`` of ``A z = b`` for ``w_ext``."""
        b = np.zeros(self.A.shape[0])
        b[: self.n_equilibrium] = self.equilibrium_rhs(w_ext)
        return b

    def unreachable(self, w_ext: np.ndarray) -> bool:
        """Tell whether ``w_ext`` has a component in a row no primitive wrench reaches."""
        if len(self.rows) == 6:
            return False
        b = self.shift @ np.asarray(w_ext, dtype=float)
        dropped = np.setdiff1d(np.arange(6), self.rows)
        return bool(np.abs(b[dropped]).max() > ZERO_ROW * max(np.abs(b).max(),
                                                              self.length_scale))


def unreachable_result() -> RawResult:
    """Return the answer for a wrench with a component no contact force can produce."""
    return RawResult(
        Status.UNBALANCEABLE, "unreachable",
        message="the wrench has a component that no contact force can produce",
    )


def linearized_norm2_qp(
    lin: Linearization,
    spin_scale: float = 1.0,
    shift: np.ndarray | None = None,
    length_scale: float = 1.0,
) -> LinearizedQP:
    """Build the norm2 QP of a linearization.

    Parameters
    ----------
    lin : Linearization
    spin_scale : float
        Length dividing the spin moment.
    shift : ndarray (6, 6), optional
        The invertible map applied to both sides of the equilibrium
        (:func:`centroid_shift`); identity by default.
    length_scale : float
        The grasp's length scale (:attr:`CompiledProblem.length_scale`).

    Returns
    -------
    LinearizedQP
    """
    n_coef = lin.n_primitives
    n_force = 4 * len(lin.edges)
    weights = np.tile(force_weights(spin_scale), len(lin.edges))
    P = sp.diags(np.r_[np.zeros(n_coef), 2.0 * weights**2], format="csc")
    shift = np.eye(6) if shift is None else np.asarray(shift, dtype=float)
    W = shift @ lin.W
    scale = np.linalg.norm(W, axis=1)
    rows = np.flatnonzero(scale > ZERO_ROW * scale.max())
    row_scale = 1.0 / scale[rows]
    A = sp.vstack(
        [
            sp.hstack([sp.csr_matrix(W[rows] * row_scale[:, None]),
                       sp.csr_matrix((len(rows), n_force))]),
            sp.hstack([sp.csr_matrix(lin.edge_matrix), -sp.identity(n_force)]),
        ],
        format="csc",
    )
    lb = np.r_[np.zeros(n_coef), np.full(n_force, -np.inf)]
    return LinearizedQP(P, A, lb, rows, row_scale, n_coef, shift, length_scale)
