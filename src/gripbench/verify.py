"""Verification of contact forces: what every returned solution must pass.

A solution is accepted only when

* its coefficients (where the formulation has them) are ``>= -tol`` relative to their sum,
* the equilibrium residual ``G f + w_ext`` is small relative to the wrench scale, forces and
  torques each against their own scale (so mixing N and N*mm, or switching mm for m, does not
  change the verdict); the torque scale is the size of the products the torques are summed
  from (``||r_i|| ||F_i||`` and the spin moments), so a part that is zero in exact arithmetic
  is judged against its round-off, not against zero,
* every contact force lies in its contact model's *exact* cone, within a tolerance relative
  to the total normal force (this includes ``f_n >= 0``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import InputError
from .grasp import Grasp
from .validation import as_wrench, as_wrench_array

__all__ = [
    "BatchVerification",
    "Tolerances",
    "Verification",
    "Verifier",
    "verify_batch",
    "verify_forces",
]


_PARTS = np.repeat(np.eye(2), 3, axis=0)  # (6, 2): sums the force and the torque part
BLOCK_MAX_CONTACTS = 16
"""Up to this many contacts the contact wrenches come from one block-diagonal product."""


@dataclass(frozen=True)
class Tolerances:
    """Tolerances for verification and for the polar LP's active set.

    Attributes
    ----------
    coefficient : float
        Most negative accepted coefficient, relative to the sum of coefficients.
    residual : float
        Largest accepted equilibrium residual (see :class:`Verifier`).
    cone : float
        Largest accepted exact-cone violation of any contact, relative to the total normal
        force.
    active : float
        A primitive wrench joins the supporting face when ``u^T w_ij >= 1 - active``.
    """

    coefficient: float = 1e-8
    residual: float = 1e-6
    cone: float = 1e-6
    active: float = 1e-7

    def __post_init__(self) -> None:
        for name in ("coefficient", "residual", "cone", "active"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating,
                                                                  np.integer)):
                raise InputError(f"Tolerances.{name} must be a number, got {value!r}")
            if not (0.0 <= float(value) < 1.0):  # NaN fails too
                raise InputError(
                    f"Tolerances.{name} must be in [0, 1) (it is relative), got {value!r}"
                )
            object.__setattr__(self, name, float(value))


@dataclass(frozen=True)
class Verification:
    """The outcome of :func:`verify_forces`; ``ok`` is the verdict, the rest says why."""

    ok: bool
    residual: float
    cone_violation: float
    min_coefficient: float
    min_normal_force: float
    total_normal_force: float
    reasons: tuple[str, ...] = field(default_factory=tuple)


def _checked_tolerances(tol: Any) -> Tolerances:
    if tol is None:
        return Tolerances()
    if not isinstance(tol, Tolerances):
        raise InputError(f"tol must be a gripbench.Tolerances, got {tol!r}")
    return tol


def _checked_forces(grasp: Grasp, forces: Any, n: int | None = None) -> np.ndarray:
    """Forces as a float array (m, 4), or (n, m, 4) for ``n`` wrenches; NaN is allowed."""
    if not isinstance(grasp, Grasp):
        raise InputError(f"verification needs a gripbench.Grasp, got {grasp!r}")
    shape = (grasp.m, 4) if n is None else (n, grasp.m, 4)
    try:
        arr = np.asarray(forces, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"forces must be numeric with shape {shape}: {exc}") from exc
    if arr.shape != shape:
        raise InputError(f"forces must have shape {shape} ([f_n, f_o, f_t, f_s] per contact), "
                         f"got shape {arr.shape}")
    return arr


def _checked_coefficients(grasp: Grasp, coefficients: Any, n: int) -> np.ndarray | None:
    if coefficients is None:
        return None
    try:
        lam = np.asarray(coefficients, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"coefficients must be numeric: {exc}") from exc
    if lam.ndim != (1 if n == 0 else 2) or (n and len(lam) != n):
        want = "(N,)" if n == 0 else f"({n}, N)"
        raise InputError(f"coefficients must have shape {want}, got shape {lam.shape}")
    return lam.reshape(max(n, 1), -1)


def _common_unit(
    wrenches: np.ndarray, forces: np.ndarray, coefficients: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray]:
    """Wrenches (n, 6), forces (n, m, 4) and coefficients divided by one unit per row.

    Every criterion is homogeneous of degree zero (relative residual, relative cone
    violation, relative coefficients), so the verdict is unchanged, and the squares in it
    neither overflow nor underflow. Returns the divided arrays and the units (n,).
    """
    n = len(wrenches)
    with np.errstate(invalid="ignore"):
        unit = np.maximum(np.abs(wrenches).max(axis=1),
                          np.abs(forces.reshape(n, -1)).max(axis=1, initial=0.0))
    unit = np.where(np.isfinite(unit) & (unit > 0), unit, 1.0)
    lam = None if coefficients is None else coefficients / unit[:, None]
    return wrenches / unit[:, None], forces / unit[:, None, None], lam, unit


def verify_forces(
    grasp: Grasp,
    w_ext: np.ndarray,
    forces: np.ndarray,
    coefficients: np.ndarray | None = None,
    tol: Tolerances | None = None,
) -> Verification:
    """Check contact forces (m, 4) against equilibrium with ``w_ext`` and the exact cones.

    The numbers come from :class:`Verifier` (the one implementation of the criteria); this
    function adds the human-readable reasons of a rejection.

    Parameters
    ----------
    grasp : Grasp
    w_ext : ndarray, shape (6,)
        External wrench on the object; the forces must supply ``-w_ext``.
    forces : ndarray, shape (m, 4)
    coefficients : ndarray, optional
        Edge coefficients ``lambda`` when the formulation has them.
    tol : Tolerances, optional

    Returns
    -------
    Verification
    """
    tol = _checked_tolerances(tol)
    w = as_wrench(w_ext).reshape(1, 6)
    f = _checked_forces(grasp, forces).reshape(1, grasp.m, 4)
    lam = _checked_coefficients(grasp, coefficients, 0)
    w, f, lam, unit = _common_unit(w, f, lam)
    batch = Verifier(grasp, tol)(w, f, lam)
    residual, cone = float(batch.residual[0]), float(batch.cone_violation[0])
    min_coef = float(batch.min_coefficient[0])
    reasons: list[str] = []
    if not np.all(np.isfinite(f)):
        reasons.append("non-finite forces")
    else:
        if residual > tol.residual:
            reasons.append(f"equilibrium residual {residual:.3g} > {tol.residual:g}")
        if cone > tol.cone:
            reasons.append(f"exact-cone violation {cone:.3g} > {tol.cone:g} (relative)")
        if min_coef < -tol.coefficient:
            reasons.append(f"negative coefficient {min_coef:.3g} (relative)")
    scale = max(abs(float(batch.total_normal_force[0])), float(np.abs(f).max(initial=0.0)),
                1e-300)
    return Verification(
        ok=bool(batch.ok[0]),
        residual=residual,
        cone_violation=cone,
        min_coefficient=min_coef,
        min_normal_force=float(f[0, :, 0].min()) / scale,
        total_normal_force=float(batch.total_normal_force[0] * unit[0]),
        reasons=tuple(reasons),
    )


def _model_groups(grasp: Grasp) -> list[tuple[object, np.ndarray]]:
    """Contacts grouped by (equal) contact model: [(model, contact indices)]."""
    groups: dict[object, list[int]] = {}
    for idx, model in enumerate(grasp.models):
        groups.setdefault(model, []).append(idx)
    return [(model, np.array(idx)) for model, idx in groups.items()]


@dataclass(frozen=True)
class BatchVerification:
    """Per-wrench verdicts and numbers of :func:`verify_batch`, each of shape (n,)."""

    ok: np.ndarray
    residual: np.ndarray
    cone_violation: np.ndarray
    min_coefficient: np.ndarray
    total_normal_force: np.ndarray


class Verifier:
    """The verification criteria, with the per-grasp work (contact matrices, groups) done once."""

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
        self.radius = np.array([float(np.linalg.norm(c.position)) for c in grasp.contacts])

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
        force_norms = np.sqrt(sq @ _PARTS[:, 0]).reshape(n, m)
        part_scale = np.sqrt((wrenches * wrenches) @ _PARTS)
        part_scale[:, 0] += force_norms.sum(axis=1)
        part_scale[:, 1] += force_norms @ self.radius + np.abs(forces[:, :, 3]).sum(axis=1)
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
        force_norms = [math.sqrt(row[0] * row[0] + row[1] * row[1] + row[2] * row[2])
                       for row in per_contact]
        contact_scale = (
            sum(force_norms),
            sum(fn * r for fn, r in zip(force_norms, self.radius.tolist()))
            + sum(abs(v) for v in flat[3::4]),
        )
        residual = 0.0
        for part, k in enumerate((0, 3)):
            a, b, c = res[k : k + 3]
            err = math.sqrt(a * a + b * b + c * c)
            if err > 0:
                p, q, r = wl[k : k + 3]
                part_scale = math.sqrt(p * p + q * q + r * r) + contact_scale[part]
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
    wrenches = as_wrench_array(wrenches)
    forces = _checked_forces(grasp, forces, len(wrenches))
    coefficients = _checked_coefficients(grasp, coefficients, len(wrenches))
    tol = _checked_tolerances(tol)
    wrenches, forces, coefficients, unit = _common_unit(wrenches, forces, coefficients)
    out = Verifier(grasp, tol)(wrenches, forces, coefficients)
    return BatchVerification(out.ok, out.residual, out.cone_violation, out.min_coefficient,
                             out.total_normal_force * unit)
