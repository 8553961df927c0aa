"""Parameter derivatives of the grasp model: contact matrices, frames and cone scalings.

The parameters of a contact ``i`` are its position ``r_i`` (3), two rotations of its frame
``[n, o, t]`` about the tangent axes ``o`` and ``t`` (2) and its friction coefficients
``mu`` and ``mu_s``. Every cone of gripbench (exact or linearized) is the image of a cone
that does not depend on the friction coefficients under ``D_i = diag(1, mu, mu, mu_s)``
(the edges of eq. (9)-(10) are ``[1, mu a, mu b, mu_s c]``, the exact cones are
``||(f_o, f_t)|| / mu (+) |f_s| / mu_s <= f_n``), so in the unit coordinates ``g = D^-1 f``
the friction coefficients enter only through ``G_i D_i``.

Rotations: turning the frame by the angle ``alpha`` about a unit axis ``a`` moves each frame
axis ``e`` by ``d e / d alpha = a x e`` (the position stays put).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from gripbench.errors import InputError
from gripbench.model.contact import Contact
from gripbench.model.contact_models import ContactModel, Frictionless, HardFinger, SoftFinger
from gripbench.model.grasp import Grasp

__all__ = [
    "contact_components",
    "contact_matrix_derivatives",
    "friction_scales",
    "perturbed_grasp",
    "rotated_contact",
    "unit_edges",
    "unit_facets",
]


def contact_components(model: ContactModel) -> tuple[int, ...]:
    """Return the force components ``[f_n, f_o, f_t, f_s]`` a model transmits (by index)."""
    if isinstance(model, SoftFinger):
        return (0, 1, 2, 3) if model.mu_s > 0 else (0, 1, 2)
    if isinstance(model, HardFinger):
        return (0, 1, 2)
    if isinstance(model, Frictionless):
        return (0,)
    raise InputError(
        f"sensitivities know the contact models Frictionless, HardFinger and SoftFinger, "
        f"not {type(model).__name__}"
    )


def friction_scales(model: ContactModel) -> np.ndarray:
    """Return the diagonal of ``D = diag(1, mu, mu, mu_s)`` (zeros where nothing is transmitted)."""
    d = np.zeros(4)
    d[0] = 1.0
    mu = getattr(model, "mu", 0.0)
    d[1] = d[2] = mu if 1 in contact_components(model) else 0.0
    d[3] = getattr(model, "mu_s", 0.0) if 3 in contact_components(model) else 0.0
    return d


def contact_matrix_derivatives(contact: Contact) -> tuple[np.ndarray, np.ndarray]:
    """Return the derivatives of the contact matrix ``G_i`` (6 x 4) of eq. (3).

    Returns
    -------
    d_position : ndarray, shape (3, 6, 4)
        ``d G / d r_k`` for the three position coordinates.
    d_rotation : ndarray, shape (2, 6, 4)
        ``d G / d alpha`` for rotations of the frame about ``o`` and about ``t``.
    """
    n, o, t, r = contact.normal, contact.tangent, contact.binormal, contact.position
    d_pos = np.zeros((3, 6, 4))
    for k in range(3):
        e = np.zeros(3)
        e[k] = 1.0
        d_pos[k, 3:, :3] = np.column_stack([np.cross(e, n), np.cross(e, o), np.cross(e, t)])
    d_rot = np.zeros((2, 6, 4))
    for k, axis in enumerate((o, t)):
        dn, do, dt = np.cross(axis, n), np.cross(axis, o), np.cross(axis, t)
        top = np.column_stack([dn, do, dt, np.zeros(3)])
        bottom = np.column_stack([np.cross(r, dn), np.cross(r, do), np.cross(r, dt), dn])
        d_rot[k] = np.vstack([top, bottom])
    return d_pos, d_rot


def rotated_contact(contact: Contact, angles: np.ndarray, shift: np.ndarray | None = None,
                    model: ContactModel | None = None) -> Contact:
    """Return the contact with its frame turned by ``angles`` (2,) about ``o`` and ``t``.

    ``shift`` (3,) moves the position, ``model`` replaces the contact model: the
    perturbations the derivatives of :func:`contact_matrix_derivatives` describe (used by
    the finite-difference checks and by gradient steps).
    """
    from scipy.spatial.transform import Rotation

    a = np.asarray(angles, dtype=float)
    rot = Rotation.from_rotvec(a[0] * contact.tangent + a[1] * contact.binormal).as_matrix()
    pos = contact.position if shift is None else contact.position + np.asarray(shift)
    return Contact(position=pos, normal=rot @ contact.normal, tangent=rot @ contact.tangent,
                   model=contact.model if model is None else model)


def unit_edges(model: ContactModel, J: int, K: int) -> np.ndarray:
    """Edges of the linearization in unit coordinates ``g = D^-1 f``, shape (l, 4)."""
    edges = np.asarray(model.edges(J, K), dtype=float).copy()
    d = friction_scales(model)
    for k in (1, 2, 3):
        edges[:, k] = edges[:, k] / d[k] if d[k] > 0 else 0.0
    return edges


def unit_facets(model: ContactModel, J: int, K: int) -> np.ndarray:
    """Facets ``H`` of the linearized cone in unit coordinates, ``H g >= 0``, shape (q, 4).

    Computed with Qhull on the section of the unit edges (coplanar facets merged), so the
    rows are the cone's distinct facets and the multipliers on them are unique.
    """
    comps = contact_components(model)
    H = np.zeros((0, 4))
    if len(comps) == 1:
        H = np.array([[1.0, 0.0, 0.0, 0.0]])
        return H
    section = unit_edges(model, J, K)[:, list(comps[1:])]
    try:
        hull = ConvexHull(section)
    except QhullError as exc:  # pragma: no cover - the sections are full-dimensional
        raise InputError(f"cannot take the facets of {model!r} at J={J}, K={K}: {exc}") from exc
    eq = hull.equations  # a . tau + b <= 0 inside
    rows = np.zeros((len(eq), 4))
    rows[:, 0] = -eq[:, -1]
    rows[:, list(comps[1:])] = -eq[:, :-1]
    rows /= np.linalg.norm(rows, axis=1, keepdims=True)
    _, keep = np.unique(np.round(rows, 9), axis=0, return_index=True)
    return rows[np.sort(keep)]


def perturbed_grasp(grasp: Grasp, name: str, index: tuple[int, ...] | int, step: float) -> Grasp:
    """Return ``grasp`` with one parameter moved by ``step``.

    ``name`` is ``"positions"`` (``index = (contact, axis)``), ``"normals"`` (``(contact,
    k)``: a turn of the frame about ``o`` for ``k = 0``, ``t`` for ``k = 1``), ``"mu"`` or
    ``"mu_s"`` (``index = contact``): the coordinates of ``Sensitivity.d_value``.
    """
    import dataclasses

    idx = (index,) if isinstance(index, int) else tuple(index)
    contacts = list(grasp.contacts)
    c = contacts[idx[0]]
    if name == "positions":
        shift = np.zeros(3)
        shift[idx[1]] = step
        contacts[idx[0]] = rotated_contact(c, np.zeros(2), shift)
    elif name == "normals":
        angles = np.zeros(2)
        angles[idx[1]] = step
        contacts[idx[0]] = rotated_contact(c, angles)
    elif name in ("mu", "mu_s"):
        value = getattr(c.model, name, None)
        if value is None:
            raise InputError(f"contact {idx[0]}'s model {c.model!r} has no {name}")
        model = dataclasses.replace(c.model, **{name: value + step})  # type: ignore[type-var]
        contacts[idx[0]] = rotated_contact(c, np.zeros(2), model=model)
    else:
        raise InputError(f"unknown parameter {name!r}; known: positions, normals, mu, mu_s")
    return Grasp(contacts)
