"""Grasp-dataset metrics: the least friction a grasp needs, and the least force a wrench needs.

``min_friction``: the smallest factor ``s`` such that the grasp, with every ``mu`` and
``mu_s`` multiplied by ``s``, is force-closure (GraspNet's friction score is the smallest
``mu`` that holds: with one ``mu`` for all contacts it is ``s* mu``). The cones grow with
``s`` (each scaled cone contains the one before), so force closure is monotone in ``s`` and
``s*`` is found by bisection on the force-closure test (exact conic, or linearized at
``(J, K)``), kept as a bracket ``lower <= s* <= upper``:

* rank: at every ``s > 0`` the contacts transmit the same wrench directions; when they span
  less than the 6-D wrench space the grasp is never force-closure (two hard fingers, whose
  forces cannot resist a torque about the line through them): ``s* = inf``;
* the limit of infinite friction is an LP: some forces with every ``f_n >= 1`` (tangential
  and spin parts free) balance to zero. Without such forces no finite friction closes the
  grasp (``s* = inf``). With them, ``f*`` lies inside every cone scaled by twice its largest
  ratio ``need_i(f*) / f_n,i``, which is the first certified ``upper``;
* when normal forces alone (every ``f_n >= 1``, no friction) balance, they lie inside every
  cone at any ``s > 0``: ``s* = 0`` (the flask's three coplanar fingers, say); force closure
  is a yes or no, so a grasp can be force-closure at a friction too small to resist much
  (the epsilon and ``min_force`` say how much).

``min_force``: the least total normal force that resists ``w_ext`` (the fingers supply
``-w_ext``): the paper's DFD problem, solved exactly (SOCP) or linearized (its LP).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from gripbench.analysis.force_check import friction_margins
from gripbench.errors import InputError
from gripbench.model.contact import Contact
from gripbench.model.contact_models import ContactModel, Frictionless, HardFinger, SoftFinger
from gripbench.model.grasp import Grasp
from gripbench.validation import as_scalar, as_wrench, check_resolution

__all__ = [
    "MetricValue",
    "dataset_metric",
    "friction_scaled",
    "infinite_friction_forces",
    "min_force",
    "min_friction",
]

MARGIN_TOL = 1e-9
"""A grasp counts as force-closure when its exact margin exceeds this (as in quality)."""
_MAX_STEPS = 200
_MAX_HALVINGS = 64


@dataclass(frozen=True)
class MetricValue:
    """A metric with its bracket ``lower <= value <= upper`` and how it was obtained.

    Attributes
    ----------
    value, lower, upper : float
    method : str
        ``"bisection"``, ``"socp"``, ``"primal_lp"``, or why the value is 0 or infinite.
    tests : int
        Force-closure tests (``min_friction``) or solves (``min_force``) run.
    exact : bool
    """

    value: float
    lower: float
    upper: float
    method: str
    tests: int
    exact: bool


def _scaled_model(model: ContactModel, s: float) -> ContactModel:
    if type(model) is Frictionless:
        return model
    if type(model) is HardFinger:
        return HardFinger(model.mu * s)
    if type(model) is SoftFinger:
        return SoftFinger(model.mu * s, model.mu_s * s, model.model)
    raise InputError(f"min_friction scales the built-in models only, not {type(model).__name__}")


def friction_scaled(grasp: Grasp, s: float) -> Grasp:
    """Return ``grasp`` with every ``mu`` and ``mu_s`` multiplied by ``s`` (> 0)."""
    return Grasp([Contact(c.position, c.normal, c.tangent, model=_scaled_model(c.model, s))
                  for c in grasp.contacts])


def infinite_friction_forces(grasp: Grasp, *, frictionless: bool = False) -> np.ndarray | None:
    """Find forces (m, 4) with every ``f_n >= 1`` balancing to zero, tangential parts free.

    With ``frictionless``, the tangential and spin parts are held at zero instead. Returns
    None when there are none (without ``frictionless``: no friction makes the grasp
    force-closure; with it: the grasp needs friction).
    """
    from scipy.optimize import linprog

    from gripbench.programs.socp.cone_blocks import build_socp_model

    model = build_socp_model(grasp)
    GE = np.asarray(model.equilibrium)
    scale = np.linalg.norm(GE, axis=1)
    GE = GE / np.where(scale > 0, scale, 1.0)[:, None]
    n = GE.shape[1]
    free = (0.0, 0.0) if frictionless else (None, None)
    bounds: list[tuple[float | None, float | None]] = [free] * n
    for k in model.normal_index:
        bounds[int(k)] = (1.0, None)
    res = linprog(np.zeros(n), A_eq=GE, b_eq=np.zeros(6), bounds=bounds, method="highs")
    if res.status == 2:
        return None
    if res.status != 0:
        raise InputError(f"the infinite-friction LP stopped with HiGHS status {res.status}: "
                         f"{res.message}")
    return np.asarray(model.forces(res.x), dtype=float).reshape(grasp.m, 4)


def _need_ratio(grasp: Grasp, forces: np.ndarray) -> float:
    """Return the largest ``need_i / f_n,i``: the scale at which ``forces`` touch a cone."""
    return float(np.max(1.0 - friction_margins(grasp, forces)))


def _is_closed(grasp: Grasp, exact: bool, J: int, K: int) -> bool:
    from gripbench.analysis.closure import force_closure

    return force_closure(grasp, J=J, K=K, exact=exact, tol=MARGIN_TOL)


def min_friction(grasp: Grasp, *, exact: bool = True, J: int = 10, K: int = 1,
                 tol: float = 1e-6) -> MetricValue:
    """Bracket the smallest friction scale ``s*`` at which ``grasp`` is force-closure.

    Parameters
    ----------
    grasp : Grasp
        Its contacts' ``mu`` and ``mu_s`` are the scale ``s = 1``.
    exact : bool
        Bisect on the exact conic test (default) or on the linearized one at ``(J, K)``
        (never below the exact ``s*``: the linearized cones are inscribed).
    J, K : int
    tol : float
        Stop when ``upper - lower <= tol * upper``.

    Returns
    -------
    MetricValue
        ``lower <= s* <= upper``; ``value`` the midpoint. ``inf`` (all three) with
        ``method`` saying why when no friction makes the grasp force-closure; 0 when it is
        force-closure without friction. ``tests`` counts the force-closure tests.
    """
    if not isinstance(grasp, Grasp):
        raise InputError(f"grasp must be a gripbench.Grasp, got {type(grasp)!r}")
    J, K = check_resolution(J, K)
    tol = as_scalar(tol, "tol", lower=0.0)
    for c in grasp.contacts:
        _scaled_model(c.model, 1.0)
    from gripbench.analysis.exact_closure import transmitted_wrenches
    from gripbench.model.wrenches import wrench_rank

    rank = wrench_rank(transmitted_wrenches(grasp))
    if rank < 6:
        return MetricValue(math.inf, math.inf, math.inf, "never force-closure: the contacts "
                           f"transmit rank {rank} < 6 at any friction", 0, exact)
    if infinite_friction_forces(grasp, frictionless=True) is not None:
        # normal forces alone balance with every f_n >= 1: inside every cone at any s > 0
        return MetricValue(0.0, 0.0, 0.0, "force-closure at any positive friction (normal "
                           "forces balance alone)", 1, exact)
    limit = infinite_friction_forces(grasp)
    if limit is None:
        return MetricValue(math.inf, math.inf, math.inf, "never force-closure: no forces "
                           "balance even with infinite friction", 1, exact)
    ratio = _need_ratio(grasp, limit)
    # ratio 0: the limit forces need no friction, yet the frictionless grasp is not closed
    # (its normals alone span less than 6 dimensions): any positive scale is a start
    upper = 2.0 * ratio if ratio > 0 else 1.0
    tests = 1
    while not _is_closed(friction_scaled(grasp, upper), exact, J, K):
        tests += 1  # the linearized cones (or the margin's threshold) may need more
        upper *= 2.0
        if tests > _MAX_STEPS:
            raise InputError("min_friction found no force-closure friction scale up to "
                             f"{upper:.3g}; the grasp is numerically degenerate")
    lower = upper / 2.0
    halvings = 0
    while _is_closed(friction_scaled(grasp, lower), exact, J, K):
        tests += 1
        halvings += 1
        upper, lower = lower, lower / 2.0
        if halvings > _MAX_HALVINGS:
            return MetricValue(0.5 * upper, 0.0, upper, "bisection", tests, exact)
    while upper - lower > tol * upper and tests < _MAX_STEPS:
        mid = math.sqrt(lower * upper)
        tests += 1
        if _is_closed(friction_scaled(grasp, mid), exact, J, K):
            upper = mid
        else:
            lower = mid
    return MetricValue(0.5 * (lower + upper), float(lower), float(upper), "bisection", tests,
                       exact)


def min_force(grasp: Grasp, w_ext: Any, *, exact: bool = True, J: int = 10,
              K: int = 1) -> MetricValue:
    """Return the least total normal force that resists ``w_ext`` (DFD).

    Parameters
    ----------
    grasp : Grasp
    w_ext : array_like (6,)
        External wrench on the object; the fingers supply ``-w_ext``.
    exact : bool
        The exact SOCP (default) or the linearized LP at ``(J, K)`` (never below).
    J, K : int

    Returns
    -------
    MetricValue
        ``value == lower == upper`` the verified optimum, ``inf`` with
        ``method="unbalanceable"`` when no forces in the cones resist ``w_ext``.

    Raises
    ------
    GripbenchError
        The solver failed (neither solved nor proved the wrench unbalanceable).
    """
    from gripbench.errors import GripbenchError
    from gripbench.programs import solve
    from gripbench.programs.solution import Status

    if not isinstance(grasp, Grasp):
        raise InputError(f"grasp must be a gripbench.Grasp, got {type(grasp)!r}")
    J, K = check_resolution(J, K)
    w = as_wrench(w_ext)
    sol = solve(grasp, w, "socp") if exact else solve(grasp, w, "primal_lp", J=J, K=K)
    method = sol.formulation
    if sol.status is Status.UNBALANCEABLE:
        return MetricValue(math.inf, math.inf, math.inf, "unbalanceable", 1, exact)
    if not sol.found:
        raise GripbenchError(f"min_force: {sol.formulation}/{sol.backend} failed "
                             f"({sol.status}): {sol.message}")
    value = float(sol.total_normal_force)
    return MetricValue(value, value, value, method, 1, exact)


def dataset_metric(grasp: Grasp, metric: str, *, w_ext: Any = None, exact: bool = True,
                   J: int = 10, K: int = 1, tol: float = 1e-6) -> MetricValue:
    """Compute ``"min_friction"`` or ``"min_force"`` (for :func:`gripbench.grasp_quality`).

    Raises
    ------
    InputError
        Another metric, ``min_force`` without ``w_ext``, ``w_ext`` given to ``min_friction``.
    """
    if metric == "min_friction":
        if w_ext is not None:
            raise InputError("min_friction is a property of the grasp: it takes no w_ext")
        return min_friction(grasp, exact=exact, J=J, K=K, tol=tol)
    if metric == "min_force":
        if w_ext is None:
            raise InputError("metric='min_force' needs w_ext, the wrench to resist")
        return min_force(grasp, w_ext, exact=exact, J=J, K=K)
    raise InputError(f"dataset_metric computes min_friction or min_force, not {metric!r}")
