"""The packed grasp of the compiled verification: its layout, defined once, and its packing.

:func:`pack_grasp` writes, and :mod:`gripbench.verify.kernel` reads, one float array::

    [residual tol, cone tol, coefficient tol, m, c (3), L, round-off,
     then per contact: cone family, mu, mu_s, |p_i - c|, G_i (6 x 4, row-major)]

with ``c`` the contacts' centroid, ``L`` the verifier's torque length, ``round-off`` the
allowance factor (``ROUND_OFF_ULPS eps``) and ``G_i`` the contact matrix with torques about
``c``. The cone families are :mod:`gripbench.model.contact_models.compiled_cone`'s; a
contact whose model has no compiled cone is packed as :data:`OWN_CONE` (the verifier
evaluates its model's own ``cone_violation``). Both sides take the offsets below; the
kernel checks at import that its cached machine code was compiled with these
(:data:`FINGERPRINT`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from gripbench.model.contact_models.compiled_cone import FAMILIES, CompiledCone

__all__ = [
    "CENTER",
    "CONE_FAMILY",
    "CONE_MU",
    "CONE_MU_S",
    "CONTACT_MATRIX",
    "CONTACT_WIDTH",
    "COUNT",
    "FINGERPRINT",
    "HEADER",
    "LENGTH",
    "OWN_CONE",
    "RADIUS",
    "ROUND_OFF",
    "TOL_COEFFICIENT",
    "TOL_CONE",
    "TOL_RESIDUAL",
    "pack_grasp",
]

# the header
TOL_RESIDUAL, TOL_CONE, TOL_COEFFICIENT, COUNT, CENTER, LENGTH, ROUND_OFF = 0, 1, 2, 3, 4, 7, 8
HEADER = 9
"""Floats before the first contact."""
# each contact, from its first float
CONE_FAMILY, CONE_MU, CONE_MU_S, RADIUS, CONTACT_MATRIX = 0, 1, 2, 3, 4
CONTACT_WIDTH = 28
"""Floats per contact: the cone (3), the radius (1) and the 6 x 4 contact matrix."""
OWN_CONE = -1.0
"""The family of a contact whose model has no compiled cone (the kernel leaves it out)."""
FINGERPRINT = (float(TOL_RESIDUAL), float(TOL_CONE), float(TOL_COEFFICIENT), float(COUNT),
               float(CENTER), float(LENGTH), float(ROUND_OFF), float(HEADER),
               float(CONE_FAMILY), float(CONE_MU), float(CONE_MU_S), float(RADIUS),
               float(CONTACT_MATRIX), float(CONTACT_WIDTH), OWN_CONE, *FAMILIES)
"""Every constant of the layout: the kernel compares its compiled copy with this one."""


def pack_grasp(
    tolerances: tuple[float, float, float],
    center: np.ndarray,
    length: float,
    round_off: float,
    cones: Sequence[CompiledCone | None],
    radius: np.ndarray,
    stack: np.ndarray,
) -> np.ndarray:
    """Pack one grasp for the kernel (the layout of the module docstring).

    Parameters
    ----------
    tolerances : (residual, cone, coefficient)
    center : ndarray, shape (3,)
        The contacts' centroid ``c``.
    length : float
        The torque length ``L``.
    round_off : float
        The allowance factor, ``ROUND_OFF_ULPS eps``.
    cones : sequence of CompiledCone or None
        Each contact's compiled cone; None packs :data:`OWN_CONE`.
    radius : ndarray, shape (m,)
        The lever arms ``|p_i - c|`` of the round-off allowance.
    stack : ndarray, shape (m, 6, 4)
        The contact matrices with torques about ``c``.

    Returns
    -------
    ndarray, shape (HEADER + CONTACT_WIDTH m,)
    """
    m = len(cones)
    packed = np.zeros(HEADER + CONTACT_WIDTH * m)
    packed[TOL_RESIDUAL], packed[TOL_CONE], packed[TOL_COEFFICIENT] = tolerances
    packed[COUNT] = float(m)
    packed[CENTER : CENTER + 3] = center
    packed[LENGTH] = length
    packed[ROUND_OFF] = round_off
    for i, cone in enumerate(cones):
        row = packed[HEADER + CONTACT_WIDTH * i : HEADER + CONTACT_WIDTH * (i + 1)]
        family, mu, mu_s = (OWN_CONE, 0.0, 0.0) if cone is None else cone
        row[CONE_FAMILY], row[CONE_MU], row[CONE_MU_S] = family, mu, mu_s
        row[RADIUS] = radius[i]
        row[CONTACT_MATRIX:] = stack[i].reshape(-1)
    return packed
