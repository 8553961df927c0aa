"""Contact models: the exact friction cones and their polyhedral linearizations.

Every model works on the 4-vector ``f = [f_n, f_o, f_t, f_s]`` of eq. (1): normal force,
the two tangential forces along ``o`` and ``t``, and the spin moment about the normal.
Components a model cannot transmit must be zero.

* :class:`Frictionless`: ``f_n >= 0`` only. One edge, the normal.
* :class:`HardFinger`: point contact with Coulomb friction, ``||(f_o, f_t)|| <= mu f_n``;
  linearized by the ``J`` edges of the ``k = 0`` ring of eq. (9).
* :class:`SoftFinger` with ``friction="linear"``:
  ``f_n >= ||(f_o, f_t)|| / mu + |f_s| / mu_s``, a bicone section (eq. 5, 7); linearized
  by the ring ``k = 0`` and the two poles (``K = 1`` whatever ``K`` a call passes, as in the
  paper), ``J + 2`` edges.
* :class:`SoftFinger` with ``friction="elliptical"``:
  ``f_n >= sqrt((f_o^2 + f_t^2) / mu^2 + f_s^2 / mu_s^2)`` (eq. 6, 8, with ``mu_s`` playing
  the paper's ``mu_s'``); linearized by the rings ``k = -K..K`` of eq. (9),
  ``l = 2 J K - J + 2`` edges.

Each model owns everything about its cone through the :class:`ContactModel` interface:
the edges of its linearization, the violation of a force (and its family for the compiled
verification, :meth:`ContactModel.compiled_cone`), its second-order-cone blocks
(:meth:`ContactModel.soc_layout`), the support function and the volume of its section,
whether ``K`` refines it, and its file description (:meth:`ContactModel.to_dict`,
:func:`model_from_dict`). Code that needs one of these asks the model, never its type.

The *section* of a cone is ``S = {t : (1, t) in C}`` in the space ``t = (t_1, t_2, t_3)
= (f_o, f_t, f_s) / f_n``: the cone is ``{f_n >= 0, (f_o, f_t, f_s) in f_n S}``.

Edges are rows ``s = [1, t_1, t_2, t_3]`` (eq. 10) whose vertices ``t`` lie on the boundary
of the exact section, so the polyhedral cone is inscribed in the exact one. Angles are
computed as ``2 pi (j / J)`` so that nested grids (``J -> 2 J``, ``K -> 2 K``) produce
bit-identical shared edges, and values within 1e-15 of zero (cos(pi/2) in floating point)
are snapped to exactly zero so that the poles are exact.
"""

from gripbench.model.contact_models.base import (
    AUXILIARY,
    ContactModel,
    SOCLayout,
    model_from_dict,
    ring_vertices,
)
from gripbench.model.contact_models.compiled_cone import CompiledCone
from gripbench.model.contact_models.point import Frictionless, HardFinger
from gripbench.model.contact_models.soft import SoftFinger

__all__ = [
    "AUXILIARY",
    "CompiledCone",
    "ContactModel",
    "Frictionless",
    "HardFinger",
    "SOCLayout",
    "SoftFinger",
    "model_from_dict",
    "ring_vertices",
]
