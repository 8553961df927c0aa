"""The verification criteria for a grasp, per-grasp work done once: :class:`Verifier`.

One implementation of the criteria, for one wrench and for many: the compiled
:func:`.kernel.criteria` (numba, imported on the first verification). The verifier packs
the grasp once (:func:`.layout.pack_grasp`), each contact with the cone its model supplies
(:meth:`ContactModel.compiled_cone <gripbench.model.contact_models.ContactModel.compiled_cone>`);
a model without a compiled cone is verified by its own ``cone_violation``, evaluated here
and handed to the kernel. The tests keep a numpy and a contact-by-contact reference
(``tests/_verify_reference.py``) and compare them with the kernel.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from types import ModuleType
from typing import Any

import numpy as np

from gripbench.model.contact_models import CompiledCone, ContactModel
from gripbench.model.grasp import Grasp, centroid_shift
from gripbench.verify.layout import pack_grasp
from gripbench.verify.records import BatchVerification, Tolerances

__all__ = ["ROUND_OFF_ULPS", "OwnConeVerifier", "Verifier", "compiled_kernel"]

_ONE_POINT = 64 * float(np.finfo(float).eps)
"""Contacts whose distances from their centroid are below this share of their distance from
the frame's origin are at one point (the centroid of equal points is exact only up to
round-off)."""
ROUND_OFF_ULPS = 8.0
"""The round-off allowance is this many ulps (float64 epsilons) of the sizes of the terms the
equilibrium residual sums (see :class:`Verifier`)."""
_ROUND_OFF = ROUND_OFF_ULPS * float(np.finfo(float).eps)
_NO_COEFFICIENTS = np.empty(0)
_KERNEL: ModuleType | None = None


def compiled_kernel() -> ModuleType:
    """Return the compiled verification module :mod:`gripbench.verify.kernel` (imported once)."""
    global _KERNEL
    if _KERNEL is None:
        import gripbench.verify.kernel as kernel

        _KERNEL = kernel
    return _KERNEL


class Verifier:
    """gripbench's verification criteria for a grasp, per-grasp work done once.

    For a wrench ``w`` (6,), forces ``f`` (m, 4) and optional coefficients (N,):

    * the equilibrium residual is ``max(||r_F|| / S, ||r_T|| / (L S))`` where
      ``r = G f + w`` with torques taken about the contacts' centroid ``c``, ``L`` is
      :attr:`length` (the grasp's size about ``c``) and ``S = max(||F_ext||, ||T_ext|| / L)``
      the wrench's own scale (``T_ext`` the external torque about ``c``): neither the units
      nor a rigid motion of the grasp change it, and forces that squeeze hard cannot hide
      an imbalance;
    * the round-off allowance is ``ROUND_OFF_ULPS eps max(s_F / S, s_T / (L S))`` with
      ``s_F = ||F_ext|| + sum_i ||F_i||`` and
      ``s_T = ||T_ext|| + sum_i r_i ||F_i|| + sum_i |f_s,i|``, the sizes of the terms each
      part is summed from (``F_i`` is the force contact ``i`` applies at ``p_i``,
      ``r_i = ||p_i - c||``; when all contacts sit at one point, ``||p_i||``, the size of the
      round-off of their torques about ``c``): what float64 round-off of the given forces
      can explain. Equilibrium holds when ``residual <= tol.residual + allowance`` and
      ``allowance <= tol.residual``: forces whose round-off alone could exceed the
      tolerance (forces of 1e12 squeezing a unit wrench) cannot be verified;
    * the cone violation is the largest exact-cone violation of the contacts over
      ``max(|sum_i f_n,i|, max |f|)``;
    * the coefficient criterion is ``min(lambda, 0) / sum |lambda|`` (zeros do not change
      it, so a caller may pass only the nonzero coefficients).

    The wrenches are unit-free (divided by a force unit, as ``solve`` and ``solve_many`` do,
    or by :func:`~gripbench.verify.verify_forces`): the squares in the norms must neither
    overflow nor underflow. Entry points: :meth:`check_one`, :meth:`accepts` and
    :meth:`check_and_scale` for one wrench, :meth:`check_many` for a batch, and
    :meth:`reasons` to say why a verdict failed. A grasp with a model that has no compiled
    cone gets an :class:`OwnConeVerifier`, which evaluates that model's own cone first.
    """

    def __new__(cls, *args: Any, **kwargs: Any) -> Verifier:
        """Return an :class:`OwnConeVerifier` when a model of the grasp has no compiled cone.

        The arguments are ``__init__``'s; none (a copy, an unpickling) keeps ``cls``.
        """
        grasp = args[0] if args else kwargs.get("grasp")
        if cls is Verifier and isinstance(grasp, Grasp) \
                and any(model.compiled_cone() is None for model in grasp.models):
            cls = OwnConeVerifier
        return super().__new__(cls)

    def __init__(self, grasp: Grasp, tol: Tolerances | None = None) -> None:
        self.grasp = grasp
        self.tol = tol or Tolerances()
        # torques about the contacts' centroid: the verdict does not depend on the frame
        self.shift = centroid_shift(grasp)
        self.center = grasp.centroid
        self.stack = _stack_about(grasp, self.center)  # (m, 6, 4), torques about c
        self.m = grasp.m
        self.radius = np.array([float(np.linalg.norm(c.position - self.center))
                                for c in grasp.contacts])
        from_origin = np.array([float(np.linalg.norm(c.position)) for c in grasp.contacts])
        one_point = bool(self.radius.max() <= _ONE_POINT * from_origin.max())
        if one_point:  # one contact (or all at one
            # point, up to the mean's round-off): no lever arm about c; the torque scale then
            # takes the contacts' distances from the frame's origin
            self.radius = from_origin
        self.length = _torque_length(grasp, float(self.radius.max()), one_point)
        """The length ``L`` that turns a torque into a force (the grasp's size about ``c``)."""
        cones = [model.compiled_cone() for model in grasp.models]
        self.own_cones = _own_cone_groups(grasp.models, cones)
        """``[(model, contact indices)]`` of the models verified by their own cone_violation
        (empty but in an :class:`OwnConeVerifier`)."""
        self.packed = pack_grasp((self.tol.residual, self.tol.cone, self.tol.coefficient),
                                 self.center, self.length, _ROUND_OFF, cones, self.radius,
                                 self.stack)
        """The grasp and tolerances as the kernel reads them (:func:`.layout.pack_grasp`)."""
        self._verify_one: Any = None  # the kernel's functions once loaded
        self._verify_scaled: Any = None
        self._verify_many: Any = None

    def _load_kernel(self) -> None:
        kernel = compiled_kernel()
        self._verify_scaled = kernel.verify_scaled
        self._verify_many = kernel.verify_many
        self._verify_one = kernel.verify_one

    def check_one(
        self, w_ext: np.ndarray, forces: np.ndarray, coefficients: np.ndarray | None = None
    ) -> tuple[bool, float, float, float]:
        """Return ``(ok, total_normal_force, residual, cone_violation)`` for one wrench (6,).

        The forces are (m, 4), the coefficients (N,) or None; one compiled call
        (:func:`.kernel.verify_one`).
        """
        verify = self._verify_one
        if verify is None:
            self._load_kernel()
            verify = self._verify_one
        lam = _NO_COEFFICIENTS if coefficients is None else coefficients
        try:  # compiled for C-contiguous float64 arrays only
            return verify(w_ext, forces.reshape(-1), lam, self.packed, 0.0)
        except TypeError:
            return verify(_flat_floats(w_ext), _flat_floats(forces), _flat_floats(lam),
                          self.packed, 0.0)

    def accepts(
        self, w_ext: np.ndarray, forces: np.ndarray, coefficients: np.ndarray | None = None
    ) -> bool:
        """Return the verdict of :meth:`check_one` for one wrench (6,) and its forces (m, 4)."""
        return self.check_one(w_ext, forces, coefficients)[0]

    def check_and_scale(
        self, w_ext: np.ndarray, out: np.ndarray, n: int, unit: float
    ) -> tuple[bool, float, float, float]:
        """:meth:`check_one` of a flat answer ``out = [coefficients (n), forces (4m)]``, then scale.

        ``w_ext`` and ``out`` are unit-free (the wrench divided by its force unit
        ``unit``); when the verdict passes, ``out`` is multiplied by ``unit`` in place. One
        compiled call (:func:`.kernel.verify_scaled`) for a C-contiguous float64 ``out``;
        else :meth:`check_one` and numpy.
        """
        verify = self._verify_scaled
        if verify is None:
            self._load_kernel()
            verify = self._verify_scaled
        if out.flags.c_contiguous and out.dtype == np.float64:
            try:  # compiled for a C-contiguous float64 wrench only
                return verify(w_ext, out, n, unit, self.packed, 0.0)
            except TypeError:
                return verify(_flat_floats(w_ext), out, n, unit, self.packed, 0.0)
        verdict = self.check_one(w_ext, out[n:].reshape(self.m, 4), out[:n] if n else None)
        if verdict[0] and unit != 1.0:
            out *= unit
        return verdict

    def check_many(
        self,
        wrenches: np.ndarray,
        forces: np.ndarray,
        coefficients: np.ndarray | None = None,
    ) -> BatchVerification:
        """Verify forces (n, m, 4) against wrenches (n, 6); coefficients (n, N) or None.

        One compiled call (:func:`.kernel.verify_many`): each row's numbers are those
        :meth:`check_one` gives for it.
        """
        if self._verify_many is None:
            self._load_kernel()
        n = len(wrenches)
        W = np.ascontiguousarray(wrenches, dtype=np.float64).reshape(n, 6)
        F = np.ascontiguousarray(forces, dtype=np.float64).reshape(n, 4 * self.m)
        if coefficients is None:
            lam, checked = np.empty((n, 0)), False
        else:
            lam = np.ascontiguousarray(coefficients, dtype=np.float64)
            lam, checked = lam.reshape(n, lam.size // n if n else 0), True
        ok, total, residual, cone, allowance, min_coef = self._verify_many(
            W, F, lam, checked, self.packed, self._own_cones_of(F.reshape(n, self.m, 4)))
        return BatchVerification(ok, residual, cone, min_coef, total, allowance)

    def _own_cones_of(self, forces: np.ndarray) -> np.ndarray:
        """Return each row's largest own-cone violation, (n,), of forces (n, m, 4): zeros."""
        return np.zeros(len(forces))

    def reasons(self, batch: BatchVerification, i: int) -> tuple[str, ...]:
        """Say why wrench ``i`` of a verified batch was rejected (empty when it passed)."""
        tol = self.tol
        residual, cone = float(batch.residual[i]), float(batch.cone_violation[i])
        allowance = float(batch.allowance[i])
        min_coef = float(batch.min_coefficient[i])
        if not math.isfinite(residual):  # only non-finite forces give an infinite residual
            return ("non-finite forces",)
        reasons: list[str] = []
        if allowance > tol.residual:
            reasons.append(
                f"equilibrium residual {residual:.3g} cannot be verified: the forces are so "
                f"large against the wrench that their round-off allowance {allowance:.3g} "
                f"exceeds the tolerance {tol.residual:g}")
        elif residual > tol.residual + allowance:
            reasons.append(f"equilibrium residual {residual:.3g} > {tol.residual:g} "
                           f"(relative to the wrench; round-off allowance {allowance:.2g})")
        if cone > tol.cone:
            reasons.append(f"exact-cone violation {cone:.3g} > {tol.cone:g} (relative)")
        if min_coef < -tol.coefficient:
            reasons.append(f"negative coefficient {min_coef:.3g} (relative)")
        return tuple(reasons)


class OwnConeVerifier(Verifier):
    """A :class:`Verifier` for a grasp with models verified by their own ``cone_violation``.

    Before each compiled call it evaluates those models' cones (numpy, in force units) and
    hands the largest violation to the kernel, which takes it as one more contact's (NaN
    counts as infinite). :class:`Verifier` returns one of these when a model of the grasp
    has no compiled cone.
    """

    def _own_cone(self, forces: np.ndarray) -> float:
        """Return the largest own-cone violation of one wrench's forces (m, 4)."""
        worst = 0.0
        with np.errstate(invalid="ignore", over="ignore"):
            for model, idx in self.own_cones:
                value = float(np.max(model.cone_violation(forces[idx])))
                if math.isnan(value):
                    return math.nan
                worst = max(worst, value)
        return worst

    def _own_cones_of(self, forces: np.ndarray) -> np.ndarray:
        """Return each row's largest own-cone violation, (n,), of forces (n, m, 4)."""
        return np.array([self._own_cone(row) for row in forces])

    def check_one(
        self, w_ext: np.ndarray, forces: np.ndarray, coefficients: np.ndarray | None = None
    ) -> tuple[bool, float, float, float]:
        """:meth:`Verifier.check_one`, with the own cones of the forces (m, 4)."""
        if self._verify_one is None:
            self._load_kernel()
        f = np.ascontiguousarray(forces, dtype=np.float64)
        lam = _NO_COEFFICIENTS if coefficients is None else coefficients
        return self._verify_one(_flat_floats(w_ext), _flat_floats(f), _flat_floats(lam),
                                self.packed, self._own_cone(f.reshape(self.m, 4)))

    def check_and_scale(
        self, w_ext: np.ndarray, out: np.ndarray, n: int, unit: float
    ) -> tuple[bool, float, float, float]:
        """:meth:`Verifier.check_and_scale`, with the own cones of the answer's forces."""
        verdict = self.check_one(w_ext, out[n:].reshape(self.m, 4), out[:n] if n else None)
        if verdict[0] and unit != 1.0:
            out *= unit
        return verdict


def _own_cone_groups(
    models: Sequence[ContactModel], cones: Sequence[CompiledCone | None]
) -> list[tuple[ContactModel, np.ndarray]]:
    """Contacts without a compiled cone, grouped by (equal) model: ``[(model, indices)]``."""
    groups: dict[ContactModel, list[int]] = {}
    for idx, (model, cone) in enumerate(zip(models, cones)):
        if cone is None:
            groups.setdefault(model, []).append(idx)
    return [(model, np.array(idx)) for model, idx in groups.items()]


def _stack_about(grasp: Grasp, center: np.ndarray) -> np.ndarray:
    """Return the contact matrices (m, 6, 4) with torques about ``center``.

    Built from the lever arms ``p_i - c`` (not by shifting the matrices about the origin,
    whose torque entries lose ``eps |c|`` to round-off, ``1e-6`` of a 1 cm grasp's lever
    arms ``1e8`` away).
    """
    stack = np.array(grasp.contact_matrix_stack, dtype=float)
    for i, contact in enumerate(grasp.contacts):
        arm = np.asarray(contact.position, dtype=float) - center
        for j in range(3):  # the force columns: n, o, t
            stack[i, 3:, j] = np.cross(arm, stack[i, :3, j])
    return stack


def _torque_length(grasp: Grasp, radius: float, one_point: bool) -> float:
    """Return the length ``L`` of :class:`Verifier` (torques over ``L`` are forces).

    The largest distance of a contact from the contacts' centroid; for contacts at one point
    (one contact, say), which make no torque about it but spin moments, the largest spin
    length ``mu_s`` of their models, else their distance from the frame's origin, else 1.
    """
    if not one_point:
        return radius
    spin = max((float(getattr(model, "mu_s", 0.0)) for model in grasp.models), default=0.0)
    if spin > 0.0:
        return spin
    return radius or 1.0


def _flat_floats(values: Any) -> np.ndarray:
    """``values`` as a writable C-contiguous 1-D float64 array (a view when it is one).

    The compiled kernels' signatures take writable arrays only: a read-only one is copied.
    """
    if type(values) is np.ndarray and values.dtype == np.float64 and values.flags.c_contiguous:
        if values.flags.writeable:
            return values.reshape(-1)
        return values.reshape(-1).copy()
    return np.ascontiguousarray(values, dtype=np.float64).reshape(-1)
