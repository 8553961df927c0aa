"""Wrench-matrix helpers: rank, row scaling and the torque-centre scaling.

The rank and the row scaling are shared by the linearized and the exact force-closure tests;
the torque-centre scaling by the quality metrics and their gradient.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gripbench.errors import InputError
from gripbench.validation import as_finite_array, as_scalar

__all__ = ["RANK_TOL", "row_normalized", "wrench_rank", "wrench_scaling"]

RANK_TOL = 1e-9
"""Relative singular-value threshold of :func:`wrench_rank`."""


def row_normalized(W: np.ndarray) -> np.ndarray:
    """Scale each row of ``W`` to unit Euclidean norm (zero rows stay zero).

    Parameters
    ----------
    W : ndarray, shape (6, N)
        Wrench matrix (one wrench per column).

    Returns
    -------
    ndarray, shape (6, N)
        The scaled copy; the equality ``W x = 0`` is unchanged by the scaling.
    """
    scale = np.linalg.norm(W, axis=1)
    scale[scale == 0] = 1.0
    return W / scale[:, None]


def wrench_rank(W: np.ndarray, tol: float = RANK_TOL) -> int:
    """Rank of a (6, N) wrench matrix after scaling each row to unit norm.

    Parameters
    ----------
    W : ndarray, shape (6, N)
        Wrench matrix.
    tol : float
        Singular values above ``tol`` times the largest count.

    Returns
    -------
    int
        The numerical rank (0 for an empty matrix).

    Raises
    ------
    InputError
        If ``W`` is not a finite numeric (6, N) matrix.
    """
    try:
        W = np.asarray(W, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"wrench_rank needs a numeric (6, N) matrix: {exc}") from exc
    if W.ndim != 2 or (W.size and W.shape[0] != 6):
        raise InputError(f"wrench_rank needs a (6, N) matrix, got shape {W.shape}")
    if not np.all(np.isfinite(W)):
        raise InputError("wrench_rank needs finite entries (no NaN or inf)")
    if W.size == 0:
        return 0
    sv = np.linalg.svd(row_normalized(W), compute_uv=False)
    return int(np.sum(sv > tol * max(sv[0], 1e-300)))


def wrench_scaling(torque_scale: float, center: Any = None) -> np.ndarray:
    """Return the 6 x 6 map ``[f; tau] -> [f; (tau - c x f) / L]``: torques about ``c``, scaled."""
    L = as_scalar(torque_scale, "torque_scale", lower=0.0)
    c = np.zeros(3) if center is None else as_finite_array(center, (3,), "center")
    cross = np.array([[0.0, -c[2], c[1]], [c[2], 0.0, -c[0]], [-c[1], c[0], 0.0]])
    M = np.eye(6)
    M[3:, :3] = -cross
    M[3:, :] /= L
    return M
