"""Check given contact forces: equilibrium, cones, and how far above the least squeeze they are.

:func:`check_forces` takes forces from anywhere (a simulator, a controller, a paper's table)
and reports what gripbench would say of them as a solution: the equilibrium residual
``G f + w_ext`` (force and torque apart, absolute and relative), each contact's cone
violation and friction margin, the given forces' total and largest normal force and
``norm2``, and the exact optima of the same wrench (the SOCP, ``formulation="socp"``) with
the ratios given / optimal. ``squeeze`` is the given total normal force over the least one:
how much internal force the given distribution applies beyond what the wrench needs.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gripbench.errors import InputError, UnknownNameError
from gripbench.model.grasp import Grasp
from gripbench.programs.objectives import OBJECTIVES, objective_value
from gripbench.programs.solution import Status
from gripbench.validation import as_finite_array, as_wrench
from gripbench.verify import Tolerances, Verifier, verify_forces

__all__ = ["SIM_TOLERANCES", "ForceCheck", "check_forces", "friction_margins",
           "relative_residuals"]

SIM_TOLERANCES = Tolerances(residual=1e-4, cone=1e-4)
"""Tolerances :meth:`gripbench.sim.SimGrasp.check` uses by default: a simulator's contact
forces come from an iterative solver stopped at its own tolerance, not at round-off."""

_TINY = 1e-300


def friction_margins(grasp: Grasp, forces: np.ndarray) -> np.ndarray:
    """Return each contact's friction margin ``(f_n - need) / f_n`` (m,).

    ``need`` is the least normal force the contact's cone requires for the force's
    tangential and spin parts (for the built-in models: ``|f_t| / mu``, plus or combined with
    ``|f_s| / mu_s``), and ``inf`` when the force has a part the model does not transmit (a
    tangential force on a frictionless contact, a spin moment on a hard finger). 1 means no
    friction used, 0 on the cone's surface, negative outside: the margin is negative exactly
    when the force lies outside its cone. A contact with ``f_n <= 0`` has margin 1 when it
    transmits nothing, else ``-inf``.
    """
    out = np.empty(grasp.m)
    for i, (model, f) in enumerate(zip(grasp.models, forces)):
        parts = np.where(model.transmits, f, 0.0)
        if np.any(parts[1:] != f[1:]):
            need = math.inf
        else:
            parts[0] = 0.0
            need = float(model.cone_violation(parts))
        if f[0] > 0:
            out[i] = (f[0] - need) / f[0]
        else:
            out[i] = 1.0 if need == 0 and f[0] == 0 else -math.inf
    return out


@dataclass(frozen=True)
class ForceCheck:
    """What :func:`check_forces` found; ``ok`` is the verdict, the rest says why.

    Attributes
    ----------
    ok : bool
        Balanced and inside every exact cone, within ``tol`` (:func:`gripbench.verify_forces`).
    residual : ndarray (6,)
        ``G f + w_ext``, in the caller's units (torque about the object frame's origin).
    force_residual, torque_residual : float
        Norms of its force and torque parts.
    force_residual_rel, torque_residual_rel : float
        The residual relative to its scale, as the verification that decides ``ok`` has it
        (:func:`relative_residuals`: torques about the contacts' centroid, so neither the
        units nor the frame's origin change them); ``ok`` needs the larger within
        ``tol.residual``.
    cone_violation : ndarray (m,)
        How far each contact force lies outside its exact cone, in force units (0 inside).
    violating : tuple of int
        Contacts whose violation exceeds ``tol.cone`` times the verification's force scale
        (``max(|total normal force|, max |f|)``): exactly the contacts that fail ``ok``'s
        cone criterion.
    friction_margin : ndarray (m,)
        See :func:`friction_margins`.
    total_normal_force, max_normal_force, norm2 : float
        Of the given forces (``norm2`` with the spin moment divided by ``spin_scale``).
    given : dict
        Objective name -> the given forces' value of it.
    optimal : dict
        Objective name -> the exact optimum for ``w_ext`` (``inf`` when no forces in the
        cones balance it, ``nan`` when the solver failed; see ``notes``).
    ratio : dict
        Objective name -> given / optimal.
    squeeze : float
        ``ratio["sum_normal"]``: given total normal force over the least one.
    reasons : tuple of str
        Why ``ok`` is False (empty when it is True).
    notes : tuple of str
    """

    ok: bool
    residual: np.ndarray
    force_residual: float
    torque_residual: float
    force_residual_rel: float
    torque_residual_rel: float
    cone_violation: np.ndarray
    violating: tuple[int, ...]
    friction_margin: np.ndarray
    total_normal_force: float
    max_normal_force: float
    norm2: float
    given: dict[str, float]
    optimal: dict[str, float]
    ratio: dict[str, float]
    squeeze: float
    forces: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 4)))
    reasons: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()

    def __str__(self) -> str:
        """Return a short table: verdict, residual, one row per contact, the optima."""
        verdict = "ok: balanced and inside every cone" if self.ok else (
            "NOT ok: " + "; ".join(self.reasons or ("see the numbers",)))
        lines = [
            f"ForceCheck  {verdict}",
            f"residual    force {self.force_residual:.3g} (rel {self.force_residual_rel:.2g}), "
            f"torque {self.torque_residual:.3g} (rel {self.torque_residual_rel:.2g})",
            f"{'contact':>7} {'f_n':>10} {'|f_tan|':>10} {'f_s':>10} {'margin':>8} "
            f"{'violation':>10}",
        ]
        for i, f in enumerate(self.forces):
            flag = "  <- outside its cone" if i in self.violating else ""
            lines.append(f"{i:>7} {f[0]:>10.4g} {math.hypot(f[1], f[2]):>10.4g} "
                         f"{f[3]:>10.3g} {self.friction_margin[i]:>8.3f} "
                         f"{self.cone_violation[i]:>10.2g}{flag}")
        lines.append(f"{'objective':<11} {'given':>10} {'optimal':>10} {'given/opt':>10}")
        for name in self.given:
            lines.append(f"{name:<11} {self.given[name]:>10.4g} {self.optimal[name]:>10.4g} "
                         f"{self.ratio[name]:>10.4g}")
        lines.append(f"squeeze     {self.squeeze:.4g} (given total normal force / least)")
        lines.extend(f"note        {n}" for n in self.notes)
        return "\n".join(lines)


def _unit(forces: np.ndarray, w: np.ndarray) -> float:
    """One force unit for the norms (their squares then neither overflow nor underflow)."""
    unit = max(float(np.abs(forces).max(initial=0.0)), float(np.abs(w).max()))
    return unit if unit > 0 else 1.0


def relative_residuals(verifier: Verifier, forces: np.ndarray, w: np.ndarray
                       ) -> tuple[float, float]:
    """Return the force and torque residuals relative to their scales, as ``verifier`` has them.

    The criteria of :class:`gripbench.verify.Verifier`: torques about the contacts'
    centroid ``c``, the wrench's own scale ``S = max(||F_ext||, ||T_ext|| / L)`` with ``L``
    the verifier's :attr:`~gripbench.verify.Verifier.length`, and ``||r_F|| / S`` and
    ``||r_T|| / (L S)``; the larger of the two is the residual the verification compares
    with ``tol.residual`` (beside its round-off allowance). 0 for an exactly zero residual.
    """
    per = np.einsum("mij,mj->mi", verifier.stack, forces)  # (m, 6), about the centroid
    w_c = verifier.shift @ w
    r = per.sum(axis=0) + w_c
    length = verifier.length
    scale = max(float(np.linalg.norm(w_c[:3])), float(np.linalg.norm(w_c[3:])) / length)
    r_f, r_t = float(np.linalg.norm(r[:3])), float(np.linalg.norm(r[3:]))
    return r_f / (scale + _TINY), r_t / (length * scale + _TINY)


def _ratio(given: float, optimal: float) -> float:
    if not math.isfinite(optimal):
        return math.nan
    if optimal > 0:
        return given / optimal
    return 1.0 if given == 0 else math.inf


def _optima(grasp: Grasp, w: np.ndarray, names: list[str], spin_scale: float,
            notes: list[str]) -> dict[str, float]:
    if not np.any(w):
        return dict.fromkeys(names, 0.0)
    from gripbench.programs import solve  # loads Clarabel on first use

    out = {}
    for name in names:
        options: dict[str, Any] = {"spin_scale": spin_scale} if name == "norm2" else {}
        sol = solve(grasp, w, "socp", None, objective=name, **options)
        if sol.found:
            out[name] = float(sol.objective)
        elif sol.status is Status.UNBALANCEABLE:
            out[name] = math.inf
            notes.append(f"{name}: no forces in the cones balance w_ext (unbalanceable)")
        else:
            out[name] = math.nan
            notes.append(f"{name}: the exact SOCP failed ({sol.status}: {sol.message})")
    return out


def check_forces(
    grasp: Grasp,
    forces: Any,
    w_ext: Any,
    *,
    objectives: Iterable[str] = ("sum_normal",),
    tol: Tolerances | None = None,
    spin_scale: float = 1.0,
) -> ForceCheck:
    """Check given contact forces against equilibrium, the exact cones and the optima.

    Parameters
    ----------
    grasp : Grasp
    forces : array_like (m, 4)
        ``[f_n, f_o, f_t, f_s]`` per contact, on the object, in each contact's frame.
    w_ext : array_like (6,)
        External wrench on the object; the forces should supply ``-w_ext``.
    objectives : iterable of str
        Objectives (``"sum_normal"``, ``"max_normal"``, ``"norm2"``) whose exact optima the
        forces are compared with; ``"sum_normal"`` is always included (for ``squeeze``).
    tol : Tolerances, optional
        For ``ok`` and ``violating``; default ``gb.Tolerances()``.
    spin_scale : float
        The length dividing the spin moment in ``norm2``.

    Returns
    -------
    ForceCheck

    Raises
    ------
    InputError
        Not a grasp, forces or wrench of the wrong shape or not finite, an unknown objective,
        ``tol`` not a ``Tolerances``.
    """
    if not isinstance(grasp, Grasp):
        raise InputError(f"check_forces needs a gripbench.Grasp, got {type(grasp)!r}")
    f = as_finite_array(forces, (grasp.m, 4), "forces")
    w = as_wrench(w_ext)
    if tol is None:
        tol = Tolerances()
    elif not isinstance(tol, Tolerances):
        raise InputError(f"tol must be a gripbench.Tolerances, got {tol!r}")
    if isinstance(objectives, str):
        objectives = (objectives,)
    try:
        asked = list(objectives)
    except TypeError:
        raise InputError(f"objectives must be objective names, got {objectives!r}") from None
    names = ["sum_normal"]
    for name in asked:
        if not isinstance(name, str):
            raise InputError(f"objectives must be objective names, got {name!r}")
        if name not in OBJECTIVES:
            raise UnknownNameError(f"unknown objective {name!r}; known: {', '.join(OBJECTIVES)}")
        if name not in names:
            names.append(name)
    verification = verify_forces(grasp, w, f, tol=tol)
    residual = grasp.wrench(f) + w
    unit = _unit(f, w)
    fr, tr = (unit * float(np.linalg.norm(residual[k] / unit)) for k in (slice(3), slice(3, 6)))
    fr_rel, tr_rel = relative_residuals(Verifier(grasp, tol), f / unit, w / unit)
    violation = np.array([float(mdl.cone_violation(fi)) for mdl, fi in zip(grasp.models, f)])
    total = float(f[:, 0].sum())
    # the verification's scale: a violation it accepts is not named, one it rejects is
    scale = max(abs(total), float(np.abs(f).max(initial=0.0))) + _TINY
    violating = tuple(int(i) for i in np.flatnonzero(violation > tol.cone * scale))
    notes: list[str] = []
    given = {name: objective_value(f, name, spin_scale) for name in names}
    optimal = _optima(grasp, w, names, spin_scale, notes)
    ratio = {name: _ratio(given[name], optimal[name]) for name in names}
    return ForceCheck(
        ok=bool(verification.ok),
        residual=residual,
        force_residual=fr,
        torque_residual=tr,
        force_residual_rel=fr_rel,
        torque_residual_rel=tr_rel,
        cone_violation=violation,
        violating=violating,
        friction_margin=friction_margins(grasp, f),
        total_normal_force=total,
        max_normal_force=float(f[:, 0].max()),
        norm2=objective_value(f, "norm2", spin_scale),
        given=given,
        optimal=optimal,
        ratio=ratio,
        squeeze=ratio["sum_normal"],
        forces=f,
        reasons=tuple(verification.reasons),
        notes=tuple(notes),
    )
