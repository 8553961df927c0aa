"""The verification criteria for a grasp, per-grasp work done once: :class:`Verifier`.

Three implementations of one criterion: :meth:`Verifier.__call__` (numpy, a batch of
wrenches), :meth:`Verifier.one_floats` (one wrench on Python floats) and the compiled
:func:`.kernel.verify_one` (numba, imported on first use), which the
tests compare with each other (see ``docs/verification.md``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from gripbench.model.contact_models import ContactModel, Frictionless, HardFinger, SoftFinger
from gripbench.model.grasp import Grasp, centroid_shift
from gripbench.verify.about import torque_about
from gripbench.verify.records import BatchVerification, Tolerances

__all__ = ["BLOCK_MAX_CONTACTS", "ROUND_OFF_ULPS", "SCALAR_MAX_CONTACTS", "Verifier",
           "compiled_kernel"]

_ONE_POINT = 64 * float(np.finfo(float).eps)
"""Contacts whose distances from their centroid are below this share of their distance from
the frame's origin are at one point (the centroid of equal points is exact only up to
round-off)."""


BLOCK_MAX_CONTACTS = 16
"""Up to this many contacts the norms of the residual come from one linear map (one product)."""
SCALAR_MAX_CONTACTS = 8
"""Up to this many contacts :meth:`Verifier.one` checks the cones one contact at a time on
floats (:meth:`ContactModel.cone_violation_of`); beyond, with the models' array methods."""
ROUND_OFF_ULPS = 8.0
"""The round-off allowance is this many ulps (float64 epsilons) of the sizes of the terms the
equilibrium residual sums (see :class:`Verifier`)."""
_ROUND_OFF = ROUND_OFF_ULPS * float(np.finfo(float).eps)
_TINY = 1e-300
_NO_COEFFICIENTS = np.empty(0)
_KERNEL: Any = None  # gripbench.verify.kernel once loaded; False when numba is missing


def compiled_kernel() -> Any:
    """Return the compiled single-wrench verification module (imported on first use)."""
    global _KERNEL
    if _KERNEL is None:
        try:
            from gripbench.verify import kernel as _verify_kernel
        except ImportError:  # numba missing: the float path of Verifier.one
            _KERNEL = False
        else:
            _KERNEL = _verify_kernel
    return _KERNEL


def _model_code(model: ContactModel) -> tuple[float, float, float] | None:
    """``(kind, mu, mu_s)`` of a built-in model for the compiled verification, else None."""
    if type(model) is Frictionless:
        return 0.0, 0.0, 0.0
    if type(model) is HardFinger:
        return 1.0, model.mu, 0.0
    if type(model) is SoftFinger:
        return (2.0 if model.model == "linear" else 3.0), model.mu, model.mu_s
    return None  # a model of a plugin: its own cone_violation, on floats


def _model_groups(grasp: Grasp) -> list[tuple[ContactModel, np.ndarray]]:
    """Contacts grouped by (equal) contact model: [(model, contact indices)]."""
    groups: dict[ContactModel, list[int]] = {}
    for idx, model in enumerate(grasp.models):
        groups.setdefault(model, []).append(idx)
    return [(model, np.array(idx)) for model, idx in groups.items()]



class Verifier:
    """gripbench's verification criteria for a batch of wrenches, per-grasp work done once.

    For wrenches ``w`` (n, 6), forces ``f`` (n, m, 4) and optional coefficients (n, N):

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
    * the cone violation is the largest :meth:`cone_violation` of the contact models over
      ``max(|sum_i f_n,i|, max |f|)``;
    * the coefficient criterion is ``min(lambda, 0) / sum |lambda|`` (zeros do not change
      it, so a caller may pass only the nonzero coefficients).

    A batch of one wrench takes the same path at a fixed number of array operations: up to
    :data:`BLOCK_MAX_CONTACTS` contacts, every norm the residual needs comes from one linear
    map of ``[f, w]``, one product with a 0/1 matrix of its squares and one square root.
    """

    def __init__(self, grasp: Grasp, tol: Tolerances | None = None) -> None:
        self.grasp = grasp
        self.tol = tol or Tolerances()
        # torques about the contacts' centroid: the verdict does not depend on the frame
        self.shift = centroid_shift(grasp)
        self.center = grasp.centroid
        self.stack = _stack_about(grasp, self.center)  # (m, 6, 4), torques about c
        m = self.m = grasp.m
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
        self._radius_list = self.radius.tolist()
        self._models = list(grasp.models)
        self._width = 4 * m
        self.groups = _model_groups(grasp)
        self._one_model = self.groups[0][0] if len(self.groups) == 1 else None
        # norms, in this order: ||F_i|| (m), ||r_F||, ||r_T||, ||F_ext||, ||T_ext||, |f_s,i| (m)
        n_norms = 2 * m + 4
        agg = np.zeros((n_norms, 4))  # norms -> [||r_F||, ||r_T||, s_F, s_T]
        agg[m, 0] = agg[m + 1, 1] = 1.0
        agg[:m, 2] = 1.0
        agg[m + 2, 2] = 1.0
        agg[:m, 3] = self.radius
        agg[m + 3, 3] = 1.0
        agg[m + 4 :, 3] = 1.0
        self._aggregate = agg
        self.packed = self._pack()
        self._compiled: Any = None  # the compiled verify_one once looked up; False: none
        self._compiled_scaled: Any = None  # the same for verify_scaled
        self._map: np.ndarray | None = None
        if m <= BLOCK_MAX_CONTACTS:
            # [f (4m), w (6)] -> [F_i (3m), G f + w (6), w (6), f_s,i (m), sum f_n (1)]
            L = np.zeros((4 * m + 6, 4 * m + 13))
            for i, G in enumerate(self.stack):
                rows = slice(4 * i, 4 * i + 4)
                L[rows, 3 * i : 3 * i + 3] = G[:3].T
                L[rows, 3 * m : 3 * m + 6] = G.T
                L[4 * i + 3, 3 * m + 12 + i] = 1.0
                L[4 * i, -1] = 1.0
            L[4 * m :, 3 * m : 3 * m + 6] = np.eye(6)  # w, already about the centroid
            L[4 * m :, 3 * m + 6 : 3 * m + 12] = np.eye(6)
            self._map = L
            group = np.concatenate([np.repeat(np.arange(m + 4), 3), m + 4 + np.arange(m)])
            S = np.zeros((4 * m + 13, n_norms))  # squares -> squared norms (total: no row)
            S[np.arange(4 * m + 12), group] = 1.0
            self._square_sums = S

    def _pack(self) -> np.ndarray | None:
        """Pack the grasp and tolerances for :mod:`.kernel` (or return None).

        None when a contact model is not one of the built-in ones (frictionless, hard
        finger, soft finger): :meth:`one` then checks its cone with the model's own method.
        """
        codes = [_model_code(model) for model in self._models]
        if any(code is None for code in codes):
            return None
        rows = np.zeros((self.m, 28))
        for i, code in enumerate(codes):
            rows[i, :3] = code
            rows[i, 3] = self.radius[i]
            rows[i, 4:] = self.stack[i].reshape(-1)
        head = [self.tol.residual, self.tol.cone, self.tol.coefficient, float(self.m),
                *self.center, self.length, _ROUND_OFF]
        return np.concatenate((head, rows.reshape(-1)))

    def _equilibrium(self, norms: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Residuals and round-off allowances (n,) from the norms of :meth:`_norms`."""
        m, length = self.m, self.length
        parts = norms @ self._aggregate  # [||r_F||, ||r_T||, s_F, s_T]
        scale = np.maximum(norms[:, m + 2], norms[:, m + 3] / length) + _TINY  # S
        torque = length * scale
        residual = np.maximum(parts[:, 0] / scale, parts[:, 1] / torque)
        allowance = _ROUND_OFF * np.maximum(parts[:, 2] / scale, parts[:, 3] / torque)
        return residual, allowance

    def _norms(
        self, wrenches: np.ndarray, flat: np.ndarray, forces: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Compute the norms listed in ``__init__`` (n, 2m + 4) and the total normal forces (n,)."""
        if self._map is not None:  # one small product instead of m tiny ones
            V = np.concatenate((flat, wrenches), axis=1) @ self._map
            return np.sqrt((V * V) @ self._square_sums), V[:, -1]
        n = len(flat)
        per = np.einsum("mij,nmj->nmi", self.stack, forces)  # (n, m, 6)
        res = per.sum(axis=1) + wrenches
        parts = np.concatenate((per[:, :, :3], res.reshape(n, 2, 3), wrenches.reshape(n, 2, 3)),
                               axis=1)
        norms = np.sqrt((parts * parts).sum(axis=2))
        return np.concatenate((norms, np.abs(forces[:, :, 3])), axis=1), flat[:, 0::4].sum(axis=1)

    def __call__(
        self,
        wrenches: np.ndarray,
        forces: np.ndarray,
        coefficients: np.ndarray | None = None,
    ) -> BatchVerification:
        """Verify forces (n, m, 4) against wrenches (n, 6); coefficients (n, N) or None."""
        tol = self.tol
        n = len(wrenches)
        flat = forces.reshape(n, self._width)
        about_c = torque_about(wrenches, self.center)  # as the contact matrices
        norms, total = self._norms(about_c, flat, forces)
        residual, allowance = self._equilibrium(norms)
        biggest = np.abs(flat).max(axis=1)  # nan if any force is
        scale = np.maximum(np.abs(total), biggest) + _TINY
        if self._one_model is not None:
            worst = self._one_model.cone_violation(forces)
        else:
            worst = np.concatenate(
                [model.cone_violation(forces[:, idx, :]) for model, idx in self.groups], axis=1
            )
        cone = worst.max(axis=1) / scale
        ok = ((residual <= tol.residual + allowance) & (allowance <= tol.residual)
              & (cone <= tol.cone))  # False for nan
        if coefficients is None:
            min_coef = np.full(n, np.nan)
        else:
            low = np.minimum(coefficients.min(axis=1, initial=0.0), 0.0)
            min_coef = low / (np.abs(coefficients).sum(axis=1) + _TINY)
            ok &= min_coef >= -tol.coefficient
        if not ok.all():  # forces that pass are finite; mark the others
            finite = np.isfinite(biggest)
            ok &= finite
            residual = np.where(finite, residual, np.inf)
            allowance = np.where(finite, allowance, np.inf)
            cone = np.where(finite, cone, np.inf)
        return BatchVerification(ok, residual, cone, min_coef, total, allowance)

    def one(
        self, w_ext: np.ndarray, forces: np.ndarray, coefficients: np.ndarray | None = None
    ) -> tuple[bool, float, float, float]:
        """Return ``(ok, total_normal_force, residual, cone_violation)`` for one wrench (6,).

        The criteria of :meth:`__call__` for a single wrench and its forces (m, 4) in one
        compiled call (:func:`.kernel.verify_one`) when every contact model
        is a built-in one; otherwise (or without numba) :meth:`one_floats`.
        """
        compiled = self._compiled
        if compiled is None:
            kernel = compiled_kernel() if self.packed is not None else None
            compiled = self._compiled = kernel.verify_one if kernel else False
        if not compiled:
            return self.one_floats(w_ext, forces, coefficients)
        lam = _NO_COEFFICIENTS if coefficients is None else coefficients
        try:  # compiled for C-contiguous float64 arrays only
            return compiled(w_ext, forces.reshape(-1), lam, self.packed)
        except TypeError:
            return compiled(_flat_floats(w_ext), _flat_floats(forces), _flat_floats(lam),
                            self.packed)

    def one_scaled(
        self, w_ext: np.ndarray, out: np.ndarray, n: int, unit: float
    ) -> tuple[bool, float, float, float]:
        """:meth:`one` of a flat answer ``out = [coefficients (n), forces (4m)]``, then scale it.

        ``w_ext`` and ``out`` are unit-free (the wrench divided by its force unit
        ``unit``); when the verdict passes, ``out`` is multiplied by ``unit`` in place. One
        compiled call (:func:`.kernel.verify_scaled`) for built-in contact
        models and a C-contiguous float64 ``out``; else :meth:`one` and numpy.
        """
        compiled = self._compiled_scaled
        if compiled is None:
            kernel = compiled_kernel() if self.packed is not None else None
            compiled = self._compiled_scaled = kernel.verify_scaled if kernel else False
        if compiled and out.flags.c_contiguous and out.dtype == np.float64:
            try:  # compiled for a C-contiguous float64 wrench only
                return compiled(w_ext, out, n, unit, self.packed)
            except TypeError:
                return compiled(_flat_floats(w_ext), out, n, unit, self.packed)
        verdict = self.one(w_ext, out[n:].reshape(self.m, 4), out[:n] if n else None)
        if verdict[0] and unit != 1.0:
            out *= unit
        return verdict

    def one_floats(
        self, w_ext: np.ndarray, forces: np.ndarray, coefficients: np.ndarray | None = None
    ) -> tuple[bool, float, float, float]:
        """:meth:`one` without the compiled kernel: numpy for the map, floats for the rest.

        Up to :data:`BLOCK_MAX_CONTACTS` contacts, one product with the linear map of
        ``__init__`` gives every vector the residual needs, whose norms are then taken on
        Python floats (:func:`math.hypot`); the cone violation is the contact models' own,
        on floats up to :data:`SCALAR_MAX_CONTACTS` contacts. Beyond
        :data:`BLOCK_MAX_CONTACTS` it is ``__call__`` on a batch of one.
        """
        if self._map is None:
            lam = None if coefficients is None else coefficients.reshape(1, -1)
            check = self(w_ext.reshape(1, 6), forces.reshape(1, self.m, 4), lam)
            return (bool(check.ok[0]), float(check.total_normal_force[0]),
                    float(check.residual[0]), float(check.cone_violation[0]))
        flat = forces.reshape(-1)
        fl = flat.tolist()
        if not all(map(math.isfinite, fl)):
            return False, float(sum(fl[0::4])), math.inf, math.inf
        about_c = torque_about(w_ext.reshape(1, 6), self.center)[0]
        v = (np.concatenate((flat, about_c)) @ self._map).tolist()
        hyp, k, length = math.hypot, 3 * self.m, self.length
        s_f = hyp(v[k + 6], v[k + 7], v[k + 8])
        s_t = hyp(v[k + 9], v[k + 10], v[k + 11])
        scale = max(s_f, s_t / length) + _TINY
        torque = length * scale
        for i, r in enumerate(self._radius_list):
            f_i = hyp(v[3 * i], v[3 * i + 1], v[3 * i + 2])
            s_f += f_i
            s_t += r * f_i + abs(v[k + 12 + i])
        residual = max(hyp(v[k], v[k + 1], v[k + 2]) / scale,
                       hyp(v[k + 3], v[k + 4], v[k + 5]) / torque)
        allowance = _ROUND_OFF * max(s_f / scale, s_t / torque)
        total = v[-1]
        scale = max(abs(total), max(map(abs, fl))) + _TINY  # of the cone violation
        if self.m <= SCALAR_MAX_CONTACTS:
            worst = 0.0
            for i, model in enumerate(self._models):
                worst = max(worst, model.cone_violation_of(*fl[4 * i : 4 * i + 4]))
        else:
            f = forces.reshape(self.m, 4)
            worst = max(float(model.cone_violation(f[idx]).max()) for model, idx in self.groups)
        cone = worst / scale
        tol = self.tol
        ok = (residual <= tol.residual + allowance and allowance <= tol.residual
              and cone <= tol.cone)
        if ok and coefficients is not None and coefficients.size:
            cl = coefficients.tolist()
            low = min(min(cl), 0.0)
            ok = low / (sum(map(abs, cl)) + _TINY) >= -tol.coefficient
        return ok, total, residual, cone

    def accepts(
        self, w_ext: np.ndarray, forces: np.ndarray, coefficients: np.ndarray | None = None
    ) -> bool:
        """Return the verdict for one wrench (6,) and its forces (m, 4)."""
        return self.one(w_ext, forces, coefficients)[0]

    def reasons(self, batch: BatchVerification, i: int) -> tuple[str, ...]:
        """Why wrench ``i`` of a verified batch was rejected (empty when it passed)."""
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


def _flat_floats(values: np.ndarray) -> np.ndarray:
    """``values`` as a writable C-contiguous 1-D float64 array (a view when it is one).

    The compiled kernels' signatures take writable arrays only: a read-only one is copied.
    """
    if type(values) is np.ndarray and values.dtype == np.float64 and values.flags.c_contiguous:
        if values.flags.writeable:
            return values.reshape(-1)
        return values.reshape(-1).copy()
    return np.ascontiguousarray(values, dtype=np.float64).reshape(-1)
