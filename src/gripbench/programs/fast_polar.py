"""A fast, exact solver of the paper's polar LP (24): facet tables and a warm dual simplex.

Registered as ``compile(grasp, "polar_lp", backend="fast")``; the paper's HiGHS model stays
the default backend of ``polar_lp``. The optimum is the same linearized DFD optimum
``s_min = p(-w_ext)`` (to round-off), with edge coefficients and forces verified like every
other backend's. Two routes (``method=``):

``"facets"``
    Once per grasp, Qhull enumerates the facets of ``Q = conv(W)`` (row-scaled ``W``, see
    :mod:`._polar_facets`); each is a vertex ``u_f`` of ``Q*``, kept with the 6 x 6 inverses
    of the simplices that triangulate it. Per wrench ``z = -w_ext`` the polar LP's value is
    ``max_f z^T u_f`` (Theorem 1): one matrix product and an argmax over the faces. The
    coefficients follow from the face's simplices, ``lambda_B = Ws_B^{-1} z``, taking the
    simplex whose ``lambda_B`` is non-negative (one always is; ties on ridges are harmless:
    every maximizing face is optimal).
``"active_set"``
    No enumeration. A pool of optimal bases grows as wrenches are solved: each wrench first
    tries the pool basis with the largest ``z^T u`` (and the bases tied with it, which share
    a degenerate vertex) and, when none has ``lambda_B >= 0``, runs a dense dual simplex
    (:mod:`._dual_simplex`) from it; a new basis is at once tried on all the later
    wrenches of the batch. Along a smooth trajectory the optimal face rarely changes, so
    most wrenches cost one 6 x 6 product. The pool persists across calls: the optimum never
    depends on the history, but on a degenerate face which optimal ``lambda`` comes back
    may.
``"auto"`` (default)
    ``"facets"`` when the grasp has at most :data:`AUTO_MAX_PRIMITIVES` primitive wrenches
    and Qhull succeeds with at most :data:`AUTO_MAX_SIMPLICES` simplices, else
    ``"active_set"``. The route used is :attr:`FastPolarLP.route` and
    ``Solution.extras["route"]``.

Exactness. Every accepted answer carries its own optimality certificate: a basis ``B``
whose polar point ``u = Ws_B^{-T} 1`` satisfies ``Ws^T u <= 1`` (to 1e-11) and whose
``lambda_B`` is ``>= 0`` (to 1e-12 of its sum), so that ``1^T lambda = z^T u`` is both a
primal and a dual value. A wrench that cannot be certified (pivot limit, a singular basis)
falls back to the kept HiGHS polar LP and a basis of its vertex, then NNLS on the face;
``extras["route"]`` then says ``"highs"``.

Timing. ``solve_many`` works on the whole (n, 6) array at once: the face or pool look-up,
the coefficients, the forces and the verification (:class:`gripbench.verify.Verifier`, the
one implementation of gripbench's criteria) are array operations; only the misses of the pool
and the :class:`~gripbench.Solution` objects are per wrench. Each solution's
``solve_time`` is the batch's wall time (``perf_counter``, from input validation to the
last Solution) divided by ``n``, the honest amortized time (``extras["batch_size"]`` is
``n``). ``solve`` times one call, validation and verification included.

The grasp must be force-closure under the linearization (the origin inside ``Q``), as for
the paper's algorithm; otherwise :class:`~gripbench.NotForceClosureError` is raised (use
``polar_lp`` with ``require_force_closure=False``, or ``primal_lp``).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ..closure import require_force_closure
from ..errors import InputError, SolverError
from ..grasp import Grasp
from ..solution import Solution, Status
from ..validation import as_wrench, as_wrench_array
from ..verify import Tolerances
from ._dual_simplex import X_TOL, basis_from_vertex, dual_simplex
from ._highs import INF, HighsLP
from ._polar_facets import FacetTable, QhullError, enumerate_facets
from .base import CompiledProblem, RawResult
from .recovery import active_face, recover_nnls

__all__ = ["AUTO_MAX_PRIMITIVES", "AUTO_MAX_SIMPLICES", "METHODS", "FastPolarLP"]

METHODS = ("auto", "facets", "active_set")
AUTO_MAX_PRIMITIVES = 64
"""``method="auto"`` enumerates facets only up to this many primitive wrenches.

Measured by :func:`gripbench.speed.scaling_study` (two busy cores): per wrench the facet
table beats the active set at every size compared (N = 18 to 186; 5-20 us against
25-120 us on freshly compiled problems), but its build (Qhull and the 6 x 6 inverses)
grows from 4-15 ms at N <= 42 to 60 ms at N = 54-60 and 300-500 ms at N = 100-186, so it
pays for itself within about 30-1400 wrenches up to N = 60 and only after 2000-30000
wrenches beyond."""
AUTO_MAX_SIMPLICES = 20_000
"""... and only when Qhull returns at most this many simplices."""
TIE_TOL = 1e-10
"""Pool bases whose ``z^T u`` is within this (relative) of the best are tied."""

# route codes (per wrench) and their names in Solution.extras["route"]
_FACET, _POOL, _PIVOT, _HIGHS, _FAILED = 0, 1, 2, 3, 4
ROUTE_NAMES = ("facets", "active_set", "dual_simplex", "highs", "failed")


_BLAS_SERIAL = 262_143
"""OpenBLAS runs a product ``(a x k) @ (k x b)`` on one thread when ``a k b`` is below
262144; on two busy cores its threads cost far more than these skinny products, so the
per-wrench products are cut into row blocks below that size."""


def _argmax_rows(Z: np.ndarray, UT: np.ndarray) -> np.ndarray:
    """``argmax(Z @ UT, axis=1)`` for Z (n, 6) and UT (6, F), in serial-size row blocks."""
    n, F = len(Z), UT.shape[1]
    block = max(1, _BLAS_SERIAL // (6 * F))
    if n <= block:
        return np.argmax(Z @ UT, axis=1)
    out = np.empty(n, dtype=np.intp)
    for s in range(0, n, block):
        out[s : s + block] = np.argmax(Z[s : s + block] @ UT, axis=1)
    return out


_ONES6 = np.ones(6)


def _score(X: np.ndarray) -> np.ndarray:
    """``min(x) / ||x||_1`` over the last axis (length 6) of X: >= -X_TOL means x >= 0.

    numpy reduces a length-6 last axis one element at a time; five elementwise minima and
    a matrix-vector product are 10-20 times faster on the (n, k, 6) arrays used here.
    """
    low = np.minimum(X[..., 0], X[..., 1])
    for j in range(2, 6):
        np.minimum(low, X[..., j], out=low)
    return low / np.maximum(np.abs(X) @ _ONES6, 1e-300)


class _BasisPool:
    """A growing set of optimal (hence dual-feasible) bases with their inverses."""

    def __init__(self, capacity: int) -> None:
        self.capacity = capacity
        self.bases = np.zeros((capacity, 6), dtype=np.intp)
        self.inverses = np.zeros((capacity, 6, 6))
        self.u = np.zeros((capacity, 6))
        self.size = 0
        self._known: dict[bytes, int] = {}

    def add(self, basis: np.ndarray, inverse: np.ndarray, u: np.ndarray) -> int:
        """Add a basis (if new and there is room); returns its slot, or -1."""
        key = np.sort(basis).tobytes()
        if key in self._known:
            return self._known[key]
        if self.size >= self.capacity:
            return -1
        k = self.size
        self.bases[k], self.inverses[k], self.u[k] = basis, inverse, u
        self._known[key] = k
        self.size += 1
        return k


class FastPolarLP(CompiledProblem):
    """The polar LP solved by facet tables or a warm-started dual simplex (exact).

    Parameters
    ----------
    grasp : Grasp
        Must be force-closure under the ``(J, K)`` linearization.
    J, K : int
        Linearization resolution.
    method : {"auto", "facets", "active_set"}
        Route; see the module docstring.
    tolerances : Tolerances, optional
        Verification tolerances.
    max_pivots : int
        Dual simplex pivot limit per wrench before the HiGHS fallback.
    pool_capacity : int
        Most bases the active-set pool keeps.
    qhull_options : str
        Options for Qhull (``Qt``: triangulated output; ``Q12``: accept the wide merges that
        nearly degenerate symmetric inputs cause). When Qhull fails with them, ``QJ``
        (joggled input) is tried once; every facet is re-checked either way.
    """

    formulation = "polar_lp"
    backend = "fast"

    def __init__(
        self,
        grasp: Grasp,
        *,
        J: int = 10,
        K: int = 1,
        method: str = "auto",
        tolerances: Tolerances | None = None,
        max_pivots: int = 200,
        pool_capacity: int = 4096,
        qhull_options: str = "Qt Qx Q12",
    ) -> None:
        super().__init__(grasp, J=J, K=K, tolerances=tolerances)
        if method not in METHODS:
            raise InputError(f"method must be one of {METHODS}, got {method!r}")
        if isinstance(max_pivots, bool) or not isinstance(max_pivots, (int, np.integer)) \
                or max_pivots < 1:
            raise InputError(f"max_pivots must be a positive integer, got {max_pivots!r}")
        if isinstance(pool_capacity, bool) or not isinstance(pool_capacity, (int, np.integer)) \
                or pool_capacity < 1:
            raise InputError(f"pool_capacity must be a positive integer, got {pool_capacity!r}")
        self.method = method
        self.max_pivots = int(max_pivots)
        self.lin = grasp.linearize(self.J, self.K)
        require_force_closure(
            grasp, self.J, self.K, "the fast polar LP",
            "Use polar_lp with backend='highs' and require_force_closure=False, or primal_lp.",
        )
        W = self.lin.W
        self.n_prim = W.shape[1]
        row_scale = np.linalg.norm(W, axis=1)
        self.row_scale = row_scale
        self.Ws = W / row_scale[:, None]
        self._neg_inv_scale = -1.0 / row_scale  # z_s = -w_ext / row_scale
        self.WsT = self.Ws.T.copy()
        self.S_T = np.asarray(self.lin.edge_matrix).T.copy()  # (N, 4m)
        self.facets: FacetTable | None = None
        self.facet_time = float("nan")
        self.facet_error = ""
        self._highs: HighsLP | None = None
        self.pool = _BasisPool(int(pool_capacity))
        self.route = self._choose_route(method, qhull_options)
        if self.route == "active_set":
            self._seed_pool()

    # ------------------------------------------------------------------ set-up
    def _choose_route(self, method: str, qhull_options: str) -> str:
        if method == "active_set":
            return "active_set"
        if method == "auto" and self.n_prim > AUTO_MAX_PRIMITIVES:
            self.facet_error = f"{self.n_prim} primitive wrenches > {AUTO_MAX_PRIMITIVES}"
            return "active_set"
        start = time.perf_counter()
        try:
            try:
                table = enumerate_facets(self.Ws, qhull_options)
            except QhullError:
                table = enumerate_facets(self.Ws, "QJ")
        except (QhullError, ValueError) as exc:
            if method == "facets":
                raise SolverError(f"facet enumeration failed: {exc}") from exc
            self.facet_error = f"Qhull failed: {str(exc).splitlines()[0]}"
            return "active_set"
        finally:
            self.facet_time = time.perf_counter() - start
        if method == "auto" and table.n_simplices > AUTO_MAX_SIMPLICES:
            self.facet_error = f"{table.n_simplices} simplices > {AUTO_MAX_SIMPLICES}"
            return "active_set"
        self.facets = table
        self._first_member = table.members[:, 0].tolist()
        return "facets"

    def _seed_pool(self) -> None:
        """One optimal basis to start from, for an arbitrary wrench direction."""
        z0 = self.Ws.sum(axis=1) + self.Ws[:, 0]
        code, basis, inv, _, u, _ = self._fallback(z0)
        if code == _HIGHS and basis is not None:
            self.pool.add(basis, inv, u)

    @property
    def solver(self) -> str:
        return "qhull+numpy" if self.route == "facets" else "numpy-dual-simplex"

    @property
    def facet_counts(self) -> dict[str, Any]:
        """Facet statistics: faces (vertices of Q*), simplices, Qhull time; pool size."""
        t = self.facets
        return {
            "route": self.route,
            "n_primitives": self.n_prim,
            "n_faces": None if t is None else t.n_faces,
            "n_simplices": None if t is None else t.n_simplices,
            "n_simplices_qhull": None if t is None else t.n_simplices_qhull,
            "max_face_size": None if t is None else int(t.face_size.max()),
            "facet_time": self.facet_time,
            "facet_error": self.facet_error,
            "pool_size": self.pool.size,
        }

    # ------------------------------------------------------------------ core
    def _highs_model(self) -> HighsLP:
        if self._highs is None:
            self._highs = HighsLP(
                c=np.zeros(6), A=self.WsT, row_lo=np.full(self.n_prim, -INF),
                row_hi=np.ones(self.n_prim), col_lo=np.full(6, -INF), col_hi=np.full(6, INF),
            )
        return self._highs

    def _fallback(self, zs: np.ndarray) -> tuple:
        """HiGHS polar vertex -> basis -> dual simplex; NNLS on the face as a last resort.

        Returns (route code, basis, inverse, x, u, pivots); x may be a full-length lambda
        (N,) when NNLS was used (basis is then None).
        """
        lp = self._highs_model()
        lp.set_cost(-zs)
        status, _, iters = lp.run()
        if status is not Status.OPTIMAL:
            return _FAILED, None, None, None, None, iters
        u = lp.primal()
        basis = basis_from_vertex(self.Ws, u)
        if basis is not None:
            res = dual_simplex(self.Ws, zs, basis, max_pivots=self.max_pivots)
            if res.optimal:
                return _HIGHS, res.basis, res.inverse, res.x, res.u, iters + res.pivots
        face = active_face(self.Ws, u, self.tolerances.active)
        lam = recover_nnls(self.Ws, face, -zs)  # W lam = -w_ext = z
        return _HIGHS, None, None, lam, u, iters

    def _lookup_facets(self, Zs: np.ndarray) -> tuple[np.ndarray, ...]:
        """Best face per wrench and a simplex of it whose cone holds z: (slot, x, certified).

        The face's first simplex is tried for every wrench; only wrenches on faces with
        several simplices whose first one fails try the others.
        """
        t = self.facets
        face = _argmax_rows(Zs, t.face_u_T)
        slot = t.members[face, 0]
        X = np.einsum("nij,nj->ni", t.inverses[slot], Zs)
        ok = _score(X) >= -X_TOL
        retry = np.flatnonzero(~ok & (t.n_members[face] > 1))
        if retry.size:
            k = int(t.n_members[face[retry]].max())
            cand = t.members[face[retry], 1:k]  # (r, k - 1)
            Xr = np.einsum("rkij,rj->rki", t.inverses[cand], Zs[retry])
            score = _score(Xr)
            best = np.argmax(score, axis=1)
            rows = np.arange(retry.size)
            slot[retry] = cand[rows, best]
            X[retry] = Xr[rows, best]
            ok[retry] = score[rows, best] >= -X_TOL
        return slot, X, ok

    def _lookup_pool(self, Zs: np.ndarray) -> tuple[np.ndarray, ...]:
        """Pool basis with the largest z^T u per wrench: (slot, x, certified)."""
        p = self.pool
        if p.size == 0:
            n = len(Zs)
            return np.zeros(n, dtype=np.intp), np.zeros((n, 6)), np.zeros(n, dtype=bool)
        slot = _argmax_rows(Zs, p.u[: p.size].T)
        X = np.matmul(p.inverses[slot], Zs[:, :, None])[..., 0]
        score = _score(X)
        return slot, X, score >= -X_TOL

    def _pool_ties(self, zs: np.ndarray) -> tuple[int, np.ndarray, bool]:
        """Among the pool bases tied for the largest z^T u, one whose x is >= 0 if any.

        Returns (slot, x, certified); when none is certified, slot is the first maximizer.
        """
        p = self.pool
        values = p.u[: p.size] @ zs
        top = float(values.max())
        cand = np.flatnonzero(values >= top - TIE_TOL * max(abs(top), 1e-300))
        X = p.inverses[cand] @ zs
        score = _score(X)
        best = int(np.argmax(score))
        if score[best] >= -X_TOL:
            return int(cand[best]), X[best], True
        first = int(np.argmax(values))
        return first, p.inverses[first] @ zs, False

    def _spread(self, k: int, rest: np.ndarray, Zs: np.ndarray, X: np.ndarray,
                bases: np.ndarray, U: np.ndarray, ok: np.ndarray) -> None:
        """Certify pool basis ``k`` for the later misses it also solves (in place).

        Along a trajectory one basis is optimal for a run of consecutive wrenches, so each
        new basis is tried on all of them at once.
        """
        rest = rest[~ok[rest]]
        if rest.size == 0:
            return
        p = self.pool
        Xr = Zs[rest] @ p.inverses[k].T
        good = _score(Xr) >= -X_TOL
        hit = rest[good]
        X[hit], bases[hit], U[hit], ok[hit] = Xr[good], p.bases[k], p.u[k], True

    def _solve_batch(self, Zs: np.ndarray) -> dict[str, np.ndarray]:
        """Optimal lambda (n, N), polar values, route codes and pivots for scaled z (n, 6)."""
        n = len(Zs)
        facets = self.route == "facets"
        if facets:
            slot, X, ok = self._lookup_facets(Zs)
            bases = self.facets.bases[slot]
            U = self.facets.u[slot]
            code = np.full(n, _FACET, dtype=np.int8)
        else:
            slot, X, ok = self._lookup_pool(Zs)
            bases = self.pool.bases[slot]
            U = self.pool.u[slot]
            code = np.full(n, _POOL, dtype=np.int8)
        pivots = np.zeros(n, dtype=np.int64)
        lam = np.zeros((n, self.n_prim))
        extra_full: dict[int, np.ndarray] = {}
        source = self.facets if facets else self.pool
        misses = np.flatnonzero(~ok)
        for pos, i in enumerate(misses):
            if ok[i]:  # certified meanwhile by a basis found for an earlier wrench
                continue
            start_slot = slot[i]
            if not facets:  # the pool may have grown; ties share one vertex u
                start_slot, x, good = self._pool_ties(Zs[i])
                if good:
                    X[i], bases[i], U[i], ok[i] = x, self.pool.bases[start_slot], \
                        self.pool.u[start_slot], True
                    self._spread(start_slot, misses[pos + 1 :], Zs, X, bases, U, ok)
                    continue
            res = dual_simplex(self.Ws, Zs[i], source.bases[start_slot],
                               source.inverses[start_slot], max_pivots=self.max_pivots)
            if res.optimal:
                X[i], bases[i], U[i], code[i], pivots[i], ok[i] = res.x, res.basis, res.u, \
                    _PIVOT, res.pivots, True
                if not facets:
                    k = self.pool.add(res.basis, res.inverse, res.u)
                    if k >= 0:
                        self._spread(k, misses[pos + 1 :], Zs, X, bases, U, ok)
                continue
            c, basis, inv, x, u, piv = self._fallback(Zs[i])
            code[i], pivots[i] = c, res.pivots + piv
            if c == _FAILED:
                X[i] = np.nan
                continue
            U[i] = u
            if basis is None:
                extra_full[int(i)] = x
                X[i] = 0.0
            else:
                X[i], bases[i] = x, basis
                if not facets:
                    self.pool.add(basis, inv, u)
        np.maximum(X, 0.0, out=X)  # certified x >= -1e-12 |x|: clip the round-off
        np.put_along_axis(lam, bases, X, axis=1)
        forces = np.einsum("nk,nkj->nj", X, self.S_T[bases])  # lambda has 6 nonzeros
        for i, full in extra_full.items():
            lam[i] = full
            forces[i] = full @ self.S_T
        return {"lam": lam, "forces": forces, "polar": np.einsum("ij,ij->i", Zs, U),
                "code": code, "pivots": pivots}

    # ------------------------------------------------------------------ API
    def _solve(self, w_ext: np.ndarray) -> RawResult:
        out = self._solve_batch((w_ext * self._neg_inv_scale)[None, :])
        lam = out["lam"][0]
        code = int(out["code"][0])
        extras = {"route": ROUTE_NAMES[code], "pivots": int(out["pivots"][0]),
                  "polar_value": float(out["polar"][0])}
        if code == _FAILED:
            return RawResult(Status.SOLVER_FAILED, "failed", iterations=0, extras=extras,
                             message="dual simplex and HiGHS fallback both failed")
        return RawResult(Status.OPTIMAL, "optimal", forces=out["forces"][0].reshape(-1, 4),
                         coefficients=lam, iterations=int(out["pivots"][0]), extras=extras)

    def solve(self, w_ext: Any) -> Solution:
        """Solve for one external wrench (6,); ``solve_time`` is this call's wall time."""
        start = time.perf_counter()
        w = as_wrench(w_ext)
        sol = self._solve_one(w)
        if sol is None:  # not certified by the table or pool: the general path
            sol = self._solve_wrenches(w[None, :])[0]
        sol.solve_time = time.perf_counter() - start
        return sol

    def solve_many(self, wrenches: Any) -> list[Solution]:
        """Solve for each row of an (n, 6) array at once.

        Every solution's ``solve_time`` is the batch's wall time divided by ``n``
        (``extras["batch_size"]`` is ``n``).
        """
        start = time.perf_counter()
        sols = self._solve_wrenches(as_wrench_array(wrenches))
        each = (time.perf_counter() - start) / max(len(sols), 1)
        for sol in sols:
            sol.solve_time = each
        return sols

    def _solve_one(self, w_ext: np.ndarray) -> Solution | None:
        """One wrench with as few array operations as possible; None if not certified."""
        unit = float(self.wrench_scale(w_ext)[0]) or 1.0  # see CompiledProblem.wrench_scale
        w = w_ext / unit
        zs = w * self._neg_inv_scale
        if self.route == "facets":
            t = self.facets
            face = int(_argmax_rows(zs[None, :], t.face_u_T)[0])
            inverses, bases, us = t.inverses, t.bases, t.u
            slot = self._first_member[face]
            x = inverses[slot] @ zs
            xl = x.tolist()
            if min(xl) < -X_TOL * sum(abs(v) for v in xl) and t.n_members[face] > 1:
                cand = t.members[face, 1 : t.n_members[face]]
                X = inverses[cand] @ zs
                score = _score(X)
                best = int(np.argmax(score))
                slot, x = int(cand[best]), X[best]
                xl = x.tolist()
        else:
            p = self.pool
            if p.size == 0:
                return None
            slot, x, good = self._pool_ties(zs)
            if not good:
                return None
            bases, us = p.bases, p.u
            xl = x.tolist()
        if min(xl) < -X_TOL * sum(abs(v) for v in xl):
            return None
        np.maximum(x, 0.0, out=x)
        basis = bases[slot]
        lam = np.zeros(self.n_prim)
        lam[basis] = x
        forces = (x @ self.S_T[basis]).reshape(self.grasp.m, 4)
        check = self.verifier.one(w, forces, x)  # lam's nonzeros are x
        if check is None:
            return None
        total, residual, cone = check
        extras = {"route": ROUTE_NAMES[_FACET if self.route == "facets" else _POOL],
                  "pivots": 0, "polar_value": float(us[slot] @ zs) * unit, "batch_size": 1}
        return Solution(self.formulation, self.backend, self.solver, True, Status.OPTIMAL,
                        "optimal", forces * unit, lam * unit, total * unit, residual, cone,
                        self.build_time, 0.0, 0, "", extras)

    def _solve_wrenches(self, W_given: np.ndarray) -> list[Solution]:
        n = len(W_given)
        W_ext, units = self.unit_wrenches(W_given)  # zero stays zero: zero forces
        out = self._solve_batch(W_ext * self._neg_inv_scale)
        lam = out["lam"]
        forces = out["forces"].reshape(n, self.grasp.m, 4)
        check = self.verifier(W_ext, forces, lam)
        lam_given, forces_given = lam * units[:, None], forces * units[:, None, None]
        polar_given = out["polar"] * units
        total_given = check.total_normal_force * units
        formulation, backend, solver, build = self.formulation, self.backend, self.solver, \
            self.build_time
        codes, pivots, polar = out["code"].tolist(), out["pivots"].tolist(), \
            polar_given.tolist()
        ok_all, total = check.ok.tolist(), total_given.tolist()
        residual, cone = check.residual.tolist(), check.cone_violation.tolist()
        names = ROUTE_NAMES
        sols: list[Solution] = []
        append = sols.append
        for i in range(n):
            c = codes[i]
            extras = {"route": names[c], "pivots": pivots[i], "polar_value": polar[i],
                      "batch_size": n}
            if ok_all[i]:
                append(Solution(formulation, backend, solver, True, Status.OPTIMAL, "optimal",
                                forces_given[i], lam_given[i], total[i], residual[i], cone[i],
                                build, 0.0, pivots[i], "", extras))
                continue
            if c == _FAILED:
                raw = RawResult(Status.SOLVER_FAILED, "failed", extras=extras,
                                message="dual simplex and HiGHS fallback both failed")
            else:
                raw = RawResult(Status.OPTIMAL, "optimal", forces=forces[i],
                                coefficients=lam[i], iterations=pivots[i], extras=extras)
            extras["polar_value"] = float(out["polar"][i])  # _finish scales it back
            append(self._finish(W_ext[i], raw, float(units[i])))  # with verify_forces' reasons
        return sols
