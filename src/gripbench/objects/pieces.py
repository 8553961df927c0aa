"""The closed bodies a mesh is made of, and whether they make one rigid object.

pybullet_data's random objects (and the duck's and teddy's ``_vhacd`` files) are convex
decompositions: V-HACD pieces, each closed, touching one another. :func:`oriented_pieces`
splits a closed mesh into its bodies and turns any body wound inside out outward (else its
signed volume is subtracted from the others' and its normals point out of the object);
:func:`check_one_body` accepts the pieces as one object when they form one connected group
and do not overlap (then their mass properties add up; ``docs/objects.md`` says how much
overlap is tolerated).
:func:`weld_pieces` reads a file piece by piece, for decompositions whose pieces share a
vertex or an edge (a weld over the whole file would join them there into a surface that is
not a manifold).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gripbench.errors import InputError
from gripbench.objects.extra import require

__all__ = ["OVERLAP", "TOUCH", "check_closed", "check_one_body", "convex_overlap",
           "oriented_pieces", "overlaps", "weld_pieces"]

OVERLAP = 0.02
"""Depth (fraction of the object's size) beyond which two pieces overlap (an error)."""
TOUCH = 0.01
"""Gap (fraction of the object's size) up to which two pieces touch (one body)."""


def check_closed(mesh: Any, label: str) -> None:
    """Raise :class:`~gripbench.InputError` unless ``mesh`` is watertight and consistently wound."""
    trimesh = require()
    if not mesh.is_watertight:
        open_edges = len(trimesh.grouping.group_rows(mesh.edges_sorted, require_count=2))
        broken = len(mesh.edges_unique) - open_edges
        raise InputError(
            f"{label} is not watertight ({broken} of {len(mesh.edges_unique)} edges are not "
            "shared by exactly two faces): its volume, and so its mass, centre of mass and "
            "inertia, would be wrong")
    if not mesh.is_winding_consistent:
        raise InputError(f"{label} has inconsistent face winding: its signed volume, and so "
                         "its mass properties, would be wrong")


def oriented_pieces(mesh: Any, label: str) -> tuple[Any, list[Any]]:
    """Return ``(mesh, pieces)`` with every body wound outward (``mesh`` closed, changed in place).

    A body wound inside out (negative signed volume) is turned outward by trimesh's
    ``fix_normals(multibody=True)``, which also recomputes the face normals (trimesh's
    ``invert()`` keeps the cached normals pointing the old way: every contact normal drawn
    from them would point out of the object).
    """
    pieces = list(mesh.split(only_watertight=False, repair=False))
    for k, piece in enumerate(pieces if len(pieces) > 1 else []):
        check_closed(piece, f"{label} (piece {k})")
    if any(p.volume < 0 for p in pieces):
        mesh.fix_normals(multibody=True)
        pieces = list(mesh.split(only_watertight=False, repair=False))
    return mesh, pieces if len(pieces) > 1 else [mesh]


def check_one_body(pieces: list[Any], label: str, size: float) -> None:
    """Raise :class:`~gripbench.InputError` unless the pieces are one group, not overlapping."""
    n = len(pieces)
    if n <= 1:
        return
    group = list(range(n))

    def find(i: int) -> int:
        while group[i] != i:
            group[i] = group[group[i]]
            i = group[i]
        return i

    lo = np.array([p.bounds[0] for p in pieces]) - TOUCH * size
    hi = np.array([p.bounds[1] for p in pieces]) + TOUCH * size
    for i in range(n):
        near = np.nonzero(np.all(lo[i] <= hi, axis=1) & np.all(lo <= hi[i], axis=1))[0]
        for j in near[near > i]:
            probes = np.vstack([pieces[i].vertices, pieces[i].triangles_center])
            depth = pieces[j].nearest.signed_distance(probes)  # > 0 inside j
            if depth.max() > OVERLAP * size:
                raise InputError(
                    f"{label} is {n} bodies of which pieces {i} and {j} overlap (by "
                    f"{depth.max() / size:.1%} of its size): their common volume would count "
                    "twice in the mass properties")
            if depth.max() > -TOUCH * size:
                group[find(i)] = find(j)
    roots = {find(i) for i in range(n)}
    if len(roots) > 1:
        raise InputError(
            f"{label} is not a single body: its {n} pieces form {len(roots)} separate groups "
            "(more than one object); split it (mesh.split()) and load each")


def weld_pieces(path: str) -> Any | None:
    """Read ``path`` unwelded, split it into its bodies, weld each: a mesh, or None.

    None when that does not give closed bodies, or gives a single one (then the whole-file
    weld was right and its error stands).
    """
    trimesh = require()
    raw = trimesh.load(path, force="mesh", process=False)
    if not isinstance(raw, trimesh.Trimesh) or len(raw.faces) == 0:
        return None
    pieces = list(raw.split(only_watertight=False, repair=False))
    if len(pieces) <= 1:
        return None
    for piece in pieces:
        piece.merge_vertices(merge_tex=True, merge_norm=True)
        piece.remove_unreferenced_vertices()
        if not piece.is_watertight:
            return None
    return trimesh.util.concatenate(pieces)


def convex_overlap(a: Any, b: Any, tol: float) -> Any | None:
    """Return the intersection of two convex closed meshes, or None (thinner than ``tol``).

    The intersection of the two sets of face half-spaces (scipy's Qhull), from the centre
    of the largest ball inside both (an LP, HiGHS).
    """
    from scipy.optimize import linprog
    from scipy.spatial import HalfspaceIntersection

    trimesh = require()
    normals = np.vstack([a.face_normals, b.face_normals])
    offsets = np.concatenate([np.einsum("ij,ij->i", a.face_normals, a.triangles[:, 0]),
                              np.einsum("ij,ij->i", b.face_normals, b.triangles[:, 0])])
    # max r such that n . x + r <= d for every face: the Chebyshev centre of the overlap
    res = linprog([0, 0, 0, -1], A_ub=np.hstack([normals, np.ones((len(normals), 1))]),
                  b_ub=offsets, bounds=[(None, None)] * 3 + [(0, None)], method="highs")
    if res.status != 0 or res.x[3] <= tol:
        return None
    cut = HalfspaceIntersection(np.hstack([normals, -offsets[:, None]]), res.x[:3])
    return trimesh.convex.convex_hull(cut.intersections)


def overlaps(pieces: list[Any], size: float) -> list[Any]:
    """Return the pairwise intersections of overlapping convex pieces (meshes, wound outward).

    Their mass properties, subtracted from the pieces' sum, give the union's to second
    order (exactly when no point lies in three pieces). Non-convex pieces are left out.
    """
    if len(pieces) <= 1:
        return []
    lo = np.array([p.bounds[0] for p in pieces])
    hi = np.array([p.bounds[1] for p in pieces])
    convex = [p.is_convex for p in pieces]
    out = []
    for i in range(len(pieces)):
        near = np.nonzero(np.all(lo[i] < hi, axis=1) & np.all(lo < hi[i], axis=1))[0]
        for j in near[near > i]:
            if convex[i] and convex[j]:
                common = convex_overlap(pieces[i], pieces[j], 1e-6 * size)
                if common is not None and common.volume > 0:
                    out.append(common)
    return out
