"""The fast polar LP's active-set route: a pool of optimal bases and a warm dual simplex.

No enumeration. A pool of optimal bases grows as wrenches are solved: each wrench first
tries the pool basis with the largest ``z^T u`` (and the bases tied with it, which share a
degenerate vertex) and, when none has ``lambda_B >= 0``, runs a dense dual simplex
(:mod:`.dual_simplex`, compiled in :mod:`.simplex_kernel`) from it; a new basis is at
once tried on all the later wrenches of the batch. Along a smooth trajectory the optimal
face rarely changes, so most wrenches cost one 6 x 6 product. The pool persists across
calls: the optimum never depends on the history, but on a degenerate face which optimal
``lambda`` comes back may.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gripbench.programs.fast_polar.dual_simplex import X_TOL
from gripbench.programs.fast_polar.polar_space import (
    PIVOT,
    POOL,
    PolarSpace,
    RouteBatch,
    argmax_rows,
    score,
)

__all__ = ["TIE_TOL", "ActiveSetRoute", "BasisPool"]

TIE_TOL = 1e-10
"""Pool bases whose ``z^T u`` is within this (relative) of the best are tied."""


class BasisPool:
    """A growing set of optimal (hence dual-feasible) bases with their inverses."""

    def __init__(self, capacity: int) -> None:
        self.capacity = capacity
        self.bases = np.zeros((capacity, 6), dtype=np.intp)
        self.keys = np.zeros((capacity, 6), dtype=np.intp)  # each basis sorted
        self.inverses = np.zeros((capacity, 6, 6))
        self.u = np.zeros((capacity, 6))
        self.size = 0
        self._known: dict[bytes, int] = {}

    def add(self, basis: np.ndarray, inverse: np.ndarray, u: np.ndarray) -> int:
        """Add a basis (if new and there is room); returns its slot, or -1."""
        sorted_basis = np.sort(basis)
        key = sorted_basis.tobytes()
        if key in self._known:
            return self._known[key]
        if self.size >= self.capacity:
            return -1
        k = self.size
        self.bases[k], self.inverses[k], self.u[k] = basis, inverse, u
        self.keys[k] = sorted_basis
        self._known[key] = k
        self.size += 1
        return k

    def sync(self) -> None:
        """Register the bases a compiled pass appended (slots up to :attr:`size`)."""
        for k in range(len(self._known), self.size):
            self._known[self.keys[k].tobytes()] = k

    def ties(self, zs: np.ndarray) -> tuple[int, np.ndarray, bool]:
        """Among the bases tied for the largest z^T u, one whose x is >= 0 if any.

        Returns (slot, x, certified); when none is certified, slot is the first maximizer.
        """
        values = self.u[: self.size] @ zs
        top = float(values.max())
        cand = np.flatnonzero(values >= top - TIE_TOL * max(abs(top), 1e-300))
        X = self.inverses[cand] @ zs
        s = score(X)
        best = int(np.argmax(s))
        if s[best] >= -X_TOL:
            return int(cand[best]), X[best], True
        first = int(np.argmax(values))
        return first, self.inverses[first] @ zs, False


class ActiveSetRoute:
    """Answers scaled wrenches from a persistent basis pool (exact; certified per wrench)."""

    name = "active_set"
    solver = "numpy-dual-simplex"

    def __init__(self, space: PolarSpace, capacity: int,
                 seed: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None) -> None:
        self.space = space
        self.pool = BasisPool(capacity)
        self._serve: Any = None  # ._active_set_kernel.serve_misses, on the first miss
        if seed is None:  # one basis for an arbitrary direction, from HiGHS
            z0 = space.Ws.sum(axis=1) + space.Ws[:, 0]
            seed = space.fallback(z0).certified_basis()
        if seed is not None:  # (basis, inverse, u) of a dual-feasible basis
            self.pool.add(*seed)

    def solve_one(self, zs: np.ndarray) -> tuple[np.ndarray, np.ndarray, float] | None:
        """``(x, basis, polar value)`` certified by a pool basis for one wrench, or None."""
        p = self.pool
        if p.size == 0:
            return None
        slot, x, good = p.ties(zs)
        if not good:
            return None
        return np.maximum(x, 0.0), p.bases[slot], float(p.u[slot] @ zs)

    def solve(self, Zs: np.ndarray) -> RouteBatch:
        """Certified answers for scaled wrenches (n, 6); the pool grows with the misses.

        The misses of the pool look-up are served by one compiled pass
        (:func:`.active_set_kernel.serve_misses`) with the rules of
        :meth:`solve_reference`; only a wrench whose simplex fails comes back here, for the
        HiGHS fallback.
        """
        p, space = self.pool, self.space
        slot, X, ok = self._lookup(Zs)
        rb = RouteBatch.start(np.ascontiguousarray(X), p.bases[slot], p.u[slot], POOL)
        misses = np.flatnonzero(~ok)
        if misses.size == 0:
            return rb
        self.load()
        Zs = np.ascontiguousarray(Zs)
        pos, state = 0, np.zeros(1, dtype=np.int64)
        while pos < misses.size:
            state[0] = p.size
            pos = self._serve(space.Ws, Zs, misses, pos, ok, rb.X, rb.bases, rb.U, rb.code,
                              rb.pivots, p.bases, p.keys, p.inverses, p.u, state,
                              space.max_pivots,
                              30, TIE_TOL, PIVOT)
            p.size = int(state[0])
            p.sync()
            if pos < misses.size:  # its simplex failed (or the pool is empty): HiGHS
                i = int(misses[pos])
                self._fall_back(i, Zs[i], rb, int(rb.pivots[i]))
                pos += 1
        return rb

    def load(self) -> None:
        """Import the compiled pass (numba) and the compiled simplex, once."""
        if self._serve is None:
            from gripbench.programs.fast_polar.active_set_kernel import serve_misses

            self._serve = serve_misses
            self.space.load_simplex()

    def solve_reference(self, Zs: np.ndarray) -> RouteBatch:
        """:meth:`solve` in numpy, one miss at a time (its reference in the tests)."""
        p, space = self.pool, self.space
        slot, X, ok = self._lookup(Zs)
        rb = RouteBatch.start(X, p.bases[slot], p.u[slot], POOL)
        misses = np.flatnonzero(~ok)
        for pos, i in enumerate(misses.tolist()):
            if ok[i]:  # certified meanwhile by a basis found for an earlier wrench
                continue
            later = misses[pos + 1 :]
            if p.size == 0:  # the seed failed: nothing to start a simplex from
                self._fall_back(i, Zs[i], rb, 0)
                continue
            k, x, good = p.ties(Zs[i])  # the pool may have grown; ties share one vertex u
            if good:
                rb.X[i], rb.bases[i], rb.U[i], ok[i] = x, p.bases[k], p.u[k], True
                self._spread(k, later, Zs, rb, ok)
                continue
            res = space.simplex(Zs[i], p.bases[k], p.inverses[k])
            if res.optimal:
                rb.X[i], rb.bases[i], rb.U[i], ok[i] = res.x, res.basis, res.u, True
                rb.code[i], rb.pivots[i] = PIVOT, res.pivots
                k = p.add(res.basis, res.inverse, res.u)
                if k >= 0:
                    self._spread(k, later, Zs, rb, ok)
                continue
            self._fall_back(i, Zs[i], rb, res.pivots)
        return rb

    def _fall_back(self, i: int, zs: np.ndarray, rb: RouteBatch, pivots: int) -> None:
        fb = self.space.fallback(zs)
        rb.take(i, fb, pivots)
        found = fb.certified_basis()
        if found is not None:
            self.pool.add(*found)

    def _lookup(self, Zs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pool basis with the largest z^T u per wrench: (slot, x, certified)."""
        p = self.pool
        n = len(Zs)
        if p.size == 0:
            return np.zeros(n, dtype=np.intp), np.zeros((n, 6)), np.zeros(n, dtype=bool)
        slot = argmax_rows(Zs, p.u[: p.size].T)
        X = np.matmul(p.inverses[slot], Zs[:, :, None])[..., 0]
        return slot, X, score(X) >= -X_TOL

    def _spread(self, k: int, rest: np.ndarray, Zs: np.ndarray, rb: RouteBatch,
                ok: np.ndarray) -> None:
        """Certify pool basis ``k`` for the later misses it also solves (in place).

        Along a trajectory one basis is optimal for a run of consecutive wrenches, so each
        new basis is tried on all of them at once.
        """
        rest = rest[~ok[rest]]
        if rest.size == 0:
            return
        p = self.pool
        Xr = Zs[rest] @ p.inverses[k].T
        good = score(Xr) >= -X_TOL
        hit = rest[good]
        rb.X[hit], rb.bases[hit], rb.U[hit], ok[hit] = Xr[good], p.bases[k], p.u[k], True
