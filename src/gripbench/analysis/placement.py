"""Contact placement by projected gradient steps on a sphere, from gripbench's gradients.

A grasp on a sphere (centre ``c``, radius ``R``, inward normals) is moved contact by contact
along the surface. A displacement ``delta = a o + b t`` in a contact's tangent plane moves
its position by ``delta`` and turns its frame, ``d n = -delta / R``: a turn of ``-a / R``
about ``t`` and of ``b / R`` about ``o`` (:mod:`~.grasp_derivatives`), so
the gradient on the surface is

    g = (dV/dr . o - dV/dalpha_t / R) o + (dV/dr . t + dV/dalpha_o / R) t.

A step moves each contact by ``-eta g`` (``+eta g`` to raise the objective) and projects
it back onto the sphere (normal inward, tangent carried over); a step that does not improve
the objective, or loses force closure, is halved (backtracking), so every accepted grasp
is better than the last. Two objectives are built in: the largest optimal total normal
force over a list of wrenches (Danskin: the gradient at the worst wrench,
:func:`peak_force`) and the epsilon (:func:`epsilon_quality`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gripbench.errors import InputError
from gripbench.model.contact import Contact
from gripbench.model.grasp import Grasp

__all__ = ["Evaluation", "PlacementRun", "epsilon_quality", "peak_force", "sphere_steps",
           "surface_gradient"]


@dataclass
class Evaluation:
    """One objective evaluation: its value, gradient (``positions``, ``normals``) and times."""

    value: float
    gradient: dict[str, np.ndarray] | None
    solve_time: float = 0.0
    gradient_time: float = 0.0
    feasible: bool = True


@dataclass
class PlacementRun:
    """The accepted grasps of a run, their objective values and per-step times."""

    grasps: list[Grasp] = field(default_factory=list)
    values: list[float] = field(default_factory=list)
    solve_times: list[float] = field(default_factory=list)
    gradient_times: list[float] = field(default_factory=list)
    rejected: int = 0


def surface_gradient(grasp: Grasp, gradient: dict[str, np.ndarray], radius: float
                     ) -> np.ndarray:
    """Return the gradient along the sphere's surface of each contact, (m, 3) world vectors."""
    out = np.zeros((grasp.m, 3))
    for i, c in enumerate(grasp.contacts):
        dr, dn = gradient["positions"][i], gradient["normals"][i]
        g_o = dr @ c.tangent - dn[1] / radius
        g_t = dr @ c.binormal + dn[0] / radius
        out[i] = g_o * c.tangent + g_t * c.binormal
    return out


def _moved(grasp: Grasp, center: np.ndarray, radius: float, step: np.ndarray) -> Grasp:
    contacts = []
    for c, d in zip(grasp.contacts, step):
        u = c.position + d - center
        u /= np.linalg.norm(u)
        n = -u
        o = c.tangent - (c.tangent @ n) * n
        contacts.append(Contact(position=center + radius * u, normal=n,
                                tangent=o / np.linalg.norm(o), model=c.model))
    return Grasp(contacts)


def sphere_steps(grasp: Grasp, center: Any, radius: float,
                 evaluate: Callable[[Grasp], Evaluation], n_steps: int = 10,
                 step: float = 1.0, maximize: bool = False, min_step: float = 1e-6
                 ) -> PlacementRun:
    """Run projected gradient steps of the contacts along a sphere with backtracking.

    Parameters
    ----------
    grasp : Grasp
        The start; its contacts must lie on the sphere with inward normals.
    center, radius
        The sphere.
    evaluate : callable
        ``Grasp -> Evaluation`` (:func:`peak_force`, :func:`epsilon_quality` or your own).
    n_steps : int
        Accepted steps to take at most.
    step : float
        The first step length (in the length unit), for the contact moving the most.
    maximize : bool
        Raise the objective instead of lowering it.
    min_step : float
        Stop when backtracking brings the step below this.

    Returns
    -------
    PlacementRun
    """
    c0 = np.asarray(center, dtype=float)
    for c in grasp.contacts:
        if abs(np.linalg.norm(c.position - c0) - radius) > 1e-6 * radius or \
                np.linalg.norm(c.normal + (c.position - c0) / radius) > 1e-6:
            raise InputError("every contact must lie on the sphere with an inward normal")
    sign = 1.0 if maximize else -1.0
    run = PlacementRun()
    current = evaluate(grasp)
    if not current.feasible or current.gradient is None:
        raise InputError("the start grasp has no objective value and gradient")
    run.grasps.append(grasp)
    run.values.append(current.value)
    run.solve_times.append(current.solve_time)
    run.gradient_times.append(current.gradient_time)
    eta = step
    for _ in range(n_steps):
        g = surface_gradient(grasp, current.gradient, radius)
        size = float(np.linalg.norm(g, axis=1).max())
        if size == 0.0:
            break
        while eta >= min_step:
            trial = _moved(grasp, c0, radius, sign * eta * g / size)
            found = evaluate(trial)
            better = found.value > current.value if maximize else found.value < current.value
            if found.feasible and found.gradient is not None and better:
                grasp, current = trial, found
                run.grasps.append(grasp)
                run.values.append(found.value)
                run.solve_times.append(found.solve_time)
                run.gradient_times.append(found.gradient_time)
                eta *= 1.5
                break
            run.rejected += 1
            eta *= 0.5
        else:
            break
    return run


def peak_force(wrenches: Any, formulation: str = "socp", **options: Any
               ) -> Callable[[Grasp], Evaluation]:
    """Return the objective ``max_k V(grasp, w_k)``: the largest optimal total normal force.

    Its (sub)gradient is the sensitivity at the worst wrench (Danskin). ``solve_time`` of
    an evaluation is the mean time of one solve, ``gradient_time`` that of the one
    sensitivity (its own re-solve included).
    """
    W = np.atleast_2d(np.asarray(wrenches, dtype=float))

    def evaluate(grasp: Grasp) -> Evaluation:
        from gripbench.programs import compile as compile_problem

        problem = compile_problem(grasp, formulation, **options)
        start = time.perf_counter()
        sols = problem.solve_many(W)
        solve_time = (time.perf_counter() - start) / len(W)
        if not all(s.found for s in sols):
            return Evaluation(float("inf"), None, solve_time, feasible=False)
        values = np.array([s.objective for s in sols])
        k = int(np.argmax(values))
        start = time.perf_counter()
        sens = problem.sensitivity(W[k], wrt=("positions", "normals"), solution=sols[k])
        gradient_time = time.perf_counter() - start
        if not sens.found:
            return Evaluation(float(values[k]), None, solve_time, gradient_time, False)
        return Evaluation(float(values[k]), sens.d_value, solve_time, gradient_time)

    return evaluate


def epsilon_quality(torque_scale: float, exact: bool = True, **options: Any
                    ) -> Callable[[Grasp], Evaluation]:
    """Return the objective ``epsilon(grasp)`` (L1, at a fixed torque scale) with its gradient.

    ``solve_time`` is the time of the epsilon alone, ``gradient_time`` that of the
    gradient beyond it.
    """

    def evaluate(grasp: Grasp) -> Evaluation:
        from gripbench.analysis.quality import grasp_quality

        start = time.perf_counter()
        plain = grasp_quality(grasp, torque_scale=torque_scale, exact=exact, **options)
        solve_time = time.perf_counter() - start
        if plain.value <= 0:
            return Evaluation(0.0, None, solve_time, feasible=False)
        from gripbench.analysis.epsilon_gradient import with_gradient

        start = time.perf_counter()
        q = with_gradient(grasp, plain, torque_scale, options.get("center"))
        gradient_time = time.perf_counter() - start
        return Evaluation(float(q.value), q.gradient, solve_time, gradient_time)

    return evaluate
