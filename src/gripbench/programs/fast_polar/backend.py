"""A fast, exact solver of the paper's polar LP (24): facet tables and a warm dual simplex.

Registered as ``compile(grasp, "polar_lp", backend="fast")``; the paper's HiGHS model stays
the default backend of ``polar_lp``. The optimum is the same linearized DFD optimum
``s_min = p(-w_ext)`` (to round-off), with edge coefficients and forces verified like every
other backend's. Two routes (``method=``):

``"facets"`` (:mod:`.facet_route`)
    Once per grasp, Qhull enumerates the facets of ``Q = conv(W)``; per wrench
    ``z = -w_ext`` the polar LP's value is ``max_f z^T u_f`` (Theorem 1): one matrix product
    and an argmax over the faces, the coefficients from a simplex of the face.
``"active_set"`` (:mod:`.active_set_route`)
    No enumeration: a persistent pool of optimal bases, grown by a warm dual simplex from
    the pool's best basis for each wrench it does not certify.
``"auto"`` (default)
    The facet table is built when its predicted build (:data:`FACET_BUILD_COEF`,
    :data:`FACET_BUILD_EXP`) fits :data:`AUTO_BUILD_BUDGET` (up to
    :data:`AUTO_MAX_PRIMITIVES` primitive wrenches) and Qhull succeeds with at most
    :data:`AUTO_MAX_SIMPLICES` simplices; otherwise the route is ``"active_set"``. With a
    table, the route of ``solve_many`` is chosen by measured cost: the first batch of at
    least :data:`PROBE_MIN_BATCH` wrenches solves its first wrenches with both routes
    (:data:`PROBE_WARM` untimed, then :data:`PROBE_WRENCHES` timed in CPU time of the
    calling thread; smaller batches before it take the table), and that batch and the
    later ones take the table only if it cost less than :data:`PROBE_MARGIN` of the active
    set, else the active set (the per-wrench costs are in
    :attr:`FastPolarLP.route_probe`). Which one wins depends on the wrenches as much as
    on the grasp: along a trajectory the active set pivots a step or two over ``N``
    columns while the table scans its faces (thousands on fine rings), for scattered
    wrenches the table's one product beats the pivots. Single solves always use the table
    (one compiled call). The route is :attr:`FastPolarLP.route` and, per wrench,
    ``Solution.extras["route"]``.

Exactness. Every accepted answer carries its own optimality certificate: a basis ``B``
whose polar point ``u = Ws_B^{-T} 1`` satisfies ``Ws^T u <= 1`` (to 1e-11) and whose
``lambda_B`` is ``>= 0`` (to 1e-12 of its sum), so that ``1^T lambda = z^T u`` is both a
primal and a dual value. A wrench that cannot be certified (pivot limit, a singular basis)
falls back to the kept HiGHS polar LP and a basis of its vertex, then NNLS on the face;
``extras["route"]`` then says ``"highs"``.

Timing. The backend implements the batch hook of :class:`~.base.CompiledProblem`:
``solve_many`` works on the whole (n, 6) array at once (the face or pool look-up, the
coefficients and the forces are array operations; only the misses of the pool are per
wrench), and the base class verifies and times it like every backend: each solution's
``solve_time`` is the batch's wall time divided by ``n`` (``extras["batch_size"]`` is
``n``). ``solve`` times one call, validation and verification included.
``Solution.solver_time`` is the clock around exactly the route's call (the facet table's
one compiled call for ``solve``; the route's batch call over ``n`` for ``solve_many``, its
pivots and, for uncertified wrenches, the HiGHS fallback included); the assembly of the
forces from the coefficients is not in it.

The grasp must be force-closure under the linearization (the origin inside ``Q``), as for
the paper's algorithm; otherwise :class:`~gripbench.NotForceClosureError` is raised (use
``polar_lp`` with ``require_force_closure=False``, or ``primal_lp``).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from gripbench.errors import InputError, SolverError
from gripbench.model.closure import require_force_closure
from gripbench.model.grasp import Grasp
from gripbench.programs.base import CompiledProblem, RawBatch, RawResult
from gripbench.programs.fast_polar.active_set_route import ActiveSetRoute
from gripbench.programs.fast_polar.facet_route import FacetRoute
from gripbench.programs.fast_polar.polar_facets import FacetTable, QhullError, enumerate_facets
from gripbench.programs.fast_polar.polar_space import (
    FAILED,
    POOL,
    ROUTE_NAMES,
    PolarSpace,
    RouteBatch,
)
from gripbench.programs.raw_result import FlatAnswer
from gripbench.programs.solution import Status
from gripbench.verify import Tolerances

__all__ = [
    "AUTO_BUILD_BUDGET", "AUTO_MAX_PRIMITIVES", "AUTO_MAX_SIMPLICES", "FACET_BUILD_COEF",
    "FACET_BUILD_EXP", "METHODS", "PROBE_MARGIN", "PROBE_MIN_BATCH", "PROBE_WARM",
    "PROBE_WRENCHES", "ROUTE_NAMES",
    "FastPolarLP", "predicted_facet_build",
]

METHODS = ("auto", "facets", "active_set")
FACET_BUILD_COEF, FACET_BUILD_EXP = 3.0e-6, 2.3
"""Cost model of the facet table's build (Qhull and the 6 x 6 inverses), in seconds:
``FACET_BUILD_COEF * N ** FACET_BUILD_EXP`` for ``N`` primitive wrenches, fitted (log-log) to
the builds measured on two busy cores (4-15 ms at N <= 42, 60 ms at N = 54-60, 300-500 ms
at N = 100-186; :func:`gripbench.studies.route_costs.route_costs` records ``facet_build_s``)."""
AUTO_BUILD_BUDGET = 0.5
"""``method="auto"`` builds the facet table when its predicted build is at most this many
seconds. Per wrench the facet table beat the active set at every size measured (N = 18 to
186; on 4-finger random grasps 66 us against 248-263 us), so the per-wrench part of the
cost model always favours it and the build is what limits it."""
AUTO_MAX_PRIMITIVES = int((AUTO_BUILD_BUDGET / FACET_BUILD_COEF) ** (1.0 / FACET_BUILD_EXP))
"""The largest ``N`` within :data:`AUTO_BUILD_BUDGET` (186)."""
AUTO_MAX_SIMPLICES = 20_000
"""... and only when Qhull returns at most this many simplices."""
PROBE_WARM, PROBE_WRENCHES = 3, 8
"""The first large batch of ``method="auto"`` solves its first ``PROBE_WARM`` wrenches with
both routes untimed (caches, first calls, the pool's first bases), then the next
``PROBE_WRENCHES`` with both, timed, to measure which is cheaper."""
PROBE_MARGIN = 0.8
"""The facet table is kept only when its probe cost is below this fraction of the active
set's: the active set's pool is still learning during the probe, so the probe overstates
its cost along a trajectory (measured: the flask at J = 16, K = 2 and J = 8, K = 4)."""
PROBE_MIN_BATCH = 64
"""The smallest batch ``method="auto"`` probes on (the loser's probe then costs at most
about a sixth of its time on the batch)."""


def predicted_facet_build(n_prim: int) -> float:
    """Predicted seconds to build the facet table for ``n_prim`` primitive wrenches."""
    return FACET_BUILD_COEF * float(n_prim) ** FACET_BUILD_EXP


_FAILED_MESSAGE = "dual simplex and HiGHS fallback both failed"


def _positive_int(value: Any, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise InputError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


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
        self.method = method
        self.max_pivots = _positive_int(max_pivots, "max_pivots")
        capacity = _positive_int(pool_capacity, "pool_capacity")
        self.lin = grasp.linearize(self.J, self.K)
        require_force_closure(
            grasp, self.J, self.K, "the fast polar LP",
            "Use polar_lp with backend='highs' and require_force_closure=False, or primal_lp.",
        )
        self.space = PolarSpace(self.lin, self.tolerances.active, self.max_pivots)
        self.n_prim = self.space.n_prim
        self.facet_time = float("nan")
        self.facet_error = ""
        self.facets: FacetTable | None = self._facet_table(method, qhull_options)
        self._route: FacetRoute | ActiveSetRoute
        self._table: FacetRoute | None = None
        if self.facets is not None:
            self._route = self._table = FacetRoute(self.space, self.facets)
        else:
            self._route = ActiveSetRoute(self.space, capacity)
        self._capacity = capacity
        self._batch_route: FacetRoute | ActiveSetRoute = self._route
        self._probe = method == "auto" and self.facets is not None
        self._pool: ActiveSetRoute | None = None  # auto's second route, for the probe
        if self._probe and self.facets is not None:  # a table simplex is dual feasible
            t = self.facets
            self._pool = ActiveSetRoute(self.space, capacity, (t.bases[0], t.inverses[0], t.u[0]))
        self.route_probe: dict[str, float] = {}
        """Per-wrench CPU seconds of each route in ``auto``'s probe (empty before it)."""

    # ------------------------------------------------------------------ set-up
    def _facet_table(self, method: str, qhull_options: str) -> FacetTable | None:
        """Return the facet table when the route is ``facets``; None (and why) otherwise."""
        if method == "active_set":
            return None
        if method == "auto" and predicted_facet_build(self.n_prim) > AUTO_BUILD_BUDGET:
            self.facet_error = (
                f"{self.n_prim} primitive wrenches > {AUTO_MAX_PRIMITIVES}: predicted facet "
                f"build {predicted_facet_build(self.n_prim):.2g} s > {AUTO_BUILD_BUDGET} s"
            )
            return None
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
            return None
        finally:
            self.facet_time = time.perf_counter() - start
        if method == "auto" and table.n_simplices > AUTO_MAX_SIMPLICES:
            self.facet_error = f"{table.n_simplices} simplices > {AUTO_MAX_SIMPLICES}"
            return None
        return table

    @property
    def route(self) -> str:
        """The route of ``solve_many``: ``"facets"`` or ``"active_set"`` (see ``auto``)."""
        return self._batch_route.name

    @property
    def solver(self) -> str:
        """The solver that runs (see :attr:`CompiledProblem.solver`)."""
        return self._batch_route.solver

    @property
    def Ws(self) -> np.ndarray:
        """Row-scaled primitive wrenches (6, N)."""
        return self.space.Ws

    @property
    def row_scale(self) -> np.ndarray:
        """Norms of the rows of ``W`` (6,)."""
        return self.space.row_scale

    @property
    def facet_counts(self) -> dict[str, Any]:
        """Facet statistics: faces (vertices of Q*), simplices, Qhull time; pool size."""
        t = self.facets
        pool = getattr(self._batch_route, "pool", None)
        return {
            "route": self.route,
            "n_primitives": self.n_prim,
            "n_faces": None if t is None else t.n_faces,
            "n_simplices": None if t is None else t.n_simplices,
            "n_simplices_qhull": None if t is None else t.n_simplices_qhull,
            "max_face_size": None if t is None else int(t.face_size.max()),
            "facet_time": self.facet_time,
            "facet_error": self.facet_error,
            "pool_size": 0 if pool is None else pool.size,
            "route_probe": dict(self.route_probe),
        }

    # ------------------------------------------------------------------ backend hooks
    def _solve_flat(self, w_ext: np.ndarray) -> FlatAnswer | None:
        route = self._route
        if not isinstance(route, FacetRoute):
            return None
        out = np.empty(route.out_width)  # one compiled call: simplex, lambda, forces
        start = time.perf_counter()
        value = route.fill_one(w_ext, out)
        took = time.perf_counter() - start
        if value != value:  # NaN: no simplex of the table certifies it
            return None
        return FlatAnswer(out, self.n_prim, {"route": "facets", "pivots": 0,  # positional:
                                              "polar_value": value}, took)  # the hot path

    def _solve(self, w_ext: np.ndarray) -> RawResult:
        route = self._route  # the facet route's single path is _solve_flat
        start = time.perf_counter()
        one = None if isinstance(route, FacetRoute) else route.solve_one(
            w_ext * self.space.neg_inv_scale)
        took = time.perf_counter() - start
        if one is None:  # not certified by the table or the pool: the general path
            return self._solve_batch(w_ext.reshape(1, 6)).row(0)
        x, basis, value = one
        lam = np.zeros(self.n_prim)
        lam[basis] = x
        extras = {"route": ROUTE_NAMES[POOL], "pivots": 0, "polar_value": value}
        return RawResult(Status.OPTIMAL, "optimal", forces=lam @ self.space.S_T,
                         coefficients=lam, iterations=0, extras=extras, solver_time=took)

    def _solve_batch(self, wrenches: np.ndarray) -> RawBatch:
        n = len(wrenches)
        Zs = wrenches * self.space.neg_inv_scale
        start = time.perf_counter()  # the route's call: the compiled kernels (and fallbacks)
        if self._probe and n >= PROBE_MIN_BATCH:
            rb = self._probe_routes(Zs)
        else:
            rb = self._batch_route.solve(Zs)
        each = (time.perf_counter() - start) / n
        lam, forces = self.space.assemble(rb)
        polar = np.einsum("ij,ij->i", Zs, rb.U).tolist()
        codes, pivots = rb.code.tolist(), rb.pivots.tolist()
        failed = rb.code == FAILED
        ok, fail = Status.OPTIMAL, Status.SOLVER_FAILED
        return RawBatch(
            status=[fail if c == FAILED else ok for c in codes],
            backend_status=["failed" if c == FAILED else "optimal" for c in codes],
            forces=forces.reshape(n, self.grasp.m, 4),
            has_forces=~failed,
            coefficients=lam,
            iterations=pivots,
            messages=[_FAILED_MESSAGE if c == FAILED else "" for c in codes],
            extras=[{"route": ROUTE_NAMES[c], "pivots": p, "polar_value": v}
                    for c, p, v in zip(codes, pivots, polar)],
            solver_time=[each] * n,
        )

    def _probe_routes(self, Zs: np.ndarray) -> RouteBatch:
        """Solve the first wrenches with both routes, keep the cheaper; answer the batch."""
        self._probe = False
        table, pool = self._table, self._pool
        if table is None or pool is None:  # nothing to compare
            return self._batch_route.solve(Zs)
        table.load()
        pool.load()
        end = PROBE_WARM + PROBE_WRENCHES
        warm, head = Zs[:PROBE_WARM], Zs[PROBE_WARM:end]
        clock = time.thread_time  # CPU time: what another process takes is not counted
        first, answers, costs = {}, {}, {}
        for route in (table, pool):  # untimed: caches, first calls, the pool's first bases
            first[route.name] = route.solve(warm)
        for route in (table, pool):
            start = clock()
            answers[route.name] = route.solve(head)
            costs[route.name] = (clock() - start) / len(head)
        self.route_probe = costs
        keep_table = costs[table.name] < PROBE_MARGIN * costs[pool.name]
        winner = table if keep_table else pool
        self._batch_route = winner
        done = RouteBatch.concat(first[winner.name], answers[winner.name])
        return RouteBatch.concat(done, winner.solve(Zs[end:]))
