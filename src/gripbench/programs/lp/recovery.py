"""Recovering edge coefficients from the polar LP's supporting face (the paper's step 3-4).

Given the optimal ``u_b`` of the polar LP (24), the supporting face is the set of primitive
wrenches with ``u_b^T w_ij >= 1 - tol`` (an interior-point or inexact vertex never hits 1
exactly). Then ``lambda_1 >= 0`` with ``W_1 lambda_1 = -w_ext`` is wanted:

* ``pinv``: the paper's ``lambda_1 = -pinv(W_1) w_ext`` (eq. 20). It is the minimum-norm
  solution, which is non-negative only when the face is simplicial (at most six linearly
  independent primitive wrenches); symmetric grasps give faces with more, and then it
  returns negative coefficients.
* ``nnls``: ``min ||W_1 lambda_1 + w_ext||`` with ``lambda_1 >= 0`` (scipy's NNLS), which is
  exact whenever ``-w_ext`` lies in the cone of the face, however many wrenches it holds.
  Rows are scaled to unit norm first so that N and N*mm weigh alike.

Any non-negative combination on the face is optimal: ``1^T lambda = u_b^T W_1 lambda =
-u_b^T w_ext = p(-w_ext)``.

An empty face (the zero wrench, or a cost below the LP solver's tolerances, for which the
polar optimum is ``u = 0``) gives ``lambda = 0``; the verification then decides whether zero
forces balance ``w_ext``. Neither NNLS nor the pseudo-inverse is called on a matrix with no
columns (scipy's NNLS aborts the interpreter on one).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import nnls

__all__ = ["active_face", "recover_nnls", "recover_pinv"]


def active_face(W: np.ndarray, u: np.ndarray, tol: float) -> np.ndarray:
    """Return the indices of the primitive wrenches on the supporting hyperplane ``u^T w = 1``."""
    return np.flatnonzero(W.T @ u >= 1.0 - tol)


def recover_pinv(W: np.ndarray, face: np.ndarray, w_ext: np.ndarray) -> np.ndarray:
    """Recover by the paper's eq. (20): ``lambda_1 = -pinv(W_1) w_ext``, ``lambda_2 = 0``."""
    lam = np.zeros(W.shape[1])
    if face.size:
        lam[face] = -np.linalg.pinv(W[:, face]) @ w_ext
    return lam


def recover_nnls(W: np.ndarray, face: np.ndarray, w_ext: np.ndarray) -> np.ndarray:
    """Non-negative least squares on the face: ``min ||W_1 lam + w_ext||, lam >= 0``."""
    lam = np.zeros(W.shape[1])
    if face.size == 0 or not np.any(w_ext):
        return lam
    W1 = W[:, face]
    row_scale = np.linalg.norm(W1, axis=1)
    row_scale[row_scale == 0] = 1.0
    lam[face], _ = nnls(W1 / row_scale[:, None], -w_ext / row_scale)
    return lam
