"""The fast polar LP's facet-table route: one product and an argmax per wrench.

Once per grasp, Qhull enumerates the facets of ``Q = conv(Ws)`` (:mod:`.polar_facets`);
each is a vertex ``u_f`` of ``Q*``, kept with the 6 x 6 inverses of the simplices that
triangulate it. Per wrench the polar LP's value is ``max_f z^T u_f`` (Theorem 1); the
coefficients follow from the face's simplices, ``lambda_B = Ws_B^{-1} z``, taking the simplex
whose ``lambda_B`` is non-negative (one always is; ties on ridges are harmless: every
maximizing face is optimal). A wrench no simplex certifies (round-off on a ridge) runs the
dual simplex from its face, then the fallback.

One wrench at a time, :meth:`FacetRoute.fill_one` does the look-up, the coefficients and
the forces in one compiled call (:mod:`.facet_kernel`), trying the previous answer's
simplex first (:meth:`FacetRoute.solve_one` is the same rule in numpy, its reference); a
batch, :meth:`FacetRoute.solve`, tries it on every wrench in one compiled pass and looks up
the faces of the others with one matrix product.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gripbench.programs.fast_polar.dual_simplex import X_TOL
from gripbench.programs.fast_polar.polar_facets import FacetTable
from gripbench.programs.fast_polar.polar_space import (
    FACET,
    PIVOT,
    PolarSpace,
    RouteBatch,
    argmax_rows,
    score,
)

__all__ = ["FacetRoute"]


class FacetRoute:
    """Answers scaled wrenches from a facet table (exact; certified per wrench)."""

    name = "facets"
    solver = "qhull+numpy"

    def __init__(self, space: PolarSpace, table: FacetTable) -> None:
        self.space = space
        self.table = table
        self._first_member = table.members[:, 0].tolist()
        self._several = (table.n_members > 1).tolist()
        # per-simplex views, so that one wrench indexes Python lists, not arrays
        self._inverses = list(table.inverses)
        self._bases = list(table.bases)
        self._last = 0  # the simplex of the previous single-wrench answer (numpy path)
        self._kernel: Any = None  # ._facet_kernel, imported on the first solve
        self._floats, self._ints = table.pack(space.neg_inv_scale)  # for the kernels
        self.out_width = space.n_prim + space.S_T.shape[1]
        """Length of :meth:`fill_one`'s output: coefficients (N), then forces (4m)."""

    def fill_one(self, w: np.ndarray, out: np.ndarray) -> float:
        """Answer one wrench ``w`` (6,, unscaled) in one compiled call; return its polar value.

        ``out`` (:attr:`out_width`,) receives the coefficients and then the forces. NaN
        when no simplex of the table certifies the wrench (``out`` is then undefined): the
        caller takes the general path. The rule is :meth:`solve_one`'s, with its own memory
        of the previous answer's simplex.
        """
        self.load()
        return self._kernel.facet_one(w, self._floats, self._ints, self.space.S_T, X_TOL, out)

    def load(self) -> None:
        """Import the compiled kernels (numba), once."""
        if self._kernel is None:
            from gripbench.programs.fast_polar import facet_kernel as _facet_kernel

            self._kernel = _facet_kernel

    def solve_one(self, zs: np.ndarray) -> tuple[np.ndarray, np.ndarray, float] | None:
        """``(x, basis, polar value)`` certified for one scaled wrench (6,), or None.

        The simplex that answered the previous call is tried first: every simplex of the
        table is dual feasible, so ``x = Ws_B^{-1} z >= 0`` certifies it optimal whichever
        face is the argmax (along a trajectory the optimal face rarely changes). When it
        fails, :meth:`_search` walks from its face.
        """
        slot = self._last
        x = self._inverses[slot] @ zs
        xl = x.tolist()
        if min(xl) < -X_TOL * sum(map(abs, xl)):
            found = self._search(zs)
            if found is None:
                return None
            slot, x = found
            self._last = slot
            xl = x.tolist()
        if min(xl) < 0.0:  # certified to -X_TOL: clip the round-off
            x = np.maximum(x, 0.0)
            xl = x.tolist()
        return x, self._bases[slot], sum(xl)

    def _search(self, zs: np.ndarray) -> tuple[int, np.ndarray] | None:
        """Find a certified simplex for one wrench: ``(slot, x)``, or None.

        The face that the walk over the edges of ``Q*`` reaches from the previous answer's
        face first (:meth:`_walk`), else the best face by scoring all of them.
        """
        walked = self._walk(zs, int(self.table.face_of[self._last]))
        found = self._certify_face(zs, walked)
        if found is not None:
            return found
        face = int((self.table.face_u @ zs).argmax())
        return None if face == walked else self._certify_face(zs, face)

    def _walk(self, zs: np.ndarray, face: int) -> int:
        """Move to the best strictly better adjacent face until none is; return the face."""
        t = self.table
        value = float(t.face_u[face] @ zs)
        for _ in range(t.n_faces):
            nbrs = t.adjacency[t.adjacency_start[face]:t.adjacency_start[face + 1]]
            if not nbrs.size:
                break
            values = t.face_u[nbrs] @ zs
            k = int(values.argmax())
            if not values[k] > value:
                break
            face, value = int(nbrs[k]), float(values[k])
        return face

    def _certify_face(self, zs: np.ndarray, face: int) -> tuple[int, np.ndarray] | None:
        """Return the face's first simplex if it holds ``zs``, else its best scored other one."""
        t = self.table
        slot = self._first_member[face]
        x = self._inverses[slot] @ zs
        xl = x.tolist()
        if min(xl) >= -X_TOL * max(sum(map(abs, xl)), 1e-300):
            return slot, x
        if not self._several[face]:
            return None
        cand = t.members[face, 1 : t.n_members[face]]
        X = t.inverses[cand] @ zs
        s = score(X)
        best = int(s.argmax())
        if s[best] < -X_TOL:
            return None
        return int(cand[best]), X[best]

    def solve(self, Zs: np.ndarray) -> RouteBatch:
        """Certified answers for scaled wrenches (n, 6).

        One compiled pass tries the previous answer's simplex on every wrench
        (:func:`.facet_kernel.facet_chain`: along a trajectory it usually holds); the
        others get their best face by one matrix product over the faces
        (:meth:`_lookup`). A wrench that no simplex certifies runs the dual simplex from its
        face, then the fallback.
        """
        t = self.table
        self.load()
        n = len(Zs)
        Zs = np.ascontiguousarray(Zs, dtype=np.float64)
        X, slot, ok = np.empty((n, 6)), np.empty(n, dtype=np.int64), np.empty(n, dtype=bool)
        hits = self._kernel.facet_chain(Zs, self._floats, self._ints, X_TOL, X, slot, ok)
        if hits < n:
            rest = np.flatnonzero(~ok)
            slot[rest], X[rest], ok[rest] = self._lookup(Zs[rest])
            if ok[rest].any():  # remember the last certified answer's simplex
                self._ints[self._kernel.LAST] = slot[rest[ok[rest]][-1]]
        rb = RouteBatch.start(X, t.bases[slot], t.u[slot], FACET)
        space = self.space
        for i in np.flatnonzero(~ok).tolist():
            res = space.simplex(Zs[i], t.bases[slot[i]], t.inverses[slot[i]])
            if res.optimal:
                rb.X[i], rb.bases[i], rb.U[i] = res.x, res.basis, res.u
                rb.code[i], rb.pivots[i] = PIVOT, res.pivots
            else:
                rb.take(i, space.fallback(Zs[i]), res.pivots)
        return rb

    def _lookup(self, Zs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Best face per wrench and a simplex of it whose cone holds z: (slot, x, certified).

        The face's first simplex is tried for every wrench; only wrenches on faces with
        several simplices whose first one fails try the others.
        """
        t = self.table
        face = argmax_rows(Zs, t.face_u_T)
        slot = t.members[face, 0]
        X = np.einsum("nij,nj->ni", t.inverses[slot], Zs)
        ok = score(X) >= -X_TOL
        retry = np.flatnonzero(~ok & (t.n_members[face] > 1))
        if retry.size:
            k = int(t.n_members[face[retry]].max())
            cand = t.members[face[retry], 1:k]  # (r, k - 1)
            Xr = np.einsum("rkij,rj->rki", t.inverses[cand], Zs[retry])
            s = score(Xr)
            best = np.argmax(s, axis=1)
            rows = np.arange(retry.size)
            slot[retry] = cand[rows, best]
            X[retry] = Xr[rows, best]
            ok[retry] = s[rows, best] >= -X_TOL
        return slot, X, ok
