"""Geometry of the linearization itself, independent of any grasp (eq. 7, 8 and 9).

A contact model's exact cone is ``{f_n >= 0, (f_o, f_t, f_s) in f_n S}`` with the section
``S`` (a set in the ``t = (t_1, t_2, t_3)`` space): a bicone for the soft-finger linear
model, ``|(t_1, t_2)| / mu + |t_3| / mu_s <= 1`` (volume ``2 pi mu^2 mu_s / 3``), an
ellipsoid for the elliptical one, ``(t_1^2 + t_2^2) / mu^2 + t_3^2 / mu_s^2 <= 1``
(volume ``4 pi mu^2 mu_s / 3``), and a disk of radius ``mu`` for a hard finger (area
``pi mu^2``). The linearization replaces ``S`` by the polytope ``P = conv(t_jk)`` of the
vertices of eq. (9), inscribed in ``S``. Two numbers say how good ``P`` is:

* the *inscribed ratio* ``rho``, the largest ``rho`` with ``rho S`` inside ``P``. For a
  facet ``a . t <= b`` of ``P`` (``a`` a unit normal, ``b > 0`` its distance to the
  origin), ``rho S`` lies on the inner side exactly when ``rho h_S(a) <= b``, where
  ``h_S(a) = max_{t in S} a . t`` is the support function of ``S``; so
  ``rho = min over facets of b / h_S(a)``: each facet's distance over the distance of the
  parallel supporting plane of the exact surface. The support functions are
  ``h(a) = sqrt(mu^2 (a_1^2 + a_2^2) + mu_s^2 a_3^2)`` (ellipsoid),
  ``h(a) = max(mu |(a_1, a_2)|, mu_s |a_3|)`` (bicone: the convex hull of the rim circle
  and the two poles) and ``h(a) = mu |a|`` (disk).
  The polyhedral cone thus contains the exact cone of the same model with ``mu`` and
  ``mu_s`` both shrunk by ``rho``: the LP's optimum is never above the exact optimum
  computed with those smaller coefficients.
* the *volume fraction* ``vol(P) / vol(S)``.

Both are invariant under scaling ``t_1, t_2`` by ``1 / mu`` and ``t_3`` by ``1 / mu_s``,
so they depend on ``(J, K)`` and the model only. Closed forms: the linear model (and the
elliptical one at ``K = 1``, which has the same vertices) is a bipyramid over a regular
``J``-gon, with ``vol(P) / vol(S) = J sin(2 pi / J) / (2 pi)`` for the bicone and half
that for the ellipsoid; ``rho = cos(pi / J)`` for the bicone and
``cos(pi / J) / sqrt(1 + cos(pi / J)^2)`` for the ellipsoid at ``K = 1``; ``rho`` and
the area fraction of a hard finger are ``cos(pi / J)`` and ``J sin(2 pi / J) / (2 pi)``.

Only nested refinements (``J -> 2 J``, ``K -> 2 K``) keep every vertex of the coarser
polytope, so only they are guaranteed to enlarge ``P`` and hence lower the LP's optimum
for every grasp; going from ``J = 6`` to ``J = 8``, say, need not.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import pandas as pd
from scipy.spatial import ConvexHull

from gripbench.errors import InputError
from gripbench.model.contact_models import ContactModel
from gripbench.validation import check_resolution

__all__ = [
    "exact_volume",
    "geometry_table",
    "inscribed_ratio",
    "section_vertices",
    "support",
    "volume_fraction",
]


def _check(model: ContactModel) -> None:
    if not isinstance(model, ContactModel):
        raise InputError(f"geometry needs a contact model, got {model!r}")


def section_vertices(model: ContactModel, J: int, K: int = 1) -> np.ndarray:
    """Return the vertices ``t_jk`` of eq. (9): (l, 3) for a soft finger, (J, 2) for a hard one.

    See :meth:`~gripbench.ContactModel.section_vertices`.
    """
    _check(model)
    J, K = check_resolution(J, K)
    return model.section_vertices(J, K)


def support(model: ContactModel, directions: np.ndarray) -> np.ndarray:
    """Evaluate the support function ``h_S(a)`` of the exact section for each row of ``directions``.

    See :meth:`~gripbench.ContactModel.support`; rows of length 2 are directions in the
    plane of a hard finger's disk.
    """
    _check(model)
    model._require_section()
    return model.support(np.atleast_2d(np.asarray(directions, dtype=float)))


def exact_volume(model: ContactModel) -> float:
    """Volume of the exact section (area of the disk for a hard finger)."""
    _check(model)
    return model.section_volume()


def _hull(model: ContactModel, J: int, K: int) -> ConvexHull:
    return ConvexHull(section_vertices(model, J, K))


def inscribed_ratio(model: ContactModel, J: int, K: int = 1) -> float:
    """Return the largest ``rho`` with ``rho S`` inside the polytope of the linearization."""
    hull = _hull(model, J, K)
    normals = hull.equations[:, :-1]  # unit outward normals a
    offsets = -hull.equations[:, -1]  # a . t <= b with b > 0
    return float(np.min(offsets / support(model, normals)))


def volume_fraction(model: ContactModel, J: int, K: int = 1) -> float:
    """``vol(P) / vol(S)``: the polytope's share of the exact section."""
    return float(_hull(model, J, K).volume / exact_volume(model))


def geometry_table(
    models: dict[str, ContactModel],
    Js: Iterable[int],
    Ks: Iterable[int] = (1,),
) -> pd.DataFrame:
    """Tabulate the inscribed ratio ``rho`` and the volume fraction per model, ``J`` and ``K``.

    ``K`` is used only for models it refines (soft-elliptical; the others get ``K = 1``).
    """
    rows = []
    for name, model in models.items():
        ks = sorted(set(Ks)) if model.refines_K else [1]
        for K in ks:
            for J in sorted(set(Js)):
                rho = inscribed_ratio(model, J, K)
                rows.append(
                    {
                        "model": name,
                        "J": J,
                        "K": K,
                        "edges": model.n_edges(J, K),
                        "rho": rho,
                        "volume_fraction": volume_fraction(model, J, K),
                    }
                )
    return pd.DataFrame(rows)
