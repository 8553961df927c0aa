"""How a contact model hands its exact cone to the compiled verification.

The verification (:mod:`gripbench.verify`) evaluates every contact's exact cone in one
compiled kernel. A model describes its cone there by :meth:`ContactModel.compiled_cone
<gripbench.model.contact_models.ContactModel.compiled_cone>`: a :class:`CompiledCone`, one
of the families below with its two coefficients; the kernel evaluates the family's
violation with the formula of the model's own :meth:`cone_violation`. A model with a cone of
its own (a plugin's) returns None, and the verifier evaluates its :meth:`cone_violation`
on arrays instead. The family codes are defined here once, for the models that name them,
the verifier that packs them and the kernel that switches on them.
"""

from __future__ import annotations

from typing import NamedTuple

__all__ = [
    "COULOMB",
    "FAMILIES",
    "FRICTIONLESS",
    "SOFT_ELLIPTICAL",
    "SOFT_LINEAR",
    "CompiledCone",
]

FRICTIONLESS = 0.0
"""``f_n >= 0``; every other component is a violation of its own size."""
COULOMB = 1.0
"""``||(f_o, f_t)|| <= mu f_n``; a spin moment is a violation of its own size."""
SOFT_LINEAR = 2.0
"""``||(f_o, f_t)|| / mu + |f_s| / mu_s <= f_n`` (any spin is infinitely far when ``mu_s = 0``)."""
SOFT_ELLIPTICAL = 3.0
"""``hypot(||(f_o, f_t)|| / mu, |f_s| / mu_s) <= f_n`` (the same for ``mu_s = 0``)."""
FAMILIES = (FRICTIONLESS, COULOMB, SOFT_LINEAR, SOFT_ELLIPTICAL)


class CompiledCone(NamedTuple):
    """A contact's exact cone as the compiled verification evaluates it.

    Attributes
    ----------
    family : float
        One of :data:`FAMILIES`.
    mu : float
        The Coulomb coefficient (0 for a frictionless contact).
    mu_s : float
        The spin-moment coefficient (0 where the family has none).
    """

    family: float
    mu: float
    mu_s: float
