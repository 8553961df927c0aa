"""The one place a :class:`~.solution.Solution` is built: :func:`build_solution`.

Every answer of every backend, on every path (one wrench, the lean single-wrench hook, each
row of a batch, the zero wrench), reaches the caller through :func:`build_solution`, called
by keyword by :class:`~.base.CompiledProblem`. It sets ``status`` ``optimal`` exactly when
the backend claimed success and the forces passed verification (``verdict``); forces a
backend claimed but that failed are kept in ``extras["rejected_forces"]``, never in
``forces``.

Force units: a backend works on the wrench divided by its force unit (see
:meth:`~.base.CompiledProblem.wrench_scale`); the builder scales the forces, the
coefficients, the total normal force and the homogeneous extras back by ``unit`` and refuses
forces that cannot stand in the caller's units (:func:`out_of_range`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np

from gripbench.programs.objectives import objective_value
from gripbench.programs.solution import Solution, Status
from gripbench.verify import Tolerances


class BuiltProblem(Protocol):
    """What the builder reads of a :class:`~.base.CompiledProblem` (its facts and settings)."""

    @property
    def formulation(self) -> str:
        """The problem's ``formulation``."""

    @property
    def backend(self) -> str:
        """The problem's ``backend``."""

    @property
    def solver(self) -> str:
        """The problem's ``solver``."""

    @property
    def build_time(self) -> float:
        """The problem's ``build_time``."""

    @property
    def tolerances(self) -> Tolerances:
        """The problem's ``tolerances``."""

    @property
    def objective(self) -> str:
        """The problem's ``objective``."""

    @property
    def spin_scale(self) -> float:
        """The problem's ``spin_scale``."""

    @property
    def scaled_extras(self) -> dict[str, int]:
        """The problem's ``scaled_extras``."""

__all__ = [
    "SAFE_HIGH",
    "SAFE_LOW",
    "build_solution",
    "in_caller_units",
    "out_of_range",
    "scale_extras",
]

NO_FORCES = "backend reported success but returned no forces"
SAFE_LOW, SAFE_HIGH = 1e-280, 1e280
"""Force units and total normal forces between these leave scaled-back forces inside float64's
normal range (friction coefficients are at most 1e12)."""
_SUBNORMAL_STEP = float(np.finfo(np.float64).smallest_subnormal)
"""Spacing of the subnormal float64 numbers (the rounding step of a scaled-back force)."""
_ROUNDING_SHARE = 1e-2
"""Rounding of scaled-back forces may take this share of the residual tolerance."""

_OPTIMAL = Status.OPTIMAL
_NAN, _INF = math.nan, math.inf

Verdict = tuple[bool, float, float, float]
"""``(ok, total_normal_force, residual, cone_violation)`` of verified forces."""


def out_of_range(forces: np.ndarray, unit: float, total: float, residual_tol: float) -> str:
    """Say why verified forces, scaled back to the caller's units, cannot stand; or "".

    The verification works on the wrench divided by its force unit; scaled back, forces
    can overflow float64 (a wrench near 1e308, or a tiny friction coefficient) or fall so
    deep into the subnormal numbers that their rounding alone breaks the equilibrium
    (a wrench near 5e-324). ``forces`` and ``total`` are in the caller's units, ``unit``
    the force unit they were scaled back by, ``residual_tol`` the verification's residual
    tolerance. Checked only when ``unit`` or ``total`` lies outside
    ``[SAFE_LOW, SAFE_HIGH]`` (a force can only overflow or underflow then: tangential
    forces are at most ``MAX_FRICTION`` times the normal ones).
    """
    if SAFE_LOW <= unit <= SAFE_HIGH and SAFE_LOW <= abs(total) <= SAFE_HIGH:
        return ""
    if not math.isfinite(total) or not np.isfinite(forces).all():
        return (f"the forces overflow float64 in the caller's units (total normal force "
                f"{total:.3g}); express the wrench in larger units")
    biggest = float(np.abs(forces).max())
    floor = _SUBNORMAL_STEP / (_ROUNDING_SHARE * residual_tol)
    if 0.0 < biggest < floor:
        return (f"the forces underflow float64 in the caller's units (largest "
                f"{biggest:.3g}, below {floor:.3g} their rounding breaks the equilibrium); "
                f"express the wrench in smaller units")
    return ""


def in_caller_units(values: np.ndarray | None, unit: float) -> np.ndarray | None:
    """Return forces or coefficients of a unit-free wrench times ``unit`` (None stays None)."""
    if values is None or unit == 1.0:
        return values
    with np.errstate(over="ignore", under="ignore"):  # see out_of_range
        return np.asarray(values) * unit


def scale_extras(extras: dict[str, Any], unit: float, degrees: dict[str, int]) -> None:
    """Scale the homogeneous extras back by ``unit``, in place.

    ``degrees`` maps an extra's name to its degree in the wrench
    (:attr:`~.base.CompiledProblem.scaled_extras`); float values only (others are kept).
    ``extras["wrench_scale"]`` is :func:`build_solution`'s to set.
    """
    for key, degree in degrees.items():
        value = extras.get(key)
        if isinstance(value, float):
            if degree == 1:
                extras[key] = value * unit
                continue
            for _ in range(degree):  # one factor at a time: inf only where the value is
                value *= unit
            extras[key] = value


def build_solution(
    problem: BuiltProblem,
    *,
    verdict: Verdict | None,
    unit: float,
    status: Status,
    backend_status: str,
    forces: np.ndarray | None,
    coefficients: np.ndarray | None,
    iterations: int | None,
    message: str,
    extras: dict[str, Any],
    backend_time: float,
    verification_time: float,
    batch_size: int,
    reasons: Callable[[], tuple[str, ...]] | None = None,
    solver: str | None = None,
    solver_time: float | None = None,
) -> Solution:
    """Build a Solution of ``problem``: found only if the backend succeeded and passed verification.

    Parameters
    ----------
    problem : CompiledProblem (a :class:`BuiltProblem`)
        Gives the constant fields (formulation, backend, solver, build time), the
        objective and the homogeneous extras.
    verdict : (ok, total_normal_force, residual, cone_violation) or None
        The verification of ``forces`` in the unit-free wrench's units (None when there
        are none to check).
    unit : float
        The force unit the wrench was divided by (1 for the zero wrench).
    status, backend_status, iterations, message, extras, solver_time
        The backend's :class:`~.raw_result.RawResult` fields (``extras`` is filled in
        place: ``batch_size``, ``wrench_scale``, scaled homogeneous extras).
    forces, coefficients : ndarray or None
        The backend's answer, in the caller's units (multiplied by ``unit`` already).
    backend_time, verification_time : float
        The parts of the solve time, per wrench.
    batch_size : int
        The number of wrenches of the call.
    reasons : callable, optional
        Says why the forces were rejected (called only then).
    solver : str, optional
        Replaces the problem's solver name (a fallback solver ran).

    Returns
    -------
    Solution
        Its ``solve_time`` is 0: the caller sets it once the Solution exists.
    """
    extras["batch_size"] = batch_size
    extras["wrench_scale"] = unit  # a power of two, often 1: said whatever it is
    if unit != 1.0:
        scale_extras(extras, unit, problem.scaled_extras)
    if verdict is not None and status is _OPTIMAL and forces is not None:
        ok, total, residual, cone = verdict
        total *= unit
        if ok and not (SAFE_LOW <= unit <= SAFE_HIGH and SAFE_LOW <= abs(total) <= SAFE_HIGH):
            why = out_of_range(forces, unit, total, problem.tolerances.residual)
            if why:
                ok, reasons = False, lambda: (why,)
        if ok:
            objective = problem.objective
            value = total if objective == "sum_normal" else objective_value(
                forces, objective, problem.spin_scale)
        else:  # residual and cone violation say how far the rejected forces miss
            extras["rejected_forces"] = forces
            if coefficients is not None:
                extras["rejected_coefficients"] = np.asarray(coefficients)
            status = Status.VERIFICATION_FAILED
            message = "; ".join(reasons()) if reasons is not None else "verification failed"
            forces = coefficients = None
            total = value = _NAN
    else:  # nothing verified: no forces stand
        if status is _OPTIMAL:
            status, message = Status.SOLVER_FAILED, message or NO_FORCES
        forces = coefficients = None
        total = value = _NAN
        residual = cone = _INF
    # the only construction of a Solution: positional, in the order of its fields (a
    # dataclass call with 19 keywords costs about three times as much on the lean path;
    # a test compares it with the keyword construction field by field). Callers pass at
    # most 15 keywords: CPython 3.11 takes a slow path beyond (about 0.7 us more a call)
    return Solution(
        problem.formulation, problem.backend, solver or problem.solver, status,
        backend_status, forces, coefficients, total, residual, cone,
        problem.build_time, 0.0, backend_time, verification_time, iterations, message,
        extras, value, solver_time,
    )
