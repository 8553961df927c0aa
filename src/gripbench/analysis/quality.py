"""Grasp quality: the Ferrari-Canny epsilon for soft fingers, linearized and exact.

Wrenches are written ``[f; tau / L]`` with torques about ``center`` (default: the object
frame's origin) and the torque scale ``L`` (a length), so that forces and scaled torques
share a unit.

* ``metric="epsilon"`` (the L1 metric): the set of wrenches that unit *total* normal force
  can produce is ``W1 = conv(union_i G_i S_i)`` with ``S_i = {f in C_i : f_n = 1}`` (the
  paper's ``Q`` for the linearized cones, whose vertices are the primitive wrenches).
  ``epsilon`` is the radius of the largest ball about the origin inside ``W1``: the largest
  external wrench (in the scaled norm) that the grasp resists in every direction with unit
  total normal force.
* ``metric="epsilon_linf"``: each normal force at most 1; the set is the Minkowski sum
  ``W_inf = sum_i G_i conv({0} u S_i)``.
* ``metric="volume"``: the volume of the linearized ``W1`` (GraspIt!'s second metric).

Both epsilons are ``min_{|u| = 1} h(u)`` with ``h`` the set's support function; with
``c_i = G_i^T u`` (scaled) a contact contributes ``c_0 + sigma_i(c_1, c_2, c_3)``, where
``sigma_i`` is the closed-form support function of its exact section
(:meth:`ContactModel.support <gripbench.model.contact_models.ContactModel.support>`) or the
maximum over its linearization edges; ``h = max_i`` of the contributions for ``W1`` and
``sum_i max(0, .)`` for ``W_inf``. Epsilon is zero for a grasp that is not force-closure.

How each value is obtained
--------------------------
* Linearized ``epsilon``: the smallest facet offset of the convex hull (Qhull, through
  ``scipy.spatial.ConvexHull``) of the scaled primitive wrenches, cross-checked against the
  support value at that facet's normal. When there are more than :data:`QHULL_MAX_POINTS`
  primitive wrenches, or Qhull fails (it reports topology errors on large degenerate sets),
  the LP bracket below runs on the primitive wrenches themselves instead.
* ``exact=True`` and ``epsilon_linf``: a certified bracket ``lower <= epsilon <= upper``
  from :func:`.support_bracket.bracket_min_support`. The upper bound is the
  smallest exact support value ``h(u)`` over the unit directions tried (any unit ``u``
  gives ``epsilon <= h(u)``). The lower bound comes from inscribed polytopes: the
  linearization's primitive wrenches (at ``(J, K)`` and a fixed ``(16, 2)``) plus exact
  support points ``G_i [1, t_i*]`` (:meth:`ContactModel.support_point
  <gripbench.model.contact_models.ContactModel.support_point>`) added where the bracket looks.
  An inscribed polytope's polar contains the exact polar body ``{u : h(u) <= 1}``, and
  ``epsilon = 1 / max |u|`` over that body; a branch and bound over boxes bounds
  ``max |u|^2`` from above with one LP (HiGHS) per box (the concave envelope of ``|u|^2``
  on a box is linear). Boxes are halved until ``upper - lower <= tol * upper``. Nothing
  in it uses Qhull.
* The volume is Qhull's, in the scaled units (``force^3 (force)^3``); it is not computed
  above :data:`QHULL_MAX_POINTS` primitive wrenches (Qhull is not reliable there) and is
  not defined for the exact cones (:class:`~gripbench.InputError`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from gripbench.analysis.bracket_run import (
    DEFAULT_TIME_LIMIT,
    bracket_progress,
    check_bracket_options,
)
from gripbench.analysis.closure import force_closure
from gripbench.errors import GripbenchError, GripbenchWarning, InputError, SolverError
from gripbench.model.closure import wrench_rank
from gripbench.model.grasp import Grasp
from gripbench.model.wrenches import wrench_scaling
from gripbench.validation import as_finite_array, as_scalar, check_resolution

__all__ = ["METRICS", "QHULL_MAX_POINTS", "Quality", "grasp_quality", "wrench_scaling"]

METRICS = ("epsilon", "epsilon_linf", "volume", "min_friction", "min_force")
"""Metric names :func:`grasp_quality` knows."""

QHULL_MAX_POINTS = 600
"""Above this many primitive wrenches the Qhull hull is not used (too slow, unreliable)."""



@dataclass(frozen=True)
class Quality:
    """A grasp quality value with its bracket.

    Attributes
    ----------
    value : float
        The metric: the Qhull value, or the midpoint of the bracket.
    lower, upper : float
        Certified bounds on the metric (equal up to rounding for Qhull values).
    metric : str
        ``"epsilon"``, ``"epsilon_linf"``, ``"volume"``, ``"min_friction"`` or ``"min_force"``.
    J, K : int
        Resolution of the linearization (for ``exact``: one of the inscribed polytopes).
    torque_scale : float
        The length ``L`` in ``[f; tau / L]``.
    exact : bool
        Exact cones (True) or the linearization (False).
    method : str
        ``"qhull"``, ``"bracket"`` or ``"not force-closure"``.
    n_lps : int
        LPs the bracket solved (0 for Qhull values).
    direction : tuple of float, optional
        A unit scaled-wrench direction ``u`` with support value ``upper`` (the direction in
        which the grasp is weakest, as found), when the method gives one.
    stop : str
        ``"converged"`` (``tol`` reached, or a Qhull value), ``"max_boxes"`` or
        ``"time_limit"`` (a bracket stopped at that bound: still valid, wider than
        ``tol``), or ``"solver_failed"`` (no bracket: ``value`` is nan, ``message`` says
        why).
    message : str
        Why a bracket did not converge or failed ("" otherwise).
    gradient : dict, optional
        With ``gradient=True``: the (sub)gradient of the epsilon, ``"positions"`` (m, 3),
        ``"normals"`` (m, 2), ``"mu"`` (m,), ``"mu_s"`` (m,)
        (:mod:`.epsilon_gradient`); empty without force closure.
    smooth : bool, optional
        With ``gradient=True``: whether the minimizer is unique (the gradient exists).
    gradient_notes : tuple of str
        Why a gradient is not smooth, or how accurate it is.
    """

    value: float
    lower: float
    upper: float
    metric: str
    J: int
    K: int
    torque_scale: float
    exact: bool = False
    method: str = "qhull"
    n_lps: int = 0
    direction: tuple[float, ...] | None = None
    stop: str = "converged"
    message: str = ""
    gradient: dict[str, np.ndarray] | None = None
    smooth: bool | None = None
    gradient_notes: tuple[str, ...] = ()

    @property
    def gap(self) -> float:
        """Relative width of the bracket, ``(upper - lower) / upper`` (0 when upper is 0)."""
        return float((self.upper - self.lower) / self.upper) if self.upper > 0 else 0.0


def _default_torque_scale(grasp: Grasp, center: Any) -> float:
    c = np.zeros(3) if center is None else as_finite_array(center, (3,), "center")
    radius = max(float(np.linalg.norm(ct.position - c)) for ct in grasp.contacts)
    if radius <= 0:
        raise InputError("every contact is at the torque centre; pass torque_scale")
    return radius


def _exact_oracle(Gs: np.ndarray, models: tuple, combine: str) -> Any:
    """``h`` of the exact set and its support points, for unit rows ``U``."""

    def oracle(U: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
        C = np.einsum("mij,ni->nmj", Gs, U)
        n, m = len(U), len(models)
        values = np.empty((n, m))
        points = np.empty((m, n, 6))
        for i, model in enumerate(models):
            t = model.support_point(C[:, i, 1:])
            values[:, i] = C[:, i, 0] + np.sum(C[:, i, 1:] * t, axis=1)
            points[i] = np.column_stack([np.ones(n), t]) @ Gs[i].T
        if combine == "max":
            best = np.argmax(values, axis=1)
            return values[np.arange(n), best], [points[best, np.arange(n)]]
        positive = values > 0
        return np.sum(np.where(positive, values, 0.0), axis=1), [
            np.where(positive[:, i, None], points[i], 0.0) for i in range(m)
        ]

    return oracle


def _polytope_oracle(groups: list[np.ndarray], combine: str) -> Any:
    """``h`` of the polytope (or Minkowski sum) given by its points, for unit rows ``U``."""

    def oracle(U: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
        dots = [g @ U.T for g in groups]  # (n_g, n)
        best = [np.argmax(d, axis=0) for d in dots]
        vals = np.array([d[b, np.arange(U.shape[0])] for d, b in zip(dots, best)])
        pts = [g[b] for g, b in zip(groups, best)]
        if combine == "max":
            return vals.max(axis=0), [np.zeros((U.shape[0], 6))]
        return np.sum(np.maximum(vals, 0.0), axis=0), pts

    return oracle


def _hull(points: np.ndarray) -> ConvexHull | None:
    if len(points) > QHULL_MAX_POINTS:
        return None
    try:
        return ConvexHull(points)
    except QhullError:
        return None


def _qhull_epsilon(points: np.ndarray) -> tuple[float, float, tuple] | None:
    """Smallest facet offset of the hull and the support value at its normal, or None."""
    hull = _hull(points)
    if hull is None:
        return None
    offsets = -hull.equations[:, -1]
    k = int(np.argmin(offsets))
    lower = float(offsets[k])
    normal = hull.equations[k, :-1]
    upper = float(np.max(points @ normal))
    if lower <= 0 or upper - lower > 1e-9 * max(upper, 1e-300):
        return None  # Qhull's facet does not support the points: do not trust it
    return lower, upper, tuple(float(x) for x in normal)


def _seed_points(grasp: Grasp, M: np.ndarray, combine: str, group: int) -> np.ndarray:
    """Scaled primitive wrenches of a fixed ``(16, 2)`` linearization (of one contact for sums)."""
    lin = grasp.linearize(16, 2)
    points = (M @ lin.W).T
    return points if combine == "max" else points[lin.contact_of_column == group]


def _zero(metric: str, J: int, K: int, L: float, exact: bool) -> Quality:
    return Quality(0.0, 0.0, 0.0, metric, J, K, L, exact, "not force-closure")


def _from_bracket(bracket: Any, metric: str, J: int, K: int, L: float, exact: bool,
                  tol: float) -> Quality:
    message = ""
    if not bracket.converged:
        message = (
            f"{metric} bracket stopped at its {bracket.stop} bound at relative gap "
            f"{(bracket.upper - bracket.lower) / bracket.upper:.2g} > tol {tol:.2g} "
            f"after {bracket.n_lps} LPs and {bracket.seconds:.3g} s"
        )
        warnings.warn(message, GripbenchWarning, stacklevel=3)
    lower = max(bracket.lower, 0.0)
    return Quality(
        0.5 * (lower + bracket.upper), lower, bracket.upper, metric, J, K, L, exact,
        "bracket", bracket.n_lps, tuple(float(x) for x in bracket.direction),
        bracket.stop, message,
    )


def _failed(metric: str, J: int, K: int, L: float, exact: bool, exc: Exception) -> Quality:
    """Return the result of a bracket whose LPs failed: no value, the reason (and warn)."""
    message = f"{metric} bracket failed: {exc}"
    warnings.warn(message, GripbenchWarning, stacklevel=3)
    return Quality(float("nan"), 0.0, float("inf"), metric, J, K, L, exact, "bracket",
                   stop="solver_failed", message=message)


def grasp_quality(
    grasp: Grasp,
    metric: Literal["epsilon", "epsilon_linf", "volume", "min_friction", "min_force"] = "epsilon",
    torque_scale: float | None = None,
    J: int = 10,
    K: int = 1,
    exact: bool = False,
    tol: float = 1e-6,
    center: Any = None,
    max_boxes: int = 20000,
    w_ext: Any = None,
    time_limit: float | None = DEFAULT_TIME_LIMIT,
    progress: bool | None = None,
    gradient: bool = False,
) -> Quality:
    """Compute the Ferrari-Canny quality of a grasp, linearized at ``(J, K)`` or exact.

    Parameters
    ----------
    grasp : Grasp
    metric : {"epsilon", "epsilon_linf", "volume", "min_friction", "min_force"}
        See the module docstring: L1 epsilon (unit total normal force), L-infinity epsilon
        (each normal force at most 1), or the volume of the linearized L1 wrench set;
        ``"min_friction"`` and ``"min_force"`` see ``w_ext``.
    torque_scale : float, optional
        The length ``L`` of ``[f; tau / L]``, in the unit of the contact positions. Default:
        the largest distance of a contact from ``center``; pass one ``L`` for all the grasps
        of an object to compare them.
    J, K : int
        Linearization resolution (for ``exact``: one inscribed polytope of the bracket).
    exact : bool
        Bracket the metric of the exact cones instead (not for ``volume``).
    tol : float
        Relative width ``(upper - lower) / upper`` at which a bracket stops, in ``(0, 1)``.
    center : array_like (3,), optional
        The point torques are taken about (default: the origin of the object frame).
    max_boxes : int
        Cap on the bracket's LPs (an integer >= 1); a bracket stopped there warns, stays
        valid and has ``stop == "max_boxes"``.
    w_ext : array_like (6,), optional
        For ``metric="min_force"``: the wrench to resist. ``"min_friction"`` and
        ``"min_force"`` are computed by :mod:`.min_friction` (exact or
        linearized at ``(J, K)``; ``torque_scale`` is NaN, ``n_lps`` counts its tests).
    time_limit : float or None
        Seconds a bracket runs at most (default 120; None: no limit); one stopped there
        warns, stays valid and has ``stop == "time_limit"``. docs/quality.md lists costs.
    progress : bool or None
        A progress bar (tqdm) while a bracket runs: None (default) on a terminal only.
    gradient : bool
        Attach the epsilon's gradient (``metric="epsilon"`` only): ``Quality.gradient`` and
        ``Quality.smooth`` (:func:`.epsilon_gradient.with_gradient`).

    Returns
    -------
    Quality
        ``value`` with ``lower <= metric <= upper``. Zero when the grasp is not
        force-closure (linearized at ``(J, K)``, or exactly for ``exact``).

    Raises
    ------
    InputError
        Unknown metric, bad ``tol``, ``max_boxes``, ``time_limit``, ``progress`` or
        ``torque_scale``, ``volume`` with ``exact``, an option the metric does not use
        (``w_ext`` but for ``min_force``; ``center`` or ``torque_scale`` for
        ``min_friction`` and ``min_force``).
    GripbenchError
        The volume at a resolution where Qhull is not reliable.

    A bracket whose LPs fail does not raise: its result has ``stop == "solver_failed"``,
    ``value`` nan, the bounds ``0`` and ``inf`` and the reason in ``message``.
    """
    if not isinstance(grasp, Grasp):
        raise InputError(f"grasp must be a gripbench.Grasp, got {type(grasp)!r}")
    if gradient:
        from gripbench.analysis.epsilon_gradient import with_gradient

        quality = grasp_quality(grasp, metric, torque_scale, J, K, exact, tol, center, max_boxes,
                                w_ext, time_limit, progress)
        return with_gradient(grasp, quality, torque_scale, center)
    if metric not in METRICS:
        raise InputError(f"unknown quality metric {metric!r}; known: {METRICS}")
    J, K = check_resolution(J, K)
    tol, max_boxes, time_limit, progress = check_bracket_options(tol, max_boxes, time_limit,
                                                                 progress)
    if metric in ("min_friction", "min_force"):
        from gripbench.analysis.min_friction import dataset_metric

        for name, value in (("center", center), ("torque_scale", torque_scale)):
            if value is not None:
                raise InputError(f"{name} is for the epsilons; metric={metric!r} does not use "
                                 f"it (min_force takes w_ext with its torque about the frame's "
                                 "origin)")

        r = dataset_metric(grasp, metric, w_ext=w_ext, exact=exact, J=J, K=K, tol=tol)
        return Quality(r.value, r.lower, r.upper, metric, J, K, float("nan"), exact, r.method,
                       r.tests)
    if w_ext is not None:
        raise InputError(f"w_ext is for metric='min_force'; {metric!r} is a property of the "
                         "grasp alone")
    L = _default_torque_scale(grasp, center) if torque_scale is None else as_scalar(
        torque_scale, "torque_scale", lower=0.0
    )
    M = wrench_scaling(L, center)
    points = (M @ grasp.primitive_wrenches(J, K)).T
    if metric == "volume":
        if exact:
            raise InputError("the volume is defined for the linearized wrench set only")
        return _volume(points, J, K, L)
    if exact:
        from gripbench.analysis.exact_closure import exact_force_closure_margin

        try:
            margin = exact_force_closure_margin(grasp)
        except SolverError as exc:
            return _failed(metric, J, K, L, exact, exc)
        if not margin > 1e-9:
            return _zero(metric, J, K, L, exact)
    elif not force_closure(grasp, J=J, K=K):
        return _zero(metric, J, K, L, exact)

    from gripbench.analysis.support_bracket import bracket_min_support

    lin = grasp.linearize(J, K)
    if metric == "epsilon" and not exact:
        found = _qhull_epsilon(points)
        if found is not None:
            return Quality(found[0], found[0], found[1], metric, J, K, L, False, "qhull", 0,
                           found[2])
    combine = "max" if metric == "epsilon" else "sum"
    groups = [points] if combine == "max" else [
        points[lin.contact_of_column == i] for i in range(grasp.m)
    ]
    if exact:
        Gs = np.einsum("ij,mjk->mik", M, grasp.contact_matrix_stack)
        oracle = _exact_oracle(Gs, grasp.models, combine)
    else:
        oracle = _polytope_oracle(groups, combine)
    if exact:
        groups = [np.vstack([g, _seed_points(grasp, M, combine, i)]) for i, g in enumerate(groups)]
    label = f"{metric}{' exact' if exact else ''}"
    try:
        with bracket_progress(progress, max_boxes, label) as show:
            bracket = bracket_min_support(
                groups, oracle, combine=combine,  # type: ignore[arg-type]  # "max" or "sum"
                tol=tol, exact_model=not exact, max_boxes=max_boxes, time_limit=time_limit,
                progress=show,
            )
    except SolverError as exc:
        return _failed(metric, J, K, L, exact, exc)
    return _from_bracket(bracket, metric, J, K, L, exact, tol)


def _volume(points: np.ndarray, J: int, K: int, L: float) -> Quality:
    if wrench_rank(points.T) < 6:
        return Quality(0.0, 0.0, 0.0, "volume", J, K, L, False, "qhull")
    hull = _hull(points)
    if hull is None:
        raise GripbenchError(
            f"the wrench-set volume is not computed reliably for {len(points)} primitive "
            f"wrenches (Qhull limit {QHULL_MAX_POINTS}); use a coarser (J, K)"
        )
    vol = float(hull.volume)
    return Quality(vol, vol, vol, "volume", J, K, L, False, "qhull")
