"""Sensitivities of a force distribution: the optimum's gradient and the forces' Jacobian.

``sensitivity(problem, w_ext, wrt)`` differentiates the answer of a compiled problem with
respect to the external wrench, the contact positions, the contact normals (rotations of
each contact frame about its two tangent axes ``o`` and ``t``) and the friction
coefficients ``mu`` and ``mu_s``:

* ``d_value[name]``, the gradient of the optimal objective, from the envelope theorem with
  the optimal multipliers (``d V / d w_ext`` is the equalities' multiplier; the geometry
  and friction enter through ``G_i D_i``, see :mod:`~.sensitivity_model`);
* ``d_forces[name]``, the Jacobian of the optimal forces, from the implicit function
  theorem on the KKT conditions (:mod:`~.conic_ift`): exact for the
  SOCP with every objective, on the optimal basis of the LPs and the active set of the QP.

The multipliers come from one re-solve of the same program with Clarabel at tight
tolerances (kept per problem, only ``b`` updated; the backends do not expose theirs),
checked against the problem's verified answer: the re-solve must agree with its value and
forces. Where the re-solve stops short, or with ``reuse=True`` first, they come from the
answer itself: its forces fix the program's primal point, complementarity and stationarity
its multipliers, Newton steps polish the pair to round-off
(:mod:`~.warm_start`).
"""

from __future__ import annotations

import time
import weakref
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gripbench.analysis.conic_ift import envelope, ift_jacobian, polish, solve_cone_program
from gripbench.analysis.sensitivity_model import PARAMETERS, SensitivityModel, form_of
from gripbench.analysis.warm_start import point_from_forces
from gripbench.errors import InputError
from gripbench.programs.solution import Solution

__all__ = ["DEFAULT_WRT", "Sensitivity", "compute_sensitivity", "parse_wrt"]

DEFAULT_WRT = ("wrench", "positions", "normals", "friction")
"""Parameters differentiated by default (``"friction"``: ``mu`` and ``mu_s``)."""

AGREEMENT = 1e-6
"""Relative disagreement between the problem's answer and the re-solve that is noted."""

_MODELS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_CLOSURE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


@dataclass
class Sensitivity:
    """Derivatives of one force distribution.

    Attributes
    ----------
    status : str
        ``"optimal"`` when derivatives were taken; else why not: the solution's status
        (``"unbalanceable"``, ...), ``"not_force_closure"``, ``"zero_wrench"`` or
        ``"solver_failed"`` (the tight re-solve failed).
    value : float
        The optimum (the problem's verified objective), nan without derivatives.
    d_value : dict of str to ndarray
        Gradient of the optimum: ``"wrench"`` (6,), ``"positions"`` (m, 3), ``"normals"``
        (m, 2), ``"mu"`` (m,), ``"mu_s"`` (m,).
    d_forces : dict of str to ndarray
        Jacobian of the optimal forces, (m, 4) followed by the parameter's shape.
    forces : ndarray (m, 4) or None
        The forces differentiated (the tight re-solve's, equal to the solution's).
    smooth : bool
        False where the derivative does not exist at this point (strict complementarity
        failing, a degenerate basis, a singular KKT system, non-unique optimal forces); the
        arrays are then a one-sided derivative or a subgradient at best, as ``notes`` say.
    notes : tuple of str
    margin : float
        Distance of the solution from the nearest change of active set (the smallest
        distance of the KKT point from a kink of the cone projections, relative): steps in
        the parameters much smaller than it keep the derivative valid.
    solution : Solution or None
        The problem's answer.
    formulation, backend, objective : str
    time : float
        Seconds the sensitivity took beyond the solve (``time.perf_counter``).
    start : str
        Where the multipliers came from: ``"backend"`` (the solution's forces, completed
        and polished), ``"resolve"`` (Clarabel's tight re-solve), ``""`` without derivatives.
    """

    status: str
    value: float
    d_value: dict[str, np.ndarray] = field(default_factory=dict)
    d_forces: dict[str, np.ndarray] = field(default_factory=dict)
    forces: np.ndarray | None = None
    smooth: bool = False
    notes: tuple[str, ...] = ()
    margin: float = 0.0
    solution: Solution | None = None
    formulation: str = ""
    backend: str = ""
    objective: str = ""
    time: float = 0.0
    start: str = ""

    @property
    def found(self) -> bool:
        """Whether derivatives were taken (``status == "optimal"``)."""
        return self.status == "optimal"


def parse_wrt(wrt: Any) -> tuple[str, ...]:
    """Return the parameter names of ``wrt`` (``"friction"`` expanded), or an InputError."""
    if isinstance(wrt, str):
        wrt = (wrt,)
    try:
        items = list(wrt)
    except TypeError:
        raise InputError(f"wrt must be a parameter name or a sequence of them, got {wrt!r}"
                         ) from None
    known = (*PARAMETERS, "friction")
    names: list[str] = []
    for item in items:
        if not isinstance(item, str) or item not in known:
            raise InputError(f"unknown parameter {item!r} in wrt; known: {', '.join(known)}")
        for name in (("mu", "mu_s") if item == "friction" else (item,)):
            if name not in names:
                names.append(name)
    if not names:
        raise InputError(f"wrt names no parameter; known: {', '.join(known)}")
    return tuple(names)


def _model(problem: Any, form: str) -> SensitivityModel:
    model = _MODELS.get(problem)
    if model is None:
        model = SensitivityModel(problem.grasp, form, problem.objective, problem.J, problem.K,
                                 problem.spin_scale)
        _MODELS[problem] = model
    return model


def _force_closure(problem: Any, form: str) -> bool:
    known = _CLOSURE.get(problem)
    if known is None:
        if form == "exact":
            from gripbench.analysis.exact_closure import exact_force_closure_margin

            known = exact_force_closure_margin(problem.grasp) > 1e-9
        else:
            from gripbench.analysis.closure import force_closure

            known = bool(force_closure(problem.grasp, J=problem.J, K=problem.K))
        _CLOSURE[problem] = known
    return bool(known)


def compute_sensitivity(problem: Any, w_ext: Any, wrt: Any = DEFAULT_WRT,
                        solution: Solution | None = None, reuse: bool = False) -> Sensitivity:
    """Differentiate a compiled problem's answer for ``w_ext`` (see the module docstring).

    Parameters
    ----------
    problem : CompiledProblem
    w_ext : array_like (6,)
        The external wrench on the object.
    wrt : str or sequence of str
        Among ``"wrench"``, ``"positions"``, ``"normals"``, ``"friction"`` (``"mu"`` and
        ``"mu_s"``), ``"mu"``, ``"mu_s"``.
    solution : Solution, optional
        The problem's answer for ``w_ext`` when already solved (else it is solved here).
    reuse : bool
        True: start from the answer's own forces (:mod:`~.warm_start`:
        their multipliers from complementarity and stationarity, polished to round-off)
        and re-solve with Clarabel only where that does not reach round-off or cannot apply
        (the LPs' edges). False (the default, the faster on the flask: the backends' forces
        at their default tolerances need more Newton steps than Clarabel's tight re-solve
        costs): re-solve, and start from the answer's forces only where the re-solve stops
        short of "Solved". ``Sensitivity.start`` says which.

    Returns
    -------
    Sensitivity

    Raises
    ------
    InputError
        An unknown name in ``wrt``; a formulation or objective without sensitivities (the
        message names those with them); a ``solution`` that was not found.
    """
    names = parse_wrt(wrt)
    form = form_of(problem.formulation, problem.objective)
    meta = {"formulation": problem.formulation, "backend": problem.backend,
            "objective": problem.objective}
    if solution is None:
        solution = problem.solve(w_ext)
    elif not isinstance(solution, Solution):
        raise InputError(f"solution must be a gripbench.Solution, got {type(solution)!r}")
    elif not solution.found:
        raise InputError(
            f"a solution that was not found ({solution.status}: {solution.message}) has no "
            "derivative; solve the wrench first and pass a found solution, or none"
        )
    t_start = time.perf_counter()
    if not solution.found:
        return Sensitivity(str(solution.status), float("nan"), solution=solution,
                           notes=(f"no solution: {solution.message}",), **meta)
    model = _model(problem, form)
    if not _force_closure(problem, form):
        return Sensitivity("not_force_closure", float("nan"), solution=solution, notes=(
            "the grasp is not force-closure, so wrenches near this one may be unbalanceable: "
            "no gradient",), **meta)
    w = np.asarray(w_ext, dtype=float).reshape(6)
    unit = float(problem.wrench_scale(w)[0])
    if unit == 0.0:
        return Sensitivity("zero_wrench", 0.0, solution=solution, notes=(
            "the optimum is homogeneous in the wrench and has no derivative at w_ext = 0",),
            **meta)
    model.set_wrench(w / unit)
    prog = model.program
    assert solution.forces is not None  # found
    warm = point_from_forces(model, solution.forces / unit) if reuse else None
    start = "backend"
    if warm is None:
        csol = solve_cone_program(prog, keep=model.kept)
        if csol.status == "Solved":
            _, point = polish(prog, csol)
            start = "resolve"
        else:
            warm = None if reuse else point_from_forces(model, solution.forces / unit)
            if warm is None:
                return Sensitivity("solver_failed", float("nan"), solution=solution, notes=(
                    f"the tight re-solve for the multipliers stopped: Clarabel {csol.status}",
                    "and the solution's own forces did not polish to a KKT point"), **meta)
    if warm is not None:
        csol, point = warm
    degree = 2 if problem.objective == "norm2" else 1
    notes: list[str] = []
    smooth = True
    value_backend = float(solution.objective) / unit**degree
    if abs(csol.value - value_backend) > AGREEMENT * max(1.0, abs(value_backend)):
        notes.append(f"the problem's optimum {value_backend:.9g} and the tight re-solve's "
                     f"{csol.value:.9g} differ (relative to the wrench's unit)")
        smooth = False
    forces_u = model.forces(csol.x)
    gap = float(np.abs(forces_u - solution.forces / unit).max())
    if gap > 1e3 * AGREEMENT * max(1.0, float(np.abs(forces_u).max())):
        notes.append(f"the problem's forces and the re-solve's differ by {gap:.3g} (in the "
                     "wrench's unit): the optimal forces are not unique or the backend is "
                     "loose; derivatives are the re-solve's")
    directions, dA, db, dP = model.stacked(names)
    d_val = envelope(prog, csol, dP, dA, db)
    ift = ift_jacobian(prog, csol, dP, dA, db, point)
    if ift.kinks:
        smooth = False
        notes.append(f"strict complementarity fails in {len(ift.kinks)} cone row(s) "
                     "(a degenerate basis, a region boundary or a contact at its apex with a "
                     "multiplier on the dual cone's boundary): one-sided derivatives only")
    if ift.singular:
        fmap = model.force_map.reshape(-1, model.n)
        moves = max(float(np.abs(ift.null_x @ fmap.T).max(initial=0.0)),
                    float(np.abs(ift.null_z[:, :6]).max(initial=0.0)))
        if moves > 1e-7 or ift.inconsistency > 1e-7:
            smooth = False
            notes.append("the KKT system is singular (non-unique optimal forces or wrench "
                         "multipliers): the Jacobian is the least-squares one, a subgradient "
                         "at best")
        else:
            notes.append("the edge coefficients or the cone multipliers are not unique (a face "
                         "of more edges than its dimension, or more facets meeting at an edge "
                         "than needed), the forces and the wrench's multipliers are: their "
                         "derivatives stand")
    zero = np.flatnonzero(forces_u[:, 0] <= 1e-9 * max(1.0, float(forces_u[:, 0].max())))
    if zero.size:
        notes.append(f"contact(s) {zero.tolist()} carry no force; the derivative holds while "
                     "they stay off (smooth only if their multipliers are strictly inside)")
    d_value: dict[str, np.ndarray] = {}
    d_forces: dict[str, np.ndarray] = {}
    row = 0
    m = problem.grasp.m
    for name, (dA_k, _, _, shape) in directions.items():
        p = len(dA_k)
        sl = slice(row, row + p)
        row += p
        power = degree - 1 if name == "wrench" else degree
        d_value[name] = d_val[sl].reshape(shape) * unit**power
        df = model.force_derivative(name, csol.x, ift.dx[sl])
        d_forces[name] = df.reshape(m, 4, *shape) * (1.0 if name == "wrench" else unit)
        if name == "mu_s" and any(getattr(c.model, "mu_s", None) == 0.0
                                  for c in problem.grasp.contacts):
            smooth = False
            notes.append("a soft finger with mu_s = 0 is differentiated as a hard finger: its "
                         "mu_s entries are 0, not the one-sided derivative")
    return Sensitivity(
        "optimal", float(solution.objective), d_value, d_forces, forces_u * unit, smooth,
        tuple(notes), ift.margin, solution, time=time.perf_counter() - t_start, start=start,
        **meta,
    )
