"""Torques moved to the contacts' centroid without the round-off of a far frame origin.

A grasp ``1e8`` away from its frame's origin, ``1 cm`` across, has torques about the origin
``1e10`` times its own torques; ``T - c x F`` in float64 loses ``eps |c| |F|`` to
round-off, ``1e-6`` of the grasp's torque scale ``L S``: the verification's own error would
match its tolerance, and ``solve`` and ``solve_many`` (whose sums run in different orders)
gave different verdicts on the same wrench. Here the products ``c_j F_k`` are split exactly
(Dekker's two-product, Veltkamp's split: no fused multiply-add needed) and the five terms of
each torque component summed with error-free two-sums, so the torque about ``c`` carries
round-off of the order of its own size only (``eps |T - c x F|`` plus ``eps^2 |c| |F|``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["torque_about"]

_SPLIT = 134217729.0  # 2**27 + 1
_SAFE = 1e290  # below this the split's product cannot overflow


def _split(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    t = _SPLIT * a
    hi = t - (t - a)
    return hi, a - hi


def _two_product(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    p = a * b
    ah, al = _split(a)
    bh, bl = _split(b)
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


def _two_sum(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


def torque_about(wrenches: np.ndarray, center: np.ndarray) -> np.ndarray:
    """Return ``wrenches`` (n, 6) with their torques about ``center`` (3,): ``T - c x F``.

    Each component is the float64 rounding of the exact value up to ``eps^2`` terms;
    entries too large for the exact split (above ``1e290``) take the plain product.
    """
    w = np.asarray(wrenches, dtype=float)
    out = w.copy()
    c = np.asarray(center, dtype=float)
    if not np.any(c):
        return out
    force = w[:, :3]
    for k, (a, b) in enumerate(((1, 2), (2, 0), (0, 1))):  # (c x F)_k = c_a F_b - c_b F_a
        p1, e1 = _two_product(np.full(len(w), c[a]), force[:, b])
        p2, e2 = _two_product(np.full(len(w), c[b]), force[:, a])
        s, comp = w[:, 3 + k], np.zeros(len(w))
        for term in (-p1, p2, -e1, e2):
            s, e = _two_sum(s, term)
            comp = comp + e
        exact = s + comp
        plain = w[:, 3 + k] - (c[a] * force[:, b] - c[b] * force[:, a])
        big = (np.abs(force[:, a]) > _SAFE) | (np.abs(force[:, b]) > _SAFE) \
            | (abs(c[a]) > _SAFE) | (abs(c[b]) > _SAFE) | ~np.isfinite(exact)
        out[:, 3 + k] = np.where(big, plain, exact)
    return out
