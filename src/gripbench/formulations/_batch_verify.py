"""Vectorized verification of many force solutions at once (used by the fast polar LP).

:func:`verify_batch` applies exactly the criteria of :func:`gripbench.verify.verify_forces`
and :class:`~gripbench.verify.Tolerances` to ``n`` wrenches in a few array operations:

* coefficients: ``min(lambda, 0) / max(sum |lambda|, 1e-300) >= -tol.coefficient``;
* equilibrium: with ``P_i = G_i f_i`` the wrench of contact ``i`` and ``r = sum_i P_i +
  w_ext``, forces and torques each on their own scale,
  ``||r_F|| / (||w_F|| + sum_i ||P_i,F||)`` and the same for torques, ``<= tol.residual``
  (a part whose residual is exactly zero counts as zero);
* exact cones: the largest per-contact violation divided by
  ``max(|sum f_n|, max |f|, 1e-300)`` ``<= tol.cone``;
* every force finite.

Only the verdicts and the reported numbers are computed here; a caller that needs the
human-readable reasons of a rejection calls :func:`~gripbench.verify.verify_forces` on that
one wrench (rejections are rare).  Contacts that share one contact model are checked in one
call of its ``cone_violation``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..grasp import Grasp
from ..verify import Tolerances

__all__ = ["BatchVerification", "BatchVerifier", "verify_batch"]

_PARTS = np.repeat(np.eye(2), 3, axis=0)  # (6, 2): sums the force and the torque part

BLOCK_MAX_CONTACTS = 16
"""Up to this many contacts the per-contact wrenches come from one block-diagonal product."""


@dataclass(frozen=True)
class BatchVerification:
    """Per-wrench verdicts and numbers of :func:`verify_batch`, each of shape (n,)."""

    ok: np.ndarray
    residual: np.ndarray
    cone_violation: np.ndarray
    min_coefficient: np.ndarray
    total_normal_force: np.ndarray


def _model_groups(grasp: Grasp) -> list[tuple[object, np.ndarray]]:
    """Contacts grouped by (equal) contact model: [(model, contact indices)]."""
    groups: dict[object, list[int]] = {}
    for idx, model in enumerate(grasp.models):
        groups.setdefault(model, []).append(idx)
    return [(model, np.array(idx)) for model, idx in groups.items()]


class BatchVerifier:
    """:func:`verify_batch` with the per-grasp work (contact matrices, model groups) done once."""

    def __init__(self, grasp: Grasp, tol: Tolerances | None = None) -> None:
        self.grasp = grasp
        self.tol = tol or Tolerances()
        self.stack = np.asarray(grasp.contact_matrix_stack, dtype=float)  # (m, 6, 4)
        m = grasp.m
        self.block: np.ndarray | None = None
        if m <= BLOCK_MAX_CONTACTS:  # block-diagonal (4m, 6m): f (n, 4m) -> P (n, 6m)
            self.block = np.zeros((4 * m, 6 * m))
            for i, G in enumerate(self.stack):
                self.block[4 * i : 4 * i + 4, 6 * i : 6 * i + 6] = G.T
        self.groups = _model_groups(grasp)

    def __call__(
        self,
        wrenches: np.ndarray,
        forces: np.ndarray,
        coefficients: np.ndarray | None = None,
    ) -> BatchVerification:
        """Verify forces (n, m, 4) against wrenches (n, 6); coefficients (n, N) or None."""
        tol = self.tol
        n, m = forces.shape[0], self.grasp.m
        flat = forces.reshape(n, 4 * m)
        finite = np.isfinite(flat).all(axis=1)
        abs_f = np.abs(flat)
        total = forces[:, :, 0].sum(axis=1)
        scale = np.maximum(np.maximum(np.abs(total), abs_f.max(axis=1, initial=0.0)), 1e-300)
        if self.block is not None:  # one small product instead of m tiny ones
            per_contact = (flat @ self.block).reshape(n, m, 6)
        else:
            per_contact = np.einsum("mij,nmj->nmi", self.stack, forces)  # (n, m, 6)
        res = per_contact.sum(axis=1) + wrenches
        # force and torque parts: norms of 3-vectors from one pass of squares
        # (the sums of three squares as products with a 6 x 2 selector: numpy reduces a
        # length-3 axis one element at a time)
        sq = (per_contact * per_contact).reshape(n * m, 6)
        contact_norms = np.sqrt(sq @ _PARTS).reshape(n, m, 2)
        part_scale = np.sqrt((wrenches * wrenches) @ _PARTS) + contact_norms.sum(axis=1)
        err = np.sqrt((res * res) @ _PARTS)
        ratio = np.where(err > 0, err / np.maximum(part_scale, 1e-300), 0.0)
        residual = np.maximum(ratio[:, 0], ratio[:, 1])
        worst = np.zeros(n)
        for model, idx in self.groups:
            viol = model.cone_violation(forces[:, idx, :])
            np.maximum(worst, viol.max(axis=1), out=worst)
        cone = worst / scale
        ok = finite & (residual <= tol.residual) & (cone <= tol.cone)
        if coefficients is None:
            min_coef = np.full(n, np.nan)
        else:
            lam_scale = np.maximum(np.abs(coefficients).sum(axis=1), 1e-300)
            min_coef = np.minimum(coefficients.min(axis=1, initial=0.0), 0.0) / lam_scale
            ok &= min_coef >= -tol.coefficient
        residual = np.where(finite, residual, np.inf)
        cone = np.where(finite, cone, np.inf)
        return BatchVerification(ok, residual, cone, min_coef, total)


    def one(
        self, w_ext: np.ndarray, forces: np.ndarray, coefficients: np.ndarray | None = None
    ) -> tuple[float, float, float] | None:
        """The same verdict for one wrench with few array operations.

        Returns ``(total_normal_force, residual, cone_violation)`` when the forces (m, 4)
        pass, None when they fail (the caller then asks ``verify_forces`` why). Only the
        nonzero coefficients need to be passed: the criterion,
        ``min(lambda, 0) / sum |lambda|``, does not see the zeros.
        """
        tol = self.tol
        flat = forces.ravel().tolist()
        total = float(forces[:, 0].sum())  # as verify_forces sums, to the last bit
        biggest = max(abs(v) for v in flat)
        if not (math.isfinite(total) and math.isfinite(biggest)):
            return None
        scale = max(abs(total), biggest, 1e-300)
        per_contact = np.matmul(self.stack, forces[:, :, None])[..., 0].tolist()  # (m, 6)
        wl = w_ext.tolist()
        res = [sum(col) + wl[k] for k, col in enumerate(zip(*per_contact))]
        residual = 0.0
        for k in (0, 3):
            a, b, c = res[k : k + 3]
            err = math.sqrt(a * a + b * b + c * c)
            if err > 0:
                p, q, r = wl[k : k + 3]
                part_scale = math.sqrt(p * p + q * q + r * r) + sum(
                    math.sqrt(row[k] * row[k] + row[k + 1] * row[k + 1] + row[k + 2] * row[k + 2])
                    for row in per_contact
                )
                residual = max(residual, err / max(part_scale, 1e-300))
        if residual > tol.residual:
            return None
        worst = 0.0
        for model, idx in self.groups:
            sub = forces if len(idx) == len(forces) else forces[idx]
            worst = max(worst, float(model.cone_violation(sub).max()))
        cone = worst / scale
        if cone > tol.cone:
            return None
        if coefficients is not None:
            lam = coefficients.tolist()
            lam_scale = max(sum(abs(v) for v in lam), 1e-300)
            if min(min(lam), 0.0) / lam_scale < -tol.coefficient:
                return None
        return total, residual, cone


def verify_batch(
    grasp: Grasp,
    wrenches: np.ndarray,
    forces: np.ndarray,
    coefficients: np.ndarray | None = None,
    tol: Tolerances | None = None,
) -> BatchVerification:
    """Verify ``n`` force solutions at once with the criteria of ``verify_forces``.

    Parameters
    ----------
    grasp : Grasp
    wrenches : ndarray, shape (n, 6)
        External wrenches; the forces must supply ``-w_ext``.
    forces : ndarray, shape (n, m, 4)
    coefficients : ndarray, shape (n, N), optional
    tol : Tolerances, optional

    Returns
    -------
    BatchVerification
    """
    wrenches = np.asarray(wrenches, dtype=float)
    forces = np.asarray(forces, dtype=float).reshape(len(wrenches), grasp.m, 4)
    if coefficients is not None:
        coefficients = np.asarray(coefficients, dtype=float).reshape(len(wrenches), -1)
    return BatchVerifier(grasp, tol)(wrenches, forces, coefficients)
