"""The records of the verification: its tolerances and its verdicts."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gripbench.errors import InputError

__all__ = ["BatchVerification", "Tolerances", "Verification"]


@dataclass(frozen=True)
class Tolerances:
    """Tolerances for verification and for the polar LP's active set.

    Attributes
    ----------
    coefficient : float
        Most negative accepted coefficient, relative to the sum of coefficients.
    residual : float
        Largest accepted equilibrium residual relative to the wrench (see :class:`Verifier`);
        also the largest round-off allowance: forces whose round-off could hide more than
        this cannot be verified.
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
        """Check each tolerance is a number in [0, 1) (else InputError) and store it as a float."""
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
    """The outcome of :func:`verify_forces`; ``ok`` is the verdict, the rest says why.

    ``residual`` is the equilibrium residual relative to the wrench's own scale and
    ``allowance`` the round-off allowance of the given forces on the same scale (see
    :class:`Verifier`): equilibrium holds when ``residual <= tol + allowance`` and
    ``allowance <= tol``.
    """

    ok: bool
    residual: float
    cone_violation: float
    min_coefficient: float
    min_normal_force: float
    total_normal_force: float
    reasons: tuple[str, ...] = field(default_factory=tuple)
    allowance: float = 0.0



@dataclass(frozen=True)
class BatchVerification:
    """Per-wrench verdicts and numbers of :class:`Verifier`, each of shape (n,).

    ``residual``, ``allowance`` (the round-off allowance, see :class:`Verifier`) and
    ``cone_violation`` are ``inf`` for non-finite forces; ``min_coefficient`` is ``nan`` when
    no coefficients were checked.
    """

    ok: np.ndarray
    residual: np.ndarray
    cone_violation: np.ndarray
    min_coefficient: np.ndarray
    total_normal_force: np.ndarray
    allowance: np.ndarray
