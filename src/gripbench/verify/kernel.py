"""The verification criteria, compiled: the one implementation, for one wrench and for many.

:func:`criteria` computes, for one wrench's forces, every number of the verdict
(equilibrium residual and its round-off allowance, exact cone membership of every contact,
the coefficient criterion; see :class:`~gripbench.verify.Verifier`) contact by contact on
the packed grasp of :func:`.layout.pack_grasp`, whose offsets it takes from
:mod:`.layout`. :func:`verify_one` (one wrench), :func:`verify_many` (a batch, row by row)
and :func:`verify_scaled` (one flat answer, scaled back when it passes) all call it, so
``solve`` and ``solve_many`` give the same verdict on the same wrench to the last bit.
numba is imported here only; :mod:`gripbench.verify` imports this module on the first
verification.

The wrench's torque is moved to the centroid with error-free products and sums
(:func:`torque_component`), as :func:`.about.torque_about` does. The lean single solve of
:class:`~gripbench.programs.base.CompiledProblem` also takes its wrench's force unit here
(:func:`normalize_one`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from gripbench.kernel_cache import before_compile
from gripbench.model.contact_models.compiled_cone import (
    COULOMB,
    FRICTIONLESS,
    SOFT_ELLIPTICAL,
    SOFT_LINEAR,
)
from gripbench.verify.layout import (
    CENTER,
    CONE_FAMILY,
    CONE_MU,
    CONE_MU_S,
    CONTACT_MATRIX,
    CONTACT_WIDTH,
    COUNT,
    FINGERPRINT,
    HEADER,
    LENGTH,
    OWN_CONE,
    RADIUS,
    ROUND_OFF,
    TOL_COEFFICIENT,
    TOL_CONE,
    TOL_RESIDUAL,
)

before_compile(__file__)  # one line on stderr if numba is about to compile this module

__all__ = [
    "compiled_fingerprint",
    "cone_violation",
    "criteria",
    "normalize_one",
    "torque_component",
    "verify_many",
    "verify_one",
    "verify_scaled",
]

_TINY = 1e-300


@njit(f"UniTuple(f8, {len(FINGERPRINT)})()", cache=True)
def compiled_fingerprint() -> tuple[float, ...]:
    """Return the layout constants this machine code was compiled with (:data:`.FINGERPRINT`)."""
    return FINGERPRINT


@njit("f8(f8, f8, f8, f8, f8, f8, f8)", cache=True)
def cone_violation(family: float, mu: float, mu_s: float, f_n: float, f_o: float,
                   f_t: float, f_s: float) -> float:
    """Return the exact cone's violation of one finite force (>= 0), in force units.

    The formula of the family's model (``cone_violation`` of :class:`~gripbench.Frictionless`,
    :class:`~gripbench.HardFinger`, :class:`~gripbench.SoftFinger`); 0 for
    :data:`.OWN_CONE` (the verifier adds that model's own), infinite for an unknown family.
    """
    if family == FRICTIONLESS:
        return max(-f_n, abs(f_o), abs(f_t), abs(f_s), 0.0)
    if family == OWN_CONE:
        return 0.0
    tang = math.hypot(f_o, f_t) / mu
    if family == COULOMB:
        return max(tang - f_n, abs(f_s), 0.0)
    spin = abs(f_s)
    if mu_s > 0.0:
        spin_term = spin / mu_s
    else:  # no spin moment allowed: any spin is an outright violation
        spin_term = math.inf if spin > 0.0 else 0.0
    if family == SOFT_LINEAR:
        return max(tang + spin_term - f_n, 0.0)
    if family == SOFT_ELLIPTICAL:
        return max(math.hypot(tang, spin_term) - f_n, 0.0)
    return math.inf  # a family this kernel does not know: never accepted


@njit("UniTuple(f8, 2)(f8, f8)", cache=True)
def _two_product(a: float, b: float) -> tuple[float, float]:
    """Return ``a b`` and its exact rounding error (Dekker, Veltkamp's split)."""
    p = a * b
    t = 134217729.0 * a
    ah = t - (t - a)
    al = a - ah
    t = 134217729.0 * b
    bh = t - (t - b)
    bl = b - bh
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


@njit("f8(f8, f8, f8, f8, f8)", cache=True)
def torque_component(t: float, ca: float, fb: float, cb: float, fa: float) -> float:
    """Return ``t - (ca fb - cb fa)`` with error-free products and sums (:mod:`.verify.about`)."""
    plain = t - (ca * fb - cb * fa)
    if max(abs(ca), abs(fb), abs(cb), abs(fa)) > 1e290:
        return plain
    p1, e1 = _two_product(ca, fb)
    p2, e2 = _two_product(cb, fa)
    s, comp = t, 0.0
    for term in (-p1, p2, -e1, e2):
        total = s + term
        bb = total - s
        comp += (s - (total - bb)) + (term - bb)
        s = total
    exact = s + comp
    return exact if math.isfinite(exact) else plain


@njit("f8(f8[::1])", cache=True, inline="always")
def _min_coefficient(lam: np.ndarray) -> float:
    """Return ``min(lambda, 0) / sum |lambda|`` of the coefficients; NaN if one is NaN."""
    low, size = 0.0, 0.0
    for v in lam:
        if v != v:
            return math.nan
        if v < low:
            low = v
        size += abs(v)
    return low / (size + _TINY)


# inlined where it is called: a call that returns six floats costs a tenth of a
# single-wrench verification
@njit("Tuple((b1, f8, f8, f8, f8, f8))(f8[::1], f8[::1], f8[::1], b1, f8[::1], f8)",
      cache=True, inline="always")
def criteria(w: np.ndarray, f: np.ndarray, lam: np.ndarray, with_coefficients: bool,
             packed: np.ndarray, own_cone: float
             ) -> tuple[bool, float, float, float, float, float]:
    """Return ``(ok, total_normal_force, residual, cone_violation, allowance, min_coefficient)``.

    Parameters
    ----------
    w : ndarray, shape (6,)
        The wrench (unit-free: see :class:`~gripbench.verify.Verifier`).
    f : ndarray, shape (4 m,)
        The forces, contact by contact.
    lam : ndarray, shape (N,)
        The coefficients, checked when ``with_coefficients``; ``min_coefficient`` is NaN
        otherwise.
    packed : ndarray
        :func:`.layout.pack_grasp`'s grasp.
    own_cone : float
        The largest violation (force units) of the contacts packed as
        :data:`.OWN_CONE`, which their models computed; 0 when there are none. NaN counts
        as an infinite violation.

    Non-finite forces give ``(False, sum f_n, inf, inf, inf, min_coefficient)``.
    """
    m = int(packed[COUNT])
    total = 0.0
    biggest = 0.0
    finite = True
    for j in range(4 * m):
        v = f[j]
        if not math.isfinite(v):
            finite = False
        if abs(v) > biggest:
            biggest = abs(v)
    for i in range(m):
        total += f[4 * i]
    if not finite:
        min_coef = _min_coefficient(lam) if with_coefficients else math.nan
        return False, total, math.inf, math.inf, math.inf, min_coef
    r = np.empty(6)  # the residual, torques about the contacts' centroid c
    cx, cy, cz = packed[CENTER], packed[CENTER + 1], packed[CENTER + 2]
    r[0], r[1], r[2] = w[0], w[1], w[2]
    r[3] = torque_component(w[3], cy, w[2], cz, w[1])
    r[4] = torque_component(w[4], cz, w[0], cx, w[2])
    r[5] = torque_component(w[5], cx, w[1], cy, w[0])
    length = packed[LENGTH]
    s_f = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    s_t = math.sqrt(r[3] * r[3] + r[4] * r[4] + r[5] * r[5])
    scale = max(s_f, s_t / length) + _TINY  # the wrench's own scale S
    torque = length * scale
    worst = 0.0
    for i in range(m):
        base = HEADER + CONTACT_WIDTH * i
        f_n, f_o, f_t, f_s = f[4 * i], f[4 * i + 1], f[4 * i + 2], f[4 * i + 3]
        norm_f = 0.0
        for k in range(6):
            g = base + CONTACT_MATRIX + 4 * k
            v = packed[g] * f_n + packed[g + 1] * f_o + packed[g + 2] * f_t + packed[g + 3] * f_s
            r[k] += v
            if k < 3:
                norm_f += v * v
        norm_f = math.sqrt(norm_f)
        s_f += norm_f
        s_t += packed[base + RADIUS] * norm_f + abs(f_s)
        viol = cone_violation(packed[base + CONE_FAMILY], packed[base + CONE_MU],
                              packed[base + CONE_MU_S], f_n, f_o, f_t, f_s)
        if viol > worst:
            worst = viol
    if own_cone != own_cone:  # a model's own cone said nan: fail closed
        worst = math.inf
    elif own_cone > worst:
        worst = own_cone
    res_f = math.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]) / scale
    res_t = math.sqrt(r[3] * r[3] + r[4] * r[4] + r[5] * r[5]) / torque
    residual = max(res_f, res_t)
    allowance = packed[ROUND_OFF] * max(s_f / scale, s_t / torque)
    cone = worst / (max(abs(total), biggest) + _TINY)
    tol = packed[TOL_RESIDUAL]
    ok = residual <= tol + allowance and allowance <= tol and cone <= packed[TOL_CONE]
    min_coef = math.nan
    if with_coefficients:
        min_coef = _min_coefficient(lam)
        ok = ok and min_coef >= -packed[TOL_COEFFICIENT]  # False for nan
    return ok, total, residual, cone, allowance, min_coef


@njit("Tuple((b1, f8, f8, f8))(f8[::1], f8[::1], f8[::1], f8[::1], f8)", cache=True)
def verify_one(w: np.ndarray, f: np.ndarray, lam: np.ndarray, packed: np.ndarray,
               own_cone: float) -> tuple[bool, float, float, float]:
    """Return ``(ok, total_normal_force, residual, cone_violation)`` of :func:`criteria`.

    ``lam`` are the coefficients (an empty array: none to check).
    """
    ok, total, residual, cone, _, _ = criteria(w, f, lam, lam.size > 0, packed, own_cone)
    return ok, total, residual, cone


@njit("Tuple((b1[::1], f8[::1], f8[::1], f8[::1], f8[::1], f8[::1]))"
      "(f8[:, ::1], f8[:, ::1], f8[:, ::1], b1, f8[::1], f8[::1])", cache=True)
def verify_many(
    W: np.ndarray, F: np.ndarray, LAM: np.ndarray, with_coefficients: bool,
    packed: np.ndarray, own_cone: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return :func:`criteria`'s six numbers for each row, as arrays (n,).

    ``W`` (n, 6) are the wrenches, ``F`` (n, 4 m) the forces, ``LAM`` (n, N) the
    coefficients (checked when ``with_coefficients``), ``own_cone`` (n,) the rows' own-cone
    violations.
    """
    n = W.shape[0]
    ok = np.empty(n, dtype=np.bool_)
    total, residual, cone = np.empty(n), np.empty(n), np.empty(n)
    allowance, min_coef = np.empty(n), np.empty(n)
    for i in range(n):
        ok[i], total[i], residual[i], cone[i], allowance[i], min_coef[i] = criteria(
            W[i], F[i], LAM[i], with_coefficients, packed, own_cone[i])
    return ok, total, residual, cone, allowance, min_coef


@njit("Tuple((b1, f8, f8, f8))(f8[::1], f8[::1], i8, f8, f8[::1], f8)", cache=True)
def verify_scaled(w: np.ndarray, out: np.ndarray, n: int, unit: float,
                  packed: np.ndarray, own_cone: float) -> tuple[bool, float, float, float]:
    """:func:`verify_one` of a flat answer ``out = [coefficients (n), forces (4m)]``, then scale.

    The verdict is that of the unit-free wrench ``w`` and answer; when it passes, ``out`` is
    multiplied by ``unit`` in place (coefficients and forces in the caller's units). The
    total normal force returned stays unit-free.
    """
    verdict = verify_one(w, out[n:], out[:n], packed, own_cone)
    if verdict[0] and unit != 1.0:
        for j in range(out.size):
            out[j] *= unit
    return verdict


@njit("f8(f8[::1], f8, f8[::1])", cache=True)
def normalize_one(w: np.ndarray, length_scale: float, out: np.ndarray) -> float:
    """Return the force unit of ``w`` (6,) and write ``w / unit`` into ``out`` (6,).

    The unit is :meth:`CompiledProblem.wrench_scale
    <gripbench.programs.base.CompiledProblem.wrench_scale>`'s: the largest power of two not
    above ``max(|f|_inf, |tau|_inf / L)`` for the length scale ``L``. NaN when an entry is
    not finite, 0 for the zero wrench (``out`` is then not written).
    """
    force, torque = 0.0, 0.0
    for k in range(6):
        v = w[k]
        if not math.isfinite(v):
            return math.nan
        if k < 3:
            if abs(v) > force:
                force = abs(v)
        elif abs(v) > torque:
            torque = abs(v)
    unit = max(force, torque / length_scale)
    if unit == 0.0:
        return 0.0
    if math.isfinite(unit):  # the largest power of two not above it: w / unit is exact
        _, exponent = math.frexp(unit)
        unit = math.ldexp(0.5, exponent)
    for k in range(6):
        out[k] = w[k] / unit
    return unit


# numba's cache knows this file's source, not the layout's: machine code cached before a
# change of .layout (or of the cone families) would read the packed grasp at old offsets
if compiled_fingerprint() != FINGERPRINT:  # pragma: no cover - only after such a change
    for _stale in (compiled_fingerprint, cone_violation, _two_product, torque_component,
                   _min_coefficient, criteria, verify_one, verify_many, verify_scaled,
                   normalize_one):
        _stale.recompile()  # in call order: callers see their callees' new code
