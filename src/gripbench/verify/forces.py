"""The verification of any forces a caller has: :func:`verify_forces` and :func:`verify_batch`.

Both check their input (gripbench's :class:`~gripbench.errors.InputError`), divide each
wrench and its forces by one unit and run :meth:`Verifier.check_many
<gripbench.verify.Verifier.check_many>`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gripbench.errors import InputError
from gripbench.model.grasp import Grasp
from gripbench.validation import as_wrench, as_wrench_array
from gripbench.verify.records import BatchVerification, Tolerances, Verification
from gripbench.verify.verifier import Verifier

__all__ = ["verify_batch", "verify_forces"]


def _checked_tolerances(tol: Any) -> Tolerances:
    if tol is None:
        return Tolerances()
    if not isinstance(tol, Tolerances):
        raise InputError(f"tol must be a gripbench.Tolerances, got {tol!r}")
    return tol


def _checked_forces(grasp: Grasp, forces: Any, n: int | None = None) -> np.ndarray:
    """Return forces as a float array (m, 4), or (n, m, 4) for ``n`` wrenches; NaN is allowed."""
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

    The numbers come from :meth:`Verifier.check_many` (the one implementation of the
    criteria, compiled), the reasons of a rejection from :meth:`Verifier.reasons`. The
    wrench, forces and coefficients are first divided by one unit (every criterion is
    homogeneous of degree zero), so that no square overflows or underflows.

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
    verifier = Verifier(grasp, tol)
    batch = verifier.check_many(w, f, lam)
    residual, cone = float(batch.residual[0]), float(batch.cone_violation[0])
    min_coef = float(batch.min_coefficient[0])
    reasons = verifier.reasons(batch, 0)
    scale = max(abs(float(batch.total_normal_force[0])), float(np.abs(f).max(initial=0.0)),
                1e-300)
    return Verification(
        ok=bool(batch.ok[0]),
        residual=residual,
        cone_violation=cone,
        min_coefficient=min_coef,
        min_normal_force=float(f[0, :, 0].min()) / scale,
        total_normal_force=float(batch.total_normal_force[0] * unit[0]),
        reasons=reasons,
        allowance=float(batch.allowance[0]),
    )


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
    out = Verifier(grasp, tol).check_many(wrenches, forces, coefficients)
    return BatchVerification(out.ok, out.residual, out.cone_violation, out.min_coefficient,
                             out.total_normal_force * unit, out.allowance)
