"""References for the verification's tests: the criteria written out twice more.

The library verifies with one compiled implementation (:mod:`gripbench.verify.kernel`);
these are what the tests compare it with:

* :class:`NumpyReference`: the criteria on numpy arrays for a batch of wrenches (a linear
  map of ``[f, w]`` to every vector the residual needs, or ``einsum`` beyond
  :data:`BLOCK_MAX_CONTACTS` contacts) and on Python floats for one wrench, with each
  contact model's cone written on floats (:func:`cone_violation_floats`);
* :func:`contact_by_contact`: plain loops over the contacts, from the grasp itself.

They were the library's own batch and float paths before the kernel became the one
implementation; they take nothing from the kernel but the grasp data a
:class:`~gripbench.verify.Verifier` holds (its centroid, lever arms, length, tolerances).
"""

from __future__ import annotations

import math

import numpy as np

import gripbench as gb
from gripbench.model.contact_models import ContactModel
from gripbench.verify import ROUND_OFF_ULPS, BatchVerification, Verifier
from gripbench.verify.about import torque_about

BLOCK_MAX_CONTACTS = 16
"""Up to this many contacts the norms of the residual come from one linear map."""
_ROUND_OFF = ROUND_OFF_ULPS * float(np.finfo(float).eps)
_TINY = 1e-300


def cone_violation_floats(model: ContactModel, f_n: float, f_o: float, f_t: float,
                          f_s: float) -> float:
    """Return ``model.cone_violation`` of one force on Python floats (built-in models)."""
    if type(model) is gb.Frictionless:
        return max(-f_n, abs(f_o), abs(f_t), abs(f_s), 0.0)
    if type(model) is gb.HardFinger:
        return max(math.hypot(f_o, f_t) / model.mu - f_n, abs(f_s), 0.0)
    if type(model) is gb.SoftFinger:
        tang = math.hypot(f_o, f_t) / model.mu
        spin = abs(f_s)
        if model.mu_s > 0:
            spin_term = spin / model.mu_s
        else:
            spin_term = math.inf if spin > 0 else 0.0
        need = tang + spin_term if model.model == "linear" else math.hypot(tang, spin_term)
        return max(need - f_n, 0.0)
    return float(model.cone_violation(np.array([f_n, f_o, f_t, f_s])))


class NumpyReference:
    """The criteria of :class:`~gripbench.verify.Verifier` on numpy arrays and on floats."""

    def __init__(self, grasp: gb.Grasp, tol: gb.Tolerances | None = None) -> None:
        verifier = Verifier(grasp, tol)
        self.tol, self.center, self.length = verifier.tol, verifier.center, verifier.length
        self.stack, self.radius = verifier.stack, verifier.radius
        m = self.m = grasp.m
        self.models = list(grasp.models)
        groups: dict[ContactModel, list[int]] = {}
        for idx, model in enumerate(self.models):
            groups.setdefault(model, []).append(idx)
        self.groups = [(model, np.array(idx)) for model, idx in groups.items()]
        # norms, in this order: ||F_i|| (m), ||r_F||, ||r_T||, ||F_ext||, ||T_ext||, |f_s,i| (m)
        n_norms = 2 * m + 4
        agg = np.zeros((n_norms, 4))  # norms -> [||r_F||, ||r_T||, s_F, s_T]
        agg[m, 0] = agg[m + 1, 1] = 1.0
        agg[:m, 2] = 1.0
        agg[m + 2, 2] = 1.0
        agg[:m, 3] = self.radius
        agg[m + 3, 3] = 1.0
        agg[m + 4 :, 3] = 1.0
        self.aggregate = agg
        self.map: np.ndarray | None = None
        if m <= BLOCK_MAX_CONTACTS:
            # [f (4m), w (6)] -> [F_i (3m), G f + w (6), w (6), f_s,i (m), sum f_n (1)]
            L = np.zeros((4 * m + 6, 4 * m + 13))
            for i, G in enumerate(self.stack):
                rows = slice(4 * i, 4 * i + 4)
                L[rows, 3 * i : 3 * i + 3] = G[:3].T
                L[rows, 3 * m : 3 * m + 6] = G.T
                L[4 * i + 3, 3 * m + 12 + i] = 1.0
                L[4 * i, -1] = 1.0
            L[4 * m :, 3 * m : 3 * m + 6] = np.eye(6)
            L[4 * m :, 3 * m + 6 : 3 * m + 12] = np.eye(6)
            self.map = L
            group = np.concatenate([np.repeat(np.arange(m + 4), 3), m + 4 + np.arange(m)])
            S = np.zeros((4 * m + 13, n_norms))
            S[np.arange(4 * m + 12), group] = 1.0
            self.square_sums = S

    def _norms(self, wrenches: np.ndarray, flat: np.ndarray, forces: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
        if self.map is not None:
            V = np.concatenate((flat, wrenches), axis=1) @ self.map
            return np.sqrt((V * V) @ self.square_sums), V[:, -1]
        n = len(flat)
        per = np.einsum("mij,nmj->nmi", self.stack, forces)
        res = per.sum(axis=1) + wrenches
        parts = np.concatenate((per[:, :, :3], res.reshape(n, 2, 3), wrenches.reshape(n, 2, 3)),
                               axis=1)
        norms = np.sqrt((parts * parts).sum(axis=2))
        return np.concatenate((norms, np.abs(forces[:, :, 3])), axis=1), flat[:, 0::4].sum(axis=1)

    def batch(self, wrenches: np.ndarray, forces: np.ndarray,
              coefficients: np.ndarray | None = None) -> BatchVerification:
        """Verify forces (n, m, 4) against wrenches (n, 6) on numpy arrays."""
        tol, m, length = self.tol, self.m, self.length
        n = len(wrenches)
        flat = forces.reshape(n, 4 * m)
        about_c = torque_about(wrenches, self.center)
        norms, total = self._norms(about_c, flat, forces)
        parts = norms @ self.aggregate
        scale = np.maximum(norms[:, m + 2], norms[:, m + 3] / length) + _TINY
        torque = length * scale
        residual = np.maximum(parts[:, 0] / scale, parts[:, 1] / torque)
        allowance = _ROUND_OFF * np.maximum(parts[:, 2] / scale, parts[:, 3] / torque)
        biggest = np.abs(flat).max(axis=1)
        cone_scale = np.maximum(np.abs(total), biggest) + _TINY
        worst = np.concatenate(
            [model.cone_violation(forces[:, idx, :]) for model, idx in self.groups], axis=1)
        cone = worst.max(axis=1) / cone_scale
        ok = ((residual <= tol.residual + allowance) & (allowance <= tol.residual)
              & (cone <= tol.cone))
        if coefficients is None:
            min_coef = np.full(n, np.nan)
        else:
            low = np.minimum(coefficients.min(axis=1, initial=0.0), 0.0)
            min_coef = low / (np.abs(coefficients).sum(axis=1) + _TINY)
            ok &= min_coef >= -tol.coefficient
        finite = np.isfinite(biggest)
        ok &= finite
        residual = np.where(finite, residual, np.inf)
        allowance = np.where(finite, allowance, np.inf)
        cone = np.where(finite, cone, np.inf)
        return BatchVerification(ok, residual, cone, min_coef, total, allowance)

    def one_floats(self, w_ext: np.ndarray, forces: np.ndarray,
                   coefficients: np.ndarray | None = None) -> tuple[bool, float, float, float]:
        """Return ``(ok, total_normal_force, residual, cone_violation)`` on Python floats.

        The linear map of :meth:`batch` gives every vector the residual needs; norms,
        cones and the verdict are then computed on floats. Beyond
        :data:`BLOCK_MAX_CONTACTS` it is :meth:`batch` on a batch of one.
        """
        if self.map is None:
            lam = None if coefficients is None else coefficients.reshape(1, -1)
            check = self.batch(w_ext.reshape(1, 6), forces.reshape(1, self.m, 4), lam)
            return (bool(check.ok[0]), float(check.total_normal_force[0]),
                    float(check.residual[0]), float(check.cone_violation[0]))
        flat = forces.reshape(-1)
        fl = flat.tolist()
        if not all(map(math.isfinite, fl)):
            return False, float(sum(fl[0::4])), math.inf, math.inf
        about_c = torque_about(w_ext.reshape(1, 6), self.center)[0]
        v = (np.concatenate((flat, about_c)) @ self.map).tolist()
        hyp, k, length = math.hypot, 3 * self.m, self.length
        s_f = hyp(v[k + 6], v[k + 7], v[k + 8])
        s_t = hyp(v[k + 9], v[k + 10], v[k + 11])
        scale = max(s_f, s_t / length) + _TINY
        torque = length * scale
        for i, r in enumerate(self.radius.tolist()):
            f_i = hyp(v[3 * i], v[3 * i + 1], v[3 * i + 2])
            s_f += f_i
            s_t += r * f_i + abs(v[k + 12 + i])
        residual = max(hyp(v[k], v[k + 1], v[k + 2]) / scale,
                       hyp(v[k + 3], v[k + 4], v[k + 5]) / torque)
        allowance = _ROUND_OFF * max(s_f / scale, s_t / torque)
        total = v[-1]
        worst = 0.0
        for i, model in enumerate(self.models):
            worst = max(worst, cone_violation_floats(model, *fl[4 * i : 4 * i + 4]))
        cone = worst / (max(abs(total), max(map(abs, fl))) + _TINY)
        tol = self.tol
        ok = (residual <= tol.residual + allowance and allowance <= tol.residual
              and cone <= tol.cone)
        if ok and coefficients is not None and coefficients.size:
            cl = coefficients.tolist()
            low = min(min(cl), 0.0)
            ok = low / (sum(map(abs, cl)) + _TINY) >= -tol.coefficient
        return ok, total, residual, cone


def contact_by_contact(grasp: gb.Grasp, w: np.ndarray, forces: np.ndarray, lam: np.ndarray,
                       tol: gb.Tolerances) -> tuple[bool, float, float, bool, float]:
    """Apply the criteria of gripbench.verify, written out contact by contact (plain loops).

    Returns ``(ok, residual, cone, balanced, sizes)``: ``balanced`` is the equilibrium verdict,
    ``sizes`` the sizes of the terms the residual sums over the wrench's scale (the
    round-off allowance is 8 ulps of it).
    """
    if not np.all(np.isfinite(forces)):
        return False, np.inf, np.inf, False, np.inf
    c = np.mean([contact.position for contact in grasp.contacts], axis=0)  # torques about c
    length = max(np.linalg.norm(contact.position - c) for contact in grasp.contacts)
    assert length > 0  # contacts on a sphere: not at one point
    res = np.array(w, dtype=float)
    torque_ext = w[3:] - np.cross(c, w[:3])
    wrench_scale = max(np.linalg.norm(w[:3]), np.linalg.norm(torque_ext) / length, 1e-300)
    terms_f = np.linalg.norm(w[:3])  # the sizes of the terms each part sums
    terms_t = np.linalg.norm(torque_ext)
    for contact, G, f in zip(grasp.contacts, grasp.contact_matrices(), forces):
        wi = G @ f
        res += wi
        terms_f += np.linalg.norm(wi[:3])
        terms_t += np.linalg.norm(contact.position - c) * np.linalg.norm(wi[:3]) + abs(f[3])
    res[3:] -= np.cross(c, res[:3])
    residual = max(np.linalg.norm(res[:3]) / wrench_scale,
                   np.linalg.norm(res[3:]) / (length * wrench_scale))
    sizes = max(terms_f / wrench_scale, terms_t / (length * wrench_scale))
    allowance = 8 * np.finfo(float).eps * sizes
    balanced = residual <= tol.residual + allowance and allowance <= tol.residual
    total = sum(f[0] for f in forces)
    scale = max(abs(total), np.abs(forces).max(), 1e-300)
    worst = max(float(model.cone_violation(f)) for model, f in zip(grasp.models, forces))
    cone = max(worst, 0.0) / scale
    low = min(min(lam), 0.0) / max(sum(abs(v) for v in lam), 1e-300)
    ok = balanced and cone <= tol.cone and low >= -tol.coefficient
    return ok, residual, cone, balanced, sizes
