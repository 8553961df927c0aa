"""The facets of ``Q = conv(W)``: the vertices of ``Q*`` and the bases that span them.

For a force-closure grasp the polar LP's value is the support function of ``Q*``
(Theorem 1): ``p(z) = max_f z^T u_f`` over the vertices ``u_f`` of ``Q*``, which are the
facets ``{w : u_f^T w = 1}`` of ``Q``. :func:`enumerate_facets` finds them once per grasp
with Qhull (``scipy.spatial.ConvexHull`` in 6-D, row-scaled ``W``).

Qhull triangulates non-simplicial facets (option ``Qt``): a facet with more than six
vertices, which symmetric grasps such as the flask have, comes back as several simplices
with one shared hyperplane. They are grouped back into true faces by their hyperplane. For
each simplex the polar point is recomputed from its own six wrenches (``u = Ws_B^{-T} 1``)
and kept only when it is feasible (``Ws^T u <= 1``) and the simplex is not flat; the
remaining simplices of a face still cover it, so a wrench whose optimal face has many
wrenches lies in the cone of one of them.

The table also keeps the **edges of** ``Q*``: two faces of ``Q`` whose simplices are
Qhull neighbours (they share a ridge) are adjacent vertices of ``Q*``. The support function
``max_f z^T u_f`` is a linear program over ``Q*``, so a walk from any vertex to a strictly
better neighbour, until none is better, ends at a maximizing vertex (the simplex method's
argument); the look-up starts it from the previous answer's face, which along a trajectory
is at most a few edges away, instead of scoring every face. The walk is only a way to find a
simplex to try: the answer is certified by that simplex (``x >= 0``) or the faces are all
scored. That fallback also covers the tables on which the walk can stop short: a joggled
table (Qhull's ``QJ``, tried when the default options fail) can split one vertex of ``Q*``
into several adjacent faces of equal value, and an edge through a face none of whose
simplices was kept is only bridged between that face's neighbours of one simplex.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from gripbench.programs.fast_polar.dual_simplex import FEAS_TOL

__all__ = ["PACK_HEAD", "PACK_LAST", "FacetTable", "enumerate_facets"]

PACK_HEAD, PACK_LAST = 4, 3
"""Length of the integer pack's header (:meth:`FacetTable.pack`) and the index in it of the
previous answer's simplex."""
COND_MAX = 1e10
"""Simplices whose 6 x 6 wrench matrix has a larger condition number are dropped (flat)."""


@dataclass(frozen=True, eq=False)
class FacetTable:
    """Facets of ``conv(Ws)`` as dual-feasible bases, grouped into faces.

    Attributes
    ----------
    bases : ndarray of int, shape (P, 6)
        Column indices of each kept simplex.
    inverses : ndarray, shape (P, 6, 6)
        ``Ws_B^{-1}`` of each simplex.
    u : ndarray, shape (P, 6)
        Polar point of each simplex (row-scaled space).
    face_u : ndarray, shape (F, 6)
        One polar point per face (the face's first simplex).
    members : ndarray of int, shape (F, k_max)
        Simplices of each face, padded by repeating the face's first simplex.
    n_members : ndarray of int, shape (F,)
    face_size : ndarray of int, shape (F,)
        Number of primitive wrenches on each face.
    n_simplices_qhull : int
        Simplices Qhull returned (before dropping flat or infeasible ones).
    face_of : ndarray of int, shape (P,)
        Face of each kept simplex.
    adjacency_start, adjacency : ndarray of int, shapes (F + 1,), (E,)
        The edges of ``Q*`` in compressed rows: the faces adjacent to face ``f`` are
        ``adjacency[adjacency_start[f]:adjacency_start[f + 1]]`` (each edge listed from both
        ends).
    """

    bases: np.ndarray
    inverses: np.ndarray
    u: np.ndarray
    face_u: np.ndarray
    members: np.ndarray
    n_members: np.ndarray
    face_size: np.ndarray
    n_simplices_qhull: int
    face_of: np.ndarray
    adjacency_start: np.ndarray
    adjacency: np.ndarray
    _face_u_T: np.ndarray = field(init=False, repr=False)

    @property
    def face_u_T(self) -> np.ndarray:
        """``face_u`` transposed (6, F), C-contiguous for the per-wrench product."""
        return self._face_u_T

    def __post_init__(self) -> None:
        """Keep ``face_u`` transposed once."""
        object.__setattr__(self, "_face_u_T", np.ascontiguousarray(self.face_u.T))

    def pack(self, neg_inv_scale: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pack the table for the compiled look-up (:mod:`.facet_kernel`): floats, integers.

        Floats: ``[-1 / row_scale (6), inverses (P x 36), face polar points (F x 6)]``.
        Integers: ``[P, F, k_max, last slot, bases (P x 6), members (F x k_max),
        n_members (F), face_of (P), adjacency_start (F + 1), adjacency (E)]`` (the header
        is :data:`PACK_HEAD` long; the last slot, at :data:`PACK_LAST`, starts at 0).
        """
        floats = np.concatenate((neg_inv_scale, self.inverses.reshape(-1),
                                 self.face_u.reshape(-1)))
        head = [len(self.inverses), len(self.face_u), self.members.shape[1], 0]
        ints = np.concatenate((head, self.bases.reshape(-1), self.members.reshape(-1),
                               self.n_members.reshape(-1), self.face_of,
                               self.adjacency_start, self.adjacency)).astype(np.int64)
        return np.ascontiguousarray(floats, dtype=np.float64), ints

    @property
    def n_faces(self) -> int:
        """Number of distinct faces (vertices of ``Q*``)."""
        return len(self.face_u)

    @property
    def n_simplices(self) -> int:
        """Number of kept simplices."""
        return len(self.bases)


def enumerate_facets(Ws: np.ndarray, qhull_options: str = "Qt Qx") -> FacetTable:
    """Enumerate the facets of ``conv(Ws)`` (6, N), a polytope with the origin inside.

    Raises
    ------
    scipy.spatial.QhullError
        When Qhull fails (precision trouble on large, nearly degenerate inputs).
    ValueError
        When no usable facet remains.
    """
    hull = ConvexHull(Ws.T, qhull_options=qhull_options)
    simplices = np.sort(hull.simplices, axis=1)
    mats = Ws[:, simplices].transpose(1, 0, 2)  # (P, 6, 6): columns are the wrenches
    cond = np.linalg.cond(mats)
    flat = ~np.isfinite(cond) | (cond > COND_MAX)
    keep = np.flatnonzero(~flat)
    inverses = np.linalg.inv(mats[keep])
    u = inverses.sum(axis=1)  # Ws_B^{-T} 1: column sums of the inverse
    feasible = (u @ Ws).max(axis=1) <= 1.0 + FEAS_TOL
    keep, inverses, u = keep[feasible], inverses[feasible], u[feasible]
    if keep.size == 0:
        raise ValueError("Qhull returned no usable facet")
    # group by Qhull's hyperplane (identical for the simplices of one triangulated facet)
    _, face_of = np.unique(hull.equations[keep], axis=0, return_inverse=True)
    face_of = face_of.ravel()
    order = np.argsort(face_of, kind="stable")
    keep, inverses, u, face_of = keep[order], inverses[order], u[order], face_of[order]
    starts = np.flatnonzero(np.r_[True, face_of[1:] != face_of[:-1]])
    counts = np.diff(np.r_[starts, len(face_of)])
    k_max = int(counts.max())
    offsets = np.minimum(np.arange(k_max)[None, :], counts[:, None] - 1)
    members = starts[:, None] + offsets
    face_u = u[starts]
    face_size = ((face_u @ Ws) >= 1.0 - 1e-9).sum(axis=1)
    start, adjacent = _face_edges(hull, keep, face_of)
    return FacetTable(
        bases=simplices[keep],
        inverses=inverses,
        u=u,
        face_u=face_u,
        members=members,
        n_members=counts,
        face_size=face_size,
        n_simplices_qhull=len(simplices),
        face_of=face_of,
        adjacency_start=start,
        adjacency=adjacent,
    )


def _face_edges(hull: ConvexHull, keep: np.ndarray, face_of: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """Edges of ``Q*`` between the kept faces, in compressed rows ``(start, adjacent)``.

    Qhull's neighbouring simplices share a ridge; on different faces they make an edge. A
    simplex that was dropped (flat, infeasible) belongs to its hyperplane's face when that
    face kept another simplex; a dropped simplex of a face with none kept joins the faces of
    its own neighbours pairwise (a bridge, not the whole face's: the look-up's full scan
    covers what the walk then misses).
    """
    _, group = np.unique(hull.equations, axis=0, return_inverse=True)
    group = group.ravel()
    face_of_group = np.full(group.max() + 1, -1, dtype=np.int64)
    face_of_group[group[keep]] = face_of
    face = face_of_group[group]  # (nsimplex,), -1 where the whole face was dropped
    nbr = face[hull.neighbors]  # (nsimplex, 7)
    a = np.repeat(face, nbr.shape[1])
    b = nbr.ravel()
    pairs = [np.stack((a, b), axis=1)]
    for row in np.flatnonzero(face < 0).tolist():  # bridge a face no simplex of was kept
        ends = np.unique(nbr[row][nbr[row] >= 0])
        if ends.size > 1:
            ii, jj = np.meshgrid(ends, ends)
            pairs.append(np.stack((ii.ravel(), jj.ravel()), axis=1))
    edges = np.concatenate(pairs)
    edges = edges[(edges[:, 0] >= 0) & (edges[:, 1] >= 0) & (edges[:, 0] != edges[:, 1])]
    edges = np.unique(np.concatenate((edges, edges[:, ::-1])), axis=0)  # sorted by row
    n_faces = len(face_of_group) if face_of.size == 0 else int(face_of.max()) + 1
    start = np.searchsorted(edges[:, 0], np.arange(n_faces + 1)).astype(np.int64)
    return start, edges[:, 1].astype(np.int64)


__all__ += ["QhullError"]
