"""Verification of contact forces: what every returned solution must pass.

A solution is accepted only when

* its coefficients (where the formulation has them) are ``>= -tol`` relative to their sum,
* the equilibrium residual ``G f + w_ext`` is small relative to the wrench scale, forces and
  torques each against their own scale (so mixing N and N*mm, or switching mm for m, does not
  change the verdict),
* every contact force lies in its contact model's *exact* cone, within a tolerance relative
  to the total normal force (this includes ``f_n >= 0``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .grasp import Grasp

__all__ = ["Tolerances", "Verification", "verify_forces"]


@dataclass(frozen=True)
class Tolerances:
    """Tolerances for verification and for the polar LP's active set.

    Attributes
    ----------
    coefficient : float
        Most negative accepted coefficient, relative to the sum of coefficients.
    residual : float
        Largest accepted equilibrium residual (see :func:`equilibrium_residual`).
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


def equilibrium_residual(grasp: Grasp, w_ext: np.ndarray, forces: np.ndarray) -> float:
    """Relative residual of the balance ``G f + w_ext = 0`` (0 for exact balance).

    Forces and torques are judged separately, each against its own scale: the norm of the
    residual force over ``||F_ext|| + sum_i ||F_i||`` and likewise for torques, where
    ``F_i`` and ``T_i`` are the force and torque contact ``i`` applies. The measure does
    not depend on the units of length or force, nor on the orientation of the frame.
    """
    f = np.asarray(forces, dtype=float).reshape(grasp.m, 4)
    per_contact = np.einsum("mij,mj->mi", grasp.contact_matrix_stack, f)  # (m, 6)
    res = per_contact.sum(axis=0) + w_ext
    out = 0.0
    for part in (slice(0, 3), slice(3, 6)):
        scale = np.linalg.norm(w_ext[part]) + np.linalg.norm(per_contact[:, part], axis=1).sum()
        err = np.linalg.norm(res[part])
        if err > 0:
            out = max(out, err / max(scale, 1e-300))
    return float(out)


def verify_forces(
    grasp: Grasp,
    w_ext: np.ndarray,
    forces: np.ndarray,
    coefficients: np.ndarray | None = None,
    tol: Tolerances | None = None,
) -> Verification:
    """Check contact forces (m, 4) against equilibrium with ``w_ext`` and the exact cones.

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
    tol = tol or Tolerances()
    f = np.asarray(forces, dtype=float).reshape(grasp.m, 4)
    reasons: list[str] = []
    if not np.all(np.isfinite(f)):
        return Verification(False, np.inf, np.inf, np.nan, np.nan, np.nan, ("non-finite forces",))
    total = float(f[:, 0].sum())
    scale = max(abs(total), float(np.abs(f).max(initial=0.0)), 1e-300)
    residual = equilibrium_residual(grasp, w_ext, f)
    if residual > tol.residual:
        reasons.append(f"equilibrium residual {residual:.3g} > {tol.residual:g}")
    cone = float(grasp.cone_violations(f).max(initial=0.0)) / scale
    if cone > tol.cone:
        reasons.append(f"exact-cone violation {cone:.3g} > {tol.cone:g} (relative)")
    min_normal = float(f[:, 0].min()) / scale
    min_coef = np.nan
    if coefficients is not None:
        lam = np.asarray(coefficients, dtype=float)
        lam_scale = max(float(np.abs(lam).sum()), 1e-300)
        min_coef = float(lam.min(initial=0.0)) / lam_scale
        if min_coef < -tol.coefficient:
            reasons.append(f"negative coefficient {min_coef:.3g} (relative)")
    return Verification(
        ok=not reasons,
        residual=residual,
        cone_violation=cone,
        min_coefficient=min_coef,
        min_normal_force=min_normal,
        total_normal_force=total,
        reasons=tuple(reasons),
    )
