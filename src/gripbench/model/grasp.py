"""A grasp: contacts, grasp matrix, primitive wrenches and the map back to contact forces."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from gripbench.errors import InputError
from gripbench.model.contact import Contact
from gripbench.model.contact_models import ContactModel
from gripbench.validation import as_finite_array, check_edge_count, check_resolution, real_floats

__all__ = ["Grasp", "Linearization", "centroid_shift"]


@dataclass(frozen=True, eq=False)
class Linearization:
    """The polyhedral linearization of a grasp at resolution ``(J, K)``.

    Attributes
    ----------
    J, K : int
        Resolution asked for (soft-linear contacts always use ``K = 1``).
    W : ndarray, shape (6, N)
        Primitive wrenches ``w_ij = G_i s_ij`` (eq. 14), contact by contact.
    contact_of_column : ndarray of int, shape (N,)
        Contact index of each column of ``W``.
    edge_of_column : ndarray of int, shape (N,)
        Edge index within its contact of each column of ``W``.
    edges : tuple of ndarray
        Per contact, the edge rows ``s_ij`` (l_i, 4).
    """

    J: int
    K: int
    W: np.ndarray
    contact_of_column: np.ndarray
    edge_of_column: np.ndarray
    edges: tuple[np.ndarray, ...]

    @property
    def n_primitives(self) -> int:
        """Number of primitive wrenches ``N``."""
        return self.W.shape[1]

    @cached_property
    def edge_matrix(self) -> np.ndarray:
        """Block matrix ``S`` (4 m, N) with ``f = S lambda`` stacking contact forces (eq. 11)."""
        m = len(self.edges)
        S = np.zeros((4 * m, self.n_primitives))
        for col, (i, s) in enumerate(zip(self.contact_of_column, self._edge_rows())):
            S[4 * i : 4 * i + 4, col] = s
        return S

    def _edge_rows(self) -> np.ndarray:
        return np.vstack(self.edges)

    def forces(self, coefficients: Any) -> np.ndarray:
        """Contact forces (m, 4) ``[f_n, f_o, f_t, f_s]`` from coefficients ``lambda`` (eq. 11)."""
        lam = np.asarray(coefficients, dtype=float)
        if lam.shape != (self.n_primitives,):
            raise InputError(
                f"coefficients must have shape ({self.n_primitives},), got {lam.shape}"
            )
        return (self.edge_matrix @ lam).reshape(-1, 4)


class Grasp:
    """A multifingered grasp: an ordered set of contacts on one object.

    Parameters
    ----------
    contacts : iterable of Contact
        At least one contact. Contact types may be mixed freely.

    Notes
    -----
    Wrenches are ``[force (3), torque (3)]`` with torques about the object-frame origin.
    Primitive wrenches are cached per ``(J, K)`` (the 32 most recent); a grasp is immutable
    and picklable (the caches are not pickled, they are rebuilt on use).
    """

    _CACHE_SIZE = 32

    def __init__(self, contacts: Iterable[Contact]) -> None:
        if isinstance(contacts, (str, bytes)) or not isinstance(contacts, Iterable):
            raise InputError(f"a grasp needs an iterable of gripbench.Contact, got {contacts!r}")
        contacts = tuple(contacts)
        if not contacts:
            raise InputError("a grasp needs at least one contact")
        for idx, c in enumerate(contacts):
            if not isinstance(c, Contact):
                raise InputError(f"contact {idx} must be a gripbench.Contact, got {type(c)!r}")
        self._contacts = contacts
        self._linearizations: dict[tuple[int, int], Linearization] = {}

    def __getstate__(self) -> dict[str, Any]:
        """Pickle the contacts only (the linearization cache is rebuilt on demand)."""
        return {"_contacts": self._contacts}

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Restore the contacts, with an empty linearization cache."""
        self._contacts = state["_contacts"]
        self._linearizations = {}

    @property
    def contacts(self) -> tuple[Contact, ...]:
        """The contacts, in order."""
        return self._contacts

    @property
    def m(self) -> int:
        """Number of contacts (fingers)."""
        return len(self._contacts)

    def __len__(self) -> int:
        """Return the number of contacts ``m``."""
        return self.m

    def __repr__(self) -> str:
        """Show the number of contacts and each contact's model."""
        kinds = ", ".join(c.model.label for c in self._contacts)
        return f"Grasp(m={self.m}: {kinds})"

    @property
    def centroid(self) -> np.ndarray:
        """The mean of the contact positions (3,): a point that moves with the grasp."""
        return np.mean([c.position for c in self._contacts], axis=0)

    @property
    def models(self) -> tuple[ContactModel, ...]:
        """The contact model of each contact."""
        return tuple(c.model for c in self._contacts)

    def contact_matrices(self) -> list[np.ndarray]:
        """Return the 6 x 4 contact matrices ``G_i`` of eq. (3), one per contact."""
        return [c.contact_matrix() for c in self._contacts]

    @cached_property
    def contact_matrix_stack(self) -> np.ndarray:
        """The contact matrices stacked as one read-only (m, 6, 4) array."""
        stack = np.stack(self.contact_matrices())
        stack.setflags(write=False)
        return stack

    @cached_property
    def _grasp_matrix(self) -> np.ndarray:
        G = np.hstack(list(self.contact_matrix_stack))
        G.setflags(write=False)
        return G

    def grasp_matrix(self) -> np.ndarray:
        """Return the 6 x 4m grasp matrix ``[G_1 ... G_m]``, acting on forces (m, 4) ravelled."""
        return self._grasp_matrix

    def linearize(self, J: int = 10, K: int = 1) -> Linearization:
        """Return the linearization at resolution ``(J, K)`` (cached)."""
        J, K = check_resolution(J, K)
        cache = self._linearizations
        if (J, K) in cache:
            cache[(J, K)] = cache.pop((J, K))  # most recently used last
        else:
            if len(cache) >= self._CACHE_SIZE:
                del cache[next(iter(cache))]
            cache[(J, K)] = self._build_linearization(J, K)
        return cache[(J, K)]

    def _build_linearization(self, J: int, K: int) -> Linearization:
        check_edge_count(self.n_primitives(J, K), f"a grasp of {self.m} contacts", J, K)
        edges = tuple(c.model.edges(J, K) for c in self._contacts)
        blocks = [G @ s.T for G, s in zip(self.contact_matrices(), edges)]
        W = np.hstack(blocks)
        counts = [len(s) for s in edges]
        contact_of_column = np.repeat(np.arange(self.m), counts)
        edge_of_column = np.concatenate([np.arange(n) for n in counts])
        for arr in (W, contact_of_column, edge_of_column, *edges):
            arr.setflags(write=False)
        return Linearization(J, K, W, contact_of_column, edge_of_column, edges)

    def primitive_wrenches(self, J: int = 10, K: int = 1) -> np.ndarray:
        """Primitive wrenches ``W`` (6, N) of eq. (14)-(15), contact by contact."""
        return self.linearize(J, K).W

    def n_primitives(self, J: int = 10, K: int = 1) -> int:
        """Return the number of primitive wrenches at resolution ``(J, K)``."""
        J, K = check_resolution(J, K)
        return sum(c.model.n_edges(J, K) for c in self._contacts)

    def wrench(self, forces: Any) -> np.ndarray:
        """Return the resultant wrench (6,) of contact forces (m, 4) on the object (eq. 2, 4)."""
        f = as_finite_array(forces, (self.m, 4), "forces")
        return self._grasp_matrix @ f.ravel()

    def cone_violations(self, forces: Any) -> np.ndarray:
        """Per contact, how far ``forces`` (m, 4) lie outside the exact cones (>= 0)."""
        f = np.asarray(forces, dtype=float).reshape(self.m, 4)
        return np.array([c.model.cone_violation(fi) for c, fi in zip(self._contacts, f)])

    def moved(self, rotation: Any, translation: Any) -> Grasp:
        """Return the same grasp after the rigid motion ``x -> R x + p`` of every contact.

        ``rotation`` is a 3 x 3 rotation matrix or a :class:`scipy.spatial.transform.Rotation`.
        """
        if isinstance(rotation, Rotation):
            rotation = rotation.as_matrix()
        R = as_finite_array(rotation, (3, 3), "rotation")
        if not np.allclose(R @ R.T, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0:
            raise InputError("rotation must be a proper rotation matrix (R R^T = I, det R = 1)")
        return Grasp(c.moved(R, translation) for c in self._contacts)

    @classmethod
    def from_arrays(
        cls,
        positions: Any,
        normals: Any,
        models: Sequence[ContactModel] | ContactModel,
        tangents: Sequence | None = None,
    ) -> Grasp:
        """Build a grasp from stacked arrays; ``models`` may be one model for all contacts."""
        what = "positions and normals must be numeric (m, 3) arrays"
        pos = real_floats(positions, what)
        nrm = real_floats(normals, what)
        if pos.ndim != 2 or pos.shape != nrm.shape or pos.shape[1] != 3:
            raise InputError(
                f"positions and normals must both be (m, 3), got {pos.shape} and {nrm.shape}"
            )
        m = len(pos)
        model_list: list[Any] = list(models) if isinstance(models, (list, tuple)) else [models] * m
        if len(model_list) != m:
            raise InputError(f"need {m} contact models, got {len(model_list)}")
        tangent_list: list[Any] = [None] * m if tangents is None else list(tangents)
        if len(tangent_list) != m:
            raise InputError(f"need {m} tangents, got {len(tangent_list)}")
        return cls(
            Contact(position=p, normal=n, tangent=o, model=mdl)
            for p, n, o, mdl in zip(pos, nrm, tangent_list, model_list)
        )


def centroid_shift(grasp: Grasp) -> np.ndarray:
    """Return the 6 x 6 map ``[F; T] -> [F; T - c x F]``: torques about the contacts' centroid.

    The centroid ``c`` moves with the grasp, so wrenches and contact matrices mapped by it do
    not depend on where the object frame's origin is (the verification's torque residual
    and the QP's equality rows are taken about it).
    """
    c = grasp.centroid
    skew = np.array([[0.0, -c[2], c[1]], [c[2], 0.0, -c[0]], [-c[1], c[0], 0.0]])
    shift = np.eye(6)
    shift[3:, :3] = -skew
    return shift
