"""The gradient of the Ferrari-Canny epsilon (L1) with respect to the contacts (Danskin).

``epsilon = min_{|u| = 1} h(u)``, ``h(u) = max_i h_i(u)``, ``h_i(u) = max_{phi in S_i}
u . M G_i phi`` (``S_i`` the unit-normal-force section of contact ``i``, exact or its
linearization's edges; ``M`` the wrench scaling ``[f; (tau - c x f) / L]``). At the
minimizing direction ``u*`` the point ``epsilon u*`` of the wrench set's boundary nearest
the origin is a convex combination ``sum_j beta_j M G_{i(j)} phi_j`` of support points
(the vertices of the minimizing facet, linearized; the contacts' exact support points at
``u*``, exact). Danskin's theorem gives

    d epsilon = sum_j beta_j u* . d(M G_{i(j)} phi_j)

with ``phi_j`` held at its maximizer: positions and normals enter through ``d G_i``
(:mod:`~.grasp_derivatives`), ``mu`` and ``mu_s`` through the section's
scaling (``phi = [1, mu a, mu b, mu_s c]``), and, when the torque scale ``L`` is the
default (the largest distance of a contact from the centre), through ``L``.

The derivative exists where the minimizer is unique: one facet attains the smallest offset
(linearized) and every support point carries a positive weight; ``smooth`` says so.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from scipy.optimize import nnls

from gripbench.analysis.grasp_derivatives import contact_matrix_derivatives, friction_scales
from gripbench.errors import InputError
from gripbench.model.contact_models import SoftFinger
from gripbench.model.grasp import Grasp
from gripbench.model.wrenches import wrench_scaling

__all__ = ["epsilon_gradient", "with_gradient"]

ACTIVE = 1e-7
"""Relative gap to the largest support value within which a support point is active."""


def _support_points(grasp: Grasp, M: np.ndarray, u: np.ndarray, exact: bool, J: int, K: int
                    ) -> tuple[list[int], list[np.ndarray], np.ndarray]:
    """Candidate support points: (contact, phi (4,)) and their support values ``u . M G phi``."""
    contacts, phis, values = [], [], []
    for i, c in enumerate(grasp.contacts):
        MG = M @ c.contact_matrix()
        coeff = MG.T @ u
        if exact:
            cand = _piece_phis(c.model, coeff)
        else:
            cand = list(np.asarray(c.model.edges(J, K), dtype=float))
        for phi in cand:
            contacts.append(i)
            phis.append(phi)
            values.append(float(coeff @ phi))
    return contacts, phis, np.array(values)


def _piece_phis(model: Any, coeff: np.ndarray) -> list[np.ndarray]:
    """Maximizers ``phi`` of the smooth pieces of a contact's support function at ``coeff``.

    One piece per contact (its closed-form support point), but two for the soft-linear
    model, whose support function ``max(mu r, mu_s |c_3|)`` is the larger of the rim's and
    the pole's: each is smooth on its own.
    """
    if isinstance(model, SoftFinger) and model.model == "linear" and model.mu_s > 0:
        r = float(np.hypot(coeff[1], coeff[2]))
        rim = np.array([1.0, 0.0, 0.0, 0.0])
        if r > 0:
            rim[1:3] = model.mu * coeff[1:3] / r
        pole = np.array([1.0, 0.0, 0.0, model.mu_s * float(np.sign(coeff[3]) or 1.0)])
        return [rim, pole]
    return [np.concatenate([[1.0], np.asarray(model.support_point(coeff[1:]), dtype=float)])]


def refine_direction(grasp: Grasp, M: np.ndarray, u0: np.ndarray) -> tuple[np.ndarray, float]:
    """Polish a near-minimizing direction of the exact ``h`` on the sphere (SLSQP).

    ``min t`` subject to ``h_p(u) <= t`` for every smooth piece ``p`` and ``|u| = 1``,
    started at ``u0`` (the bracket's direction); the pieces' gradients are ``M G_i phi_p``.
    Returns the direction and ``h`` there (an upper bound on epsilon, equal to it at the
    global minimizer the bracket located).
    """
    from scipy.optimize import minimize

    Bs = [M @ G for G in grasp.contact_matrix_stack]
    models = grasp.models

    def pieces(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        vals, grads = [], []
        for B, model in zip(Bs, models):
            coeff = B.T @ u
            for phi in _piece_phis(model, coeff):
                vals.append(float(coeff @ phi))
                grads.append(B @ phi)
        return np.array(vals), np.array(grads)

    def cons(x: np.ndarray) -> np.ndarray:
        return x[6] - pieces(x[:6])[0]

    def cons_jac(x: np.ndarray) -> np.ndarray:
        grads = pieces(x[:6])[1]
        return np.hstack([-grads, np.ones((len(grads), 1))])

    u0 = np.asarray(u0, dtype=float) / np.linalg.norm(u0)
    x0 = np.concatenate([u0, [pieces(u0)[0].max()]])
    res = minimize(
        lambda x: x[6], x0, jac=lambda x: np.eye(7)[6], method="SLSQP",
        constraints=[{"type": "ineq", "fun": cons, "jac": cons_jac},
                     {"type": "eq", "fun": lambda x: x[:6] @ x[:6] - 1.0,
                      "jac": lambda x: np.concatenate([2 * x[:6], [0.0]])}],
        options={"ftol": 1e-15, "maxiter": 200},
    )
    u = res.x[:6] / np.linalg.norm(res.x[:6])
    value = float(pieces(u)[0].max())
    if value > x0[6]:  # never worse than the start
        return u0, float(x0[6])
    return u, value


def _weights(points: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, float]:
    """``beta >= 0``, ``sum beta = 1`` with ``points' beta = target`` (least squares), residual."""
    rows = np.vstack([points.T, np.ones(len(points))])
    rhs = np.concatenate([target, [1.0]])
    scale = max(float(np.abs(rows).max()), 1.0)
    beta, resid = nnls(rows / scale, rhs / scale)
    return beta, float(resid)


def _facet_tie(points: np.ndarray, eps: float) -> bool:
    """Whether two distinct hull facets attain the smallest offset (linearized epsilon)."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        hull = ConvexHull(points)
    except QhullError:  # pragma: no cover - the quality itself came from this hull
        return True
    offsets = -hull.equations[:, -1]
    near = hull.equations[offsets <= eps * (1.0 + 1e-7) + 1e-15, :-1]
    distinct = np.unique(np.round(near, 7), axis=0)
    return len(distinct) > 1


def epsilon_gradient(grasp: Grasp, direction: Any, epsilon: float, torque_scale: float,
                     center: Any = None, exact: bool = False, J: int = 10, K: int = 1,
                     scale_is_default: bool = False) -> tuple[dict[str, np.ndarray], bool,
                                                              tuple[str, ...]]:
    """Return ``(gradient, smooth, notes)`` of the L1 epsilon at its minimizing direction.

    Parameters
    ----------
    grasp : Grasp
    direction : array_like (6,)
        The minimizing unit direction ``u*`` (``Quality.direction``).
    epsilon : float
        The epsilon (``> 0``; for ``exact``, replaced by ``h`` at the polished direction).
    torque_scale : float
        ``L`` of the scaling.
    center : array_like (3,), optional
        The torque centre (default: the origin).
    exact, J, K
        Exact sections, or the linearization at ``(J, K)``.
    scale_is_default : bool
        ``L`` was the default (largest distance of a contact from the centre), so it moves
        with the contacts and its derivative is included.

    Returns
    -------
    gradient : dict
        ``"positions"`` (m, 3), ``"normals"`` (m, 2), ``"mu"`` (m,), ``"mu_s"`` (m,).
    smooth : bool
    notes : tuple of str
    """
    u = np.asarray(direction, dtype=float)
    u = u / np.linalg.norm(u)
    M = wrench_scaling(torque_scale, center)
    if exact:
        u, epsilon = refine_direction(grasp, M, u)
    contacts, phis, values = _support_points(grasp, M, u, exact, J, K)
    top = float(values.max())
    active = np.flatnonzero(values >= top - ACTIVE * max(abs(top), 1e-300))
    Gs = grasp.contact_matrix_stack
    points = np.array([M @ Gs[contacts[j]] @ phis[j] for j in active])
    beta, resid = _weights(points, epsilon * u)
    notes: list[str] = []
    smooth = True
    if resid > 1e-6 * max(epsilon, 1e-300):
        smooth = False
        notes.append(f"the support points at the direction do not span its nearest boundary "
                     f"point (residual {resid:.2g}): the direction is not the minimizer to "
                     "the accuracy asked for")
    used = beta > 1e-9
    if (~used).any():
        smooth = False
        notes.append(f"{int((~used).sum())} active support point(s) carry no weight: the "
                     "minimizer sits on a boundary of its face (a one-sided derivative)")
    if not exact and _facet_tie((M @ grasp.primitive_wrenches(J, K)).T, epsilon):
        smooth = False
        notes.append("two facets attain the smallest offset: the minimizer is not unique, the "
                     "gradient is one facet's (a subgradient)")
    if exact:
        notes.append("exact: the bracket's direction polished by SLSQP; its uniqueness is "
                     "not certified (the bracket locates the global minimum to its tol)")
    m = grasp.m
    grad = {"positions": np.zeros((m, 3)), "normals": np.zeros((m, 2)), "mu": np.zeros(m),
            "mu_s": np.zeros(m)}
    c0 = np.zeros(3) if center is None else np.asarray(center, dtype=float)
    d_scale = 0.0
    for j, b in zip(active, beta):
        if b <= 0.0:
            continue
        i, phi = contacts[j], phis[j]
        d_pos, d_rot = contact_matrix_derivatives(grasp.contacts[i])
        grad["positions"][i] += b * np.einsum("r,krc,c->k", u, M[None] @ d_pos, phi)
        grad["normals"][i] += b * np.einsum("r,krc,c->k", u, M[None] @ d_rot, phi)
        d = friction_scales(grasp.contacts[i].model)
        w_phi = M @ Gs[i]
        if d[1] > 0:
            grad["mu"][i] += b * u @ w_phi @ np.array([0.0, phi[1] / d[1], phi[2] / d[1], 0.0])
        if d[3] > 0:
            grad["mu_s"][i] += b * u @ w_phi @ np.array([0.0, 0.0, 0.0, phi[3] / d[3]])
        d_scale -= b * float(u[3:] @ (w_phi @ phi)[3:]) / torque_scale
    if scale_is_default:
        arms = np.array([c.position - c0 for c in grasp.contacts])
        dist = np.linalg.norm(arms, axis=1)
        far = np.flatnonzero(dist >= dist.max() * (1.0 - 1e-12))
        if len(far) > 1:
            smooth = False
            notes.append("the default torque scale is attained by several contacts: pass "
                         "torque_scale for a gradient at a fixed scale")
        grad["positions"][far[0]] += d_scale * arms[far[0]] / dist[far[0]]
    return grad, smooth, tuple(notes)


def with_gradient(grasp: Grasp, quality: Any, torque_scale: float | None, center: Any) -> Any:
    """Return ``quality`` (a :class:`~gripbench.Quality`) with its epsilon's gradient attached."""
    if quality.metric != "epsilon":
        raise InputError(f"gradient=True is for metric='epsilon' (the L1 epsilon), not "
                         f"{quality.metric!r}")
    if quality.value <= 0 or quality.direction is None:
        return dataclasses.replace(quality, gradient={}, smooth=False, gradient_notes=(
            "the grasp is not force-closure: the epsilon is 0 and has no gradient",))
    eps = quality.value if not quality.exact else quality.upper
    grad, smooth, notes = epsilon_gradient(
        grasp, quality.direction, eps, quality.torque_scale, center, quality.exact,
        quality.J, quality.K, scale_is_default=torque_scale is None)
    return dataclasses.replace(quality, gradient=grad, smooth=smooth, gradient_notes=notes)
