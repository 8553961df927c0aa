"""The questions a force distribution can answer: objectives, their values and checks.

Three objectives, each a function of the contact forces ``f_i = [f_n, f_o, f_t, f_s]``:

* ``"sum_normal"``: the paper's least total normal force, ``sum_i f_n,i`` (the default);
* ``"max_normal"``: the least largest normal force, ``max_i f_n,i`` (``min t`` with
  ``f_n,i <= t`` for every contact);
* ``"norm2"``: the least sum of squared contact-force norms,
  ``sum_i f_n,i^2 + f_o,i^2 + f_t,i^2 + (f_s,i / spin_scale)^2``; the spin moment is
  divided by the length ``spin_scale`` (default 1, in the grasp's length unit) so that all
  terms are squared forces.

Which formulation answers which question is declared by each backend class
(``CompiledProblem.objectives``); :func:`require_objective` turns a combination that does not
exist into an :class:`~gripbench.InputError` that names the formulations having it.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from gripbench.errors import InputError, UnknownNameError
from gripbench.validation import as_scalar, show_beside

__all__ = [
    "OBJECTIVES",
    "SPIN_SCALE_FLOOR",
    "check_spin_scale",
    "force_weights",
    "objective_value",
    "require_objective",
]

OBJECTIVES = ("sum_normal", "max_normal", "norm2")
"""Every objective gripbench knows, in the order tables list them."""


SPIN_SCALE_FLOOR = 1e-6
"""Smallest ``spin_scale`` accepted for ``norm2``, relative to the grasp's length scale.

Below it the spin weight ``1 / spin_scale`` makes the quadratic term so ill-conditioned
that the conic solvers report a balanceable wrench as infeasible (at 1e-10 on a unit grasp).
"""


def check_spin_scale(spin_scale: float, length_scale: float | None = None) -> float:
    """``spin_scale`` as a positive finite float, or an :class:`InputError`.

    With ``length_scale`` (the grasp's, for ``norm2``) it must also be at least
    :data:`SPIN_SCALE_FLOOR` times it.
    """
    value = as_scalar(spin_scale, "spin_scale", lower=0.0)
    if length_scale is not None and value < SPIN_SCALE_FLOOR * length_scale:
        floor = SPIN_SCALE_FLOOR * length_scale
        raise InputError(
            f"spin_scale {show_beside(value, floor)} is below {floor:g} ({SPIN_SCALE_FLOOR:g} "
            f"times the grasp's length scale {length_scale:g}): the norm2 problem would be "
            "too ill-conditioned to solve"
        )
    return value


def force_weights(spin_scale: float = 1.0) -> np.ndarray:
    """Weights ``[1, 1, 1, 1 / spin_scale]`` that make ``norm2`` a plain sum of squares."""
    return np.array([1.0, 1.0, 1.0, 1.0 / check_spin_scale(spin_scale)])


def objective_value(forces: np.ndarray, objective: str, spin_scale: float = 1.0) -> float:
    """Return the value of ``objective`` at contact forces ``forces`` (m, 4).

    Parameters
    ----------
    forces : ndarray, shape (m, 4)
    objective : {"sum_normal", "max_normal", "norm2"}
    spin_scale : float
        Length dividing the spin moment in ``norm2``.

    Returns
    -------
    float
    """
    f = np.asarray(forces, dtype=float).reshape(-1, 4)
    if objective == "sum_normal":
        return float(f[:, 0].sum())
    if objective == "max_normal":
        return float(f[:, 0].max())
    if objective == "norm2":
        with np.errstate(over="ignore"):  # forces of 1e200 N: a squared norm of inf, honestly
            return float(np.sum((f * force_weights(spin_scale)) ** 2))
    raise _unknown(objective)


def _unknown(objective: object) -> UnknownNameError:
    return UnknownNameError(
        f"unknown objective {objective!r}; known: {', '.join(OBJECTIVES)}"
    )


def require_objective(
    formulation: str,
    backend: str,
    supported: tuple[str, ...],
    objective: str | None,
    having: Iterable[tuple[str, str, tuple[str, ...]]] = (),
) -> str:
    """Return the objective a backend will optimize; a missing combination is an error.

    Parameters
    ----------
    formulation, backend : str
        The combination asked for.
    supported : tuple of str
        The objectives that backend has; the first is its default.
    objective : str or None
        The objective asked for; None means the backend's default.
    having : iterable of (formulation, backend, objectives)
        Every registered backend, to name those that have ``objective`` in the message.

    Returns
    -------
    str

    Raises
    ------
    UnknownNameError
        ``objective`` is not one of :data:`OBJECTIVES`.
    InputError
        ``formulation/backend`` does not have ``objective``.
    """
    if objective is None:
        return supported[0]
    if not isinstance(objective, str) or objective not in OBJECTIVES:
        raise _unknown(objective)
    if objective in supported:
        return objective
    others = sorted({f"{f}/{b}" for f, b, objs in having if objective in objs})
    where = ", ".join(others) if others else "none registered"
    raise InputError(
        f"{formulation}/{backend} has no objective {objective!r} (it has "
        f"{', '.join(supported)}); formulations with {objective!r}: {where}"
    )
