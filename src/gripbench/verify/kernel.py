"""Compiled verification of one wrench's forces: the criteria of :class:`~.verify.Verifier`.

:func:`verify_one` is the single-wrench verdict of :meth:`Verifier.one
<gripbench.verify.Verifier.one>` in one compiled call (numba, cached on disk): equilibrium
residual, exact cone membership of every contact and the coefficient criterion, computed
contact by contact on the packed grasp data of :func:`pack_grasp`. The batch verification
(:meth:`Verifier.__call__ <gripbench.verify.Verifier.__call__>`, numpy) is its reference in
the tests. numba is imported here only; :mod:`gripbench.verify` imports this module on the
first single-wrench verification.

The lean single solve of :class:`~gripbench.programs.CompiledProblem` also takes its
wrench's force unit here (:func:`normalize_one`) and verifies and scales its flat answer in
one call (:func:`verify_scaled`).

Packed layout (one float array): ``[residual tol, cone tol, coefficient tol, m, c (3), L,
round-off]`` with ``c`` the contacts' centroid, ``L`` the verifier's torque length and
``round-off`` the allowance factor (``ROUND_OFF_ULPS eps``), then per contact ``[kind, mu,
mu_s, |p_i - c|, G_i (6 x 4, row-major, torques about c)]`` (:data:`CONTACT_WIDTH` floats).
The wrench's torque is moved to ``c`` with error-free products and sums, as
:func:`.about.torque_about` does.
Kinds: :data:`FRICTIONLESS`, :data:`HARD_FINGER`, :data:`SOFT_LINEAR`,
:data:`SOFT_ELLIPTICAL`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from gripbench.kernel_cache import before_compile

before_compile(__file__)  # one line on stderr if numba is about to compile this module

__all__ = [
    "CONTACT_WIDTH",
    "FRICTIONLESS",
    "HARD_FINGER",
    "HEADER",
    "SOFT_ELLIPTICAL",
    "SOFT_LINEAR",
    "cone_violation_kernel",
    "normalize_one",
    "verify_one",
    "verify_scaled",
]

FRICTIONLESS, HARD_FINGER, SOFT_LINEAR, SOFT_ELLIPTICAL = 0.0, 1.0, 2.0, 3.0
HEADER = 9
CONTACT_WIDTH = 28
_TINY = 1e-300


@njit("f8(f8, f8, f8, f8, f8, f8, f8)", cache=True)
def cone_violation_kernel(kind: float, mu: float, mu_s: float, f_n: float, f_o: float,
                          f_t: float, f_s: float) -> float:
    """Return the contact models' ``cone_violation`` of one finite force (>= 0)."""
    if kind == FRICTIONLESS:
        return max(-f_n, abs(f_o), abs(f_t), abs(f_s), 0.0)
    tang = math.hypot(f_o, f_t) / mu
    if kind == HARD_FINGER:
        return max(tang - f_n, abs(f_s), 0.0)
    spin = abs(f_s)
    if mu_s > 0.0:
        spin_term = spin / mu_s
    else:  # no spin moment allowed: any spin is an outright violation
        spin_term = math.inf if spin > 0.0 else 0.0
    need = tang + spin_term if kind == SOFT_LINEAR else math.hypot(tang, spin_term)
    return max(need - f_n, 0.0)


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
def _torque_component(t: float, ca: float, fb: float, cb: float, fa: float) -> float:
    """``t - (ca fb - cb fa)`` with error-free products and sums (:mod:`.verify.about`)."""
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


@njit("Tuple((b1, f8, f8, f8))(f8[::1], f8[::1], f8[::1], f8[::1])", cache=True)
def verify_one(w: np.ndarray, f: np.ndarray, lam: np.ndarray,
               packed: np.ndarray) -> tuple[bool, float, float, float]:
    """``(ok, total_normal_force, residual, cone_violation)`` of forces ``f`` (4m,) for ``w`` (6,).

    ``lam`` are the coefficients (an empty array: none to check); ``packed`` is
    :func:`.Verifier`'s packed grasp (see the module docstring). Non-finite
    forces give ``(False, sum f_n, inf, inf)``.
    """
    m = int(packed[3])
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
        return False, total, math.inf, math.inf
    r = np.empty(6)  # the residual, torques about the contacts' centroid c
    cx, cy, cz = packed[4], packed[5], packed[6]
    r[0], r[1], r[2] = w[0], w[1], w[2]
    r[3] = _torque_component(w[3], cy, w[2], cz, w[1])
    r[4] = _torque_component(w[4], cz, w[0], cx, w[2])
    r[5] = _torque_component(w[5], cx, w[1], cy, w[0])
    length = packed[7]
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
            g = base + 4 + 4 * k
            v = packed[g] * f_n + packed[g + 1] * f_o + packed[g + 2] * f_t + packed[g + 3] * f_s
            r[k] += v
            if k < 3:
                norm_f += v * v
        norm_f = math.sqrt(norm_f)
        s_f += norm_f
        s_t += packed[base + 3] * norm_f + abs(f_s)
        viol = cone_violation_kernel(packed[base], packed[base + 1], packed[base + 2],
                                     f_n, f_o, f_t, f_s)
        if viol > worst:
            worst = viol
    res_f = math.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]) / scale
    res_t = math.sqrt(r[3] * r[3] + r[4] * r[4] + r[5] * r[5]) / torque
    residual = max(res_f, res_t)
    allowance = packed[8] * max(s_f / scale, s_t / torque)
    cone = worst / (max(abs(total), biggest) + _TINY)
    ok = (residual <= packed[0] + allowance and allowance <= packed[0]
          and cone <= packed[1])
    if ok and lam.size:
        low, size = 0.0, 0.0
        for v in lam:
            if v != v:  # nan
                return False, total, residual, cone
            if v < low:
                low = v
            size += abs(v)
        ok = low / (size + _TINY) >= -packed[2]
    return ok, total, residual, cone


@njit("f8(f8[::1], f8, f8[::1])", cache=True)
def normalize_one(w: np.ndarray, length_scale: float, out: np.ndarray) -> float:
    """Return the force unit of ``w`` (6,) and write ``w / unit`` into ``out`` (6,).

    The unit is :meth:`CompiledProblem.wrench_scale
    <gripbench.programs.CompiledProblem.wrench_scale>`'s: the largest power of two not above
    ``max(|f|_inf, |tau|_inf / L)`` for the length scale ``L``. NaN when an entry is not
    finite, 0 for the zero wrench (``out`` is then not written).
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


@njit("Tuple((b1, f8, f8, f8))(f8[::1], f8[::1], i8, f8, f8[::1])", cache=True)
def verify_scaled(w: np.ndarray, out: np.ndarray, n: int, unit: float,
                  packed: np.ndarray) -> tuple[bool, float, float, float]:
    """:func:`verify_one` of a flat answer ``out = [coefficients (n), forces (4m)]``, then scale.

    The verdict is that of the unit-free wrench ``w`` and answer; when it passes, ``out`` is
    multiplied by ``unit`` in place (coefficients and forces in the caller's units). The
    total normal force returned stays unit-free.
    """
    verdict = verify_one(w, out[n:], out[:n], packed)
    if verdict[0] and unit != 1.0:
        for j in range(out.size):
            out[j] *= unit
    return verdict
