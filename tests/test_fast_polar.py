"""The fast polar LP (facet tables, warm dual simplex) against HiGHS's primal LP."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import gripbench as gb
from gripbench.programs import default_backend
from gripbench.programs.fast_polar import backend as fast_polar
from gripbench.programs.fast_polar.backend import ROUTE_NAMES, FastPolarLP
from gripbench.programs.fast_polar.dual_simplex import basis_from_vertex, certify, dual_simplex
from gripbench.programs.fast_polar.polar_space import PIVOT, POOL

METHODS = ("facets", "active_set")
SOFT = gb.SoftFinger(0.5, 0.2)


def optima(problem, wrenches):
    sols = problem.solve_many(wrenches)
    assert all(s.found for s in sols), [s.message for s in sols if not s.found][:3]
    return np.array([s.total_normal_force for s in sols]), sols


def assert_verified(grasp, wrenches, sols):
    """Check the Solution claims and re-check every returned force independently."""
    for sol, w_ext in zip(sols, wrenches):
        assert sol.found and sol.status is gb.Status.OPTIMAL
        assert np.all(sol.coefficients >= 0.0)
        check = gb.verify_forces(grasp, w_ext, sol.forces, sol.coefficients)
        assert check.ok, check.reasons
        assert sol.total_normal_force == pytest.approx(sol.coefficients.sum(), rel=1e-12)
        assert sol.extras["route"] in ROUTE_NAMES


@pytest.fixture(scope="module")
def flask_case():
    flask = gb.scenarios.whirling_flask("linear")
    _, wrenches = flask.trajectory(n_points=300)
    primal, _ = optima(gb.compile(flask.grasp, "primal_lp", J=10, K=1), wrenches)
    return flask.grasp, wrenches, primal


@pytest.mark.parametrize("method", METHODS)
def test_flask_trajectory_optima_equal_the_primal_lp(flask_case, method):
    grasp, wrenches, primal = flask_case
    fast = gb.compile(grasp, "polar_lp", "fast", J=10, K=1, method=method)
    assert fast.route == method
    values, sols = optima(fast, wrenches)
    np.testing.assert_allclose(values, primal, rtol=1e-9)
    np.testing.assert_allclose([s.extras["polar_value"] for s in sols], primal, rtol=1e-9)
    assert_verified(grasp, wrenches, sols)
    # one-at-a-time solves give the same optima
    single = np.array([fast.solve(w).total_normal_force for w in wrenches[::7]])
    np.testing.assert_allclose(single, values[::7], rtol=1e-12)


@pytest.mark.parametrize("method", METHODS)
def test_elliptical_flask_with_finer_rings(method):
    flask = gb.scenarios.whirling_flask("elliptical")
    _, wrenches = flask.trajectory(n_points=120)
    primal, _ = optima(gb.compile(flask.grasp, "primal_lp", J=8, K=2), wrenches)
    fast = gb.compile(flask.grasp, "polar_lp", "fast", J=8, K=2, method=method)
    values, sols = optima(fast, wrenches)
    np.testing.assert_allclose(values, primal, rtol=1e-9)
    assert_verified(flask.grasp, wrenches, sols)


def test_auto_picks_facets_for_the_flask_and_the_active_set_for_many_primitives():
    grasp = gb.scenarios.whirling_flask("elliptical").grasp
    small = gb.compile(grasp, "polar_lp", "fast", J=10, K=1)
    assert small.route == "facets"
    counts = small.facet_counts
    assert counts["n_primitives"] == 36 and counts["n_faces"] > 100
    assert counts["max_face_size"] > 6  # the symmetric flask has non-simplicial facets
    big = gb.compile(grasp, "polar_lp", "fast", J=10, K=4)
    assert big.n_prim > fast_polar.AUTO_MAX_PRIMITIVES and big.route == "active_set"
    assert big.facet_counts["n_faces"] is None and big.facet_counts["facet_error"]
    assert "polar_lp" in gb.formulations() and "fast" in gb.backends("polar_lp")
    assert default_backend("polar_lp") == "highs"


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("method", METHODS)
def test_random_mixed_grasps_match_the_primal_lp(
    random_sphere_grasp, random_wrenches, seed, method,
):
    rng = np.random.default_rng(100 + seed)
    m = int(rng.integers(3, 7))
    pool = [gb.HardFinger(0.6), gb.SoftFinger(0.4, 0.05), gb.SoftFinger(0.5, 0.1, "elliptical"),
            gb.Frictionless()]
    models = [pool[i] for i in rng.integers(0, len(pool), m)]
    models[:2] = [gb.SoftFinger(0.5, 0.1), gb.HardFinger(0.7)]
    grasp = random_sphere_grasp(rng, m, models, J=5, K=1)
    wrenches = random_wrenches(rng, 40, torque_scale=float(rng.choice([0.1, 1.0, 5.0])))
    primal, _ = optima(gb.compile(grasp, "primal_lp", J=5, K=1), wrenches)
    fast = gb.compile(grasp, "polar_lp", "fast", J=5, K=1, method=method)
    values, sols = optima(fast, wrenches)
    np.testing.assert_allclose(values, primal, rtol=1e-9)
    assert_verified(grasp, wrenches, sols)


def _ridge_wrenches(grasp, J, rng):
    """Wrenches whose -w_ext points at vertices, ridges and face centroids of conv(W)."""
    W = grasp.primitive_wrenches(J, 1)
    n = W.shape[1]
    picks = [W[:, j] for j in rng.choice(n, 6, replace=False)]  # vertices
    for _ in range(6):  # midpoints of pairs (ridges or interiors)
        a, b = rng.choice(n, 2, replace=False)
        picks.append(W[:, a] + W[:, b])
    return -np.array(picks)


@pytest.mark.parametrize("method", METHODS)
def test_degenerate_faces_of_a_symmetric_four_finger_grasp(square_grasp, random_wrenches, method):
    grasp = square_grasp(SOFT)
    on_face = np.array([-1.0, -1.0, 0.0, 0.0, 0.0, -1.0])
    paper = gb.solve(grasp, on_face, "polar_lp", J=8, K=1)
    assert paper.extras["face_size"] > 6  # the oracle says: a face with > 6 wrenches
    rng = np.random.default_rng(7)
    wrenches = np.vstack([on_face, 2.5 * on_face, _ridge_wrenches(grasp, 8, rng),
                          random_wrenches(rng, 10)])
    primal, _ = optima(gb.compile(grasp, "primal_lp", J=8, K=1), wrenches)
    fast = gb.compile(grasp, "polar_lp", "fast", J=8, K=1, method=method)
    values, sols = optima(fast, wrenches)
    np.testing.assert_allclose(values, primal, rtol=1e-9)
    assert_verified(grasp, wrenches, sols)
    assert fast.solve(on_face).total_normal_force == pytest.approx(primal[0], rel=1e-9)


def test_flask_wrenches_aimed_at_its_largest_faces(flask_case):
    grasp = flask_case[0]
    fast = gb.compile(grasp, "polar_lp", "fast", J=10, K=1, method="facets")
    table = fast.facets
    big = np.flatnonzero(table.face_size > 6)
    assert big.size > 0
    Ws, W = fast.Ws, grasp.primitive_wrenches(10, 1)
    wrenches = []
    for f in big[:8]:
        on = np.flatnonzero(table.face_u[f] @ Ws >= 1 - 1e-9)
        wrenches.append(-W[:, on].sum(axis=1))  # the face's centroid direction
        wrenches.append(-W[:, on[:2]].sum(axis=1))  # an edge of the face
    wrenches = np.array(wrenches)
    primal, _ = optima(gb.compile(grasp, "primal_lp", J=10, K=1), wrenches)
    values, sols = optima(fast, wrenches)
    np.testing.assert_allclose(values, primal, rtol=1e-9)
    assert_verified(grasp, wrenches, sols)


FLASK_FAST = {}


def _flask_fast(method):
    if method not in FLASK_FAST:
        grasp = gb.scenarios.whirling_flask("linear").grasp
        FLASK_FAST[method] = (
            gb.compile(grasp, "polar_lp", "fast", J=6, K=1, method=method),
            gb.compile(grasp, "primal_lp", J=6, K=1),
        )
    return FLASK_FAST[method]


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(w=arrays(float, 6, elements=st.floats(-50, 50, allow_subnormal=False)),
       method=st.sampled_from(METHODS), single=st.booleans())
def test_any_wrench_matches_the_primal_lp(w, method, single):
    assume(np.abs(w).max() >= 0.01)  # HiGHS's absolute tolerances swallow tinier wrenches
    fast, primal = _flask_fast(method)
    ref = primal.solve(w)
    sol = fast.solve(w) if single else fast.solve_many(w[None, :])[0]
    assert sol.found and ref.found
    assert sol.total_normal_force == pytest.approx(ref.total_normal_force, rel=1e-9, abs=1e-12)
    assert np.all(sol.coefficients >= 0)


@pytest.mark.slow
@settings(max_examples=200, deadline=None)
@given(w=arrays(float, 6, elements=st.floats(allow_nan=True, allow_infinity=True,
                                             allow_subnormal=True)))
def test_the_compiled_wrench_unit_is_the_batch_one(w):
    """One wrench's unit and unit-free wrench (compiled) are those of solve_many's scaling."""
    fast, _ = _flask_fast("facets")
    if not np.isfinite(w).all():
        with pytest.raises(gb.InputError, match="finite"):
            fast._unit_free(w)
        return
    got, unit = fast._unit_free(w)
    want = float(fast.wrench_scale(w[None, :])[0])
    assert unit == want
    with np.errstate(over="ignore", invalid="ignore"):
        np.testing.assert_array_equal(got, w / unit if unit else w)


def test_zero_wrench_needs_no_force(square_grasp):
    fast = gb.compile(square_grasp(SOFT), "polar_lp", "fast", J=6, K=1)
    sol = fast.solve(np.zeros(6))
    assert sol.found and sol.total_normal_force == 0.0
    assert np.all(sol.forces == 0.0)


def test_solve_many_assigns_the_amortized_time(square_grasp, random_wrenches):
    fast = gb.compile(square_grasp(SOFT), "polar_lp", "fast", J=6, K=1)
    sols = fast.solve_many(random_wrenches(np.random.default_rng(3), 25))
    times = {s.solve_time for s in sols}
    assert len(times) == 1 and times.pop() > 0.0
    assert all(s.extras["batch_size"] == 25 for s in sols)
    assert fast.solve_many(np.empty((0, 6))) == []


def test_a_tight_pivot_limit_falls_back_to_highs_and_stays_exact(
    random_sphere_grasp, random_wrenches,
):
    rng = np.random.default_rng(11)
    grasp = random_sphere_grasp(rng, 5, SOFT, J=6)
    wrenches = random_wrenches(rng, 30)
    primal, _ = optima(gb.compile(grasp, "primal_lp", J=6, K=1), wrenches)
    fast = gb.compile(grasp, "polar_lp", "fast", J=6, K=1, method="active_set", max_pivots=1)
    values, sols = optima(fast, wrenches)
    np.testing.assert_allclose(values, primal, rtol=1e-9)
    routes = {s.extras["route"] for s in sols}
    assert "highs" in routes  # random wrenches are far apart: one pivot is not enough


def test_not_force_closure_is_refused(square_grasp):
    with pytest.raises(gb.NotForceClosureError, match="not force-closure"):
        gb.compile(square_grasp(gb.Frictionless()), "polar_lp", "fast", J=4)


@pytest.mark.parametrize(
    "options, match",
    [({"method": "simplex"}, "method"), ({"max_pivots": 0}, "max_pivots"),
     ({"pool_capacity": -1}, "pool_capacity"), ({"J": 2}, "J")],
)
def test_bad_options_raise_input_error(square_grasp, options, match):
    with pytest.raises(gb.InputError, match=match):
        gb.compile(square_grasp(SOFT), "polar_lp", "fast", **options)


@pytest.mark.parametrize(
    "w_ext, match",
    [(np.ones(5), "shape"), (np.full(6, np.nan), "finite"), ("up", "numeric")],
)
def test_bad_wrenches_raise_input_error(square_grasp, w_ext, match):
    fast = gb.compile(square_grasp(SOFT), "polar_lp", "fast", J=4)
    with pytest.raises(gb.InputError, match=match):
        fast.solve(w_ext)
    with pytest.raises(gb.InputError):
        fast.solve_many(np.ones((3, 7)))
    with pytest.raises(gb.InputError, match="finite"):
        fast.solve_many(np.array([[0.0] * 6, [np.inf] + [0.0] * 5]))


# ------------------------------------------------------- the pieces: simplex, verification


def test_dual_simplex_reaches_the_optimum_from_any_facet_with_either_rule(
    random_sphere_grasp, random_wrenches,
):
    rng = np.random.default_rng(5)
    grasp = random_sphere_grasp(rng, 4, SOFT, J=6)
    fast = gb.compile(grasp, "polar_lp", "fast", J=6, K=1, method="facets")
    primal = gb.compile(grasp, "primal_lp", J=6, K=1)
    table = fast.facets
    for w in random_wrenches(rng, 10):
        zs = -w / fast.row_scale
        start = table.bases[rng.integers(table.n_simplices)]
        ref = primal.solve(w).total_normal_force
        for bland_after in (0, 1000):
            res = dual_simplex(fast.Ws, zs, start, bland_after=bland_after)
            assert res.optimal and certify(fast.Ws, res.x, res.u)
            assert res.x.sum() == pytest.approx(ref, rel=1e-9)
            assert zs @ res.u == pytest.approx(ref, rel=1e-9)


@pytest.mark.parametrize("kinds", [("frictionless", "hard"), ("hard",), ("linear",),
                                   ("elliptical",), ("frictionless", "hard", "linear",
                                                     "elliptical")],
                         ids=lambda k: "-".join(k))
def test_compiled_dual_simplex_equals_the_numpy_one(random_fc_grasp, random_wrenches, kinds):
    """Same verdict and optimum from the same start (bases may differ on degenerate ties)."""
    from gripbench.programs.fast_polar.simplex_kernel import dual_simplex_compiled

    grasp = random_fc_grasp(7 + len(kinds), m=5, kinds=kinds)
    fast = FastPolarLP(grasp, J=6, K=2, method="facets")
    table, Ws = fast.facets, fast.Ws
    rng = np.random.default_rng(len(kinds))
    wrenches = random_wrenches(rng, 40)
    wrenches[-1] = np.r_[0.0, 0.0, 0.0, 0.0, 0.0, 1.0] + 1e-9  # may be outside the cone
    outcomes = set()
    for w in wrenches:
        zs = -w / fast.row_scale
        slot = int(rng.integers(table.n_simplices))
        for inverse in (table.inverses[slot], None):
            for bland_after, limit in ((30, 200), (0, 200), (1000, 2)):
                kw = {"max_pivots": limit, "bland_after": bland_after}
                ref = dual_simplex(Ws, zs, table.bases[slot], inverse, **kw)
                got = dual_simplex_compiled(Ws, zs, table.bases[slot], inverse, **kw)
                assert got.optimal == ref.optimal and got.message == ref.message
                outcomes.add(ref.message)
                if ref.optimal:
                    assert got.x.sum() == pytest.approx(ref.x.sum(), rel=1e-10)
                    assert certify(Ws, got.x, got.u)
                    np.testing.assert_allclose(got.inverse @ Ws[:, got.basis], np.eye(6),
                                               atol=1e-9)
                assert got.pivots <= limit
    assert "" in outcomes and "pivot limit 2 reached" in outcomes


def test_compiled_dual_simplex_reports_a_singular_start(square_grasp):
    from gripbench.programs.fast_polar.simplex_kernel import dual_simplex_compiled

    fast = gb.compile(square_grasp(SOFT), "polar_lp", "fast", J=6, K=1, method="facets")
    basis = np.array([0, 0, 1, 2, 3, 4])  # a repeated column
    for solver in (dual_simplex, dual_simplex_compiled):
        res = solver(fast.Ws, -fast.Ws[:, :6].sum(axis=1), basis)
        assert not res.optimal and res.message == "singular starting basis"


def test_basis_from_vertex_and_infeasible_wrench(square_grasp):
    fast = gb.compile(square_grasp(SOFT), "polar_lp", "fast", J=6, K=1, method="facets")
    u = fast.facets.u[0]
    basis = basis_from_vertex(fast.Ws, u)
    assert basis is not None and np.allclose(u @ fast.Ws[:, basis], 1.0)
    assert basis_from_vertex(fast.Ws, 0.5 * u) is None  # not a vertex: empty face
    # outside the cone of a sub-matrix: the simplex reports infeasibility
    sub = fast.Ws[:, basis]
    res = dual_simplex(sub, -sub.sum(axis=1), np.arange(6))
    assert not res.optimal and "infeasible" in res.message
    from gripbench.programs.fast_polar.simplex_kernel import dual_simplex_compiled

    assert dual_simplex_compiled(sub, -sub.sum(axis=1), np.arange(6)).message == res.message


def test_single_solves_in_any_order_equal_the_batch(flask_case):
    """The facet route tries the previous answer's simplex first; the order must not matter."""
    grasp, wrenches, primal = flask_case
    fast = gb.compile(grasp, "polar_lp", "fast", J=10, K=1, method="facets")
    order = np.random.default_rng(3).permutation(len(wrenches))
    sols = [fast.solve(wrenches[i]) for i in order]
    assert_verified(grasp, wrenches[order], sols)
    np.testing.assert_allclose([s.total_normal_force for s in sols], primal[order], rtol=1e-9)
    np.testing.assert_allclose([s.extras["polar_value"] for s in sols], primal[order],
                               rtol=1e-9)


def test_rejected_forces_get_the_reasons_of_verify_forces(square_grasp):
    fast = gb.compile(square_grasp(SOFT), "polar_lp", "fast", J=6, K=1)
    broken = FastPolarLP(square_grasp(SOFT), J=6, K=1)
    broken.space.S_T *= 1.5  # every force 50% too large: equilibrium must fail
    w = np.array([0.3, -1.0, 0.2, 0.1, 0.0, -0.4])
    assert fast.solve(w).found
    for sol in (broken.solve(w), broken.solve_many(w[None, :])[0]):
        assert not sol.found and sol.status is gb.Status.VERIFICATION_FAILED
        assert "equilibrium residual" in sol.message and sol.forces is None


def test_auto_builds_the_facet_table_within_its_predicted_budget():
    grasp = gb.scenarios.random_grasp(6, np.random.default_rng(0))  # N = 72 > the old 64
    fast = gb.compile(grasp, "polar_lp", "fast", J=10, K=1)
    assert fast.n_prim > 64 and fast.route == "facets"
    assert fast_polar.predicted_facet_build(fast.n_prim) <= fast_polar.AUTO_BUILD_BUDGET
    assert fast_polar.predicted_facet_build(fast_polar.AUTO_MAX_PRIMITIVES + 1) > \
        fast_polar.AUTO_BUILD_BUDGET


@pytest.mark.slow
def test_route_costs_table_says_which_route_auto_took_and_why_it_loses():
    from gripbench.studies.route_costs import ROUTE_COLUMNS, route_costs

    table = route_costs(flask_grid=((4, 1), (10, 8)), fingers=(3,),
                        random_cases=(("hard", 4, 6, 1),), n_wrenches=6, rounds=1,
                        facet_max=100)
    assert list(table.columns) == list(ROUTE_COLUMNS) and len(table) == 4
    assert list(table.model) == ["elliptical", "elliptical", "linear", "hard"]
    assert set(table["auto_route"]) <= {"facets", "active_set"}
    assert (table[["active_set_us", "auto_us", "socp_clarabel_us", "socp_batch_us",
                   "auto_cpu_us", "exact_cpu_us"]] > 0).all(axis=None)
    np.testing.assert_allclose(table.auto_over_exact_cpu, table.auto_cpu_us / table.exact_cpu_us)
    big = table[(table.J == 10) & (table.K == 8)].iloc[0]
    assert big.auto_route == "active_set" and "not built" in big.note
    np.testing.assert_allclose(table["auto_over_exact"],
                               table["auto_us"] / table[["socp_clarabel_us",
                                                         "socp_batch_us"]].min(axis=1))


@pytest.mark.parametrize("kinds", [("frictionless", "hard"), ("hard",), ("linear",),
                                   ("elliptical",), ("frictionless", "hard", "linear",
                                                     "elliptical")],
                         ids=lambda k: "-".join(k))
def test_compiled_facet_lookup_equals_the_numpy_rule(random_fc_grasp, random_wrenches, kinds):
    """fill_one (compiled) and solve_one (numpy) pick the same simplex, lambda and forces."""
    grasp = random_fc_grasp(len(kinds), m=5, kinds=kinds)
    fast = FastPolarLP(grasp, J=6, K=1, method="facets")
    route, space = fast._route, fast.space
    wrenches = random_wrenches(4, 80)
    wrenches[40:] = wrenches[40] + 1e-3 * np.cumsum(wrenches[40:], axis=0)  # a trajectory
    out = np.empty(route.out_width)
    n = fast.n_prim
    for w in wrenches:
        want = route.solve_one(w * space.neg_inv_scale)
        value = route.fill_one(w, out)
        if want is None:
            assert np.isnan(value)
            continue
        x, basis, ref_value = want
        lam = np.zeros(n)
        lam[basis] = x
        assert value == pytest.approx(ref_value, rel=1e-12)
        np.testing.assert_allclose(out[:n], lam, rtol=1e-12, atol=1e-14 * lam.sum())
        np.testing.assert_allclose(out[n:], lam @ space.S_T, rtol=1e-10,
                                   atol=1e-13 * lam.sum())
    assert route._ints[3] == route._last  # both remember the same simplex


def test_a_wrench_the_compiled_lookup_cannot_certify_takes_the_general_path(flask_case):
    grasp, wrenches, primal = flask_case
    fast = gb.compile(grasp, "polar_lp", "fast", J=10, K=1, method="facets")
    fast._route.fill_one(wrenches[0], np.empty(fast._route.out_width))  # load the kernel
    fast._route._floats[6:6 + 36 * fast.facets.n_simplices] *= -1.0  # x < 0: none holds z
    assert np.isnan(fast._route.fill_one(wrenches[1], np.empty(fast._route.out_width)))
    sols = [fast.solve(w) for w in wrenches[:5]]
    assert_verified(grasp, wrenches[:5], sols)
    np.testing.assert_allclose([s.total_normal_force for s in sols], primal[:5], rtol=1e-9)


def test_the_lean_single_path_gives_the_solution_of_the_general_path(flask_case, monkeypatch):
    """solve() through _solve_flat and through _solve (the batch path): the same fields."""
    grasp, wrenches, _ = flask_case
    lean = gb.compile(grasp, "polar_lp", "fast", J=10, K=1)
    general = gb.compile(grasp, "polar_lp", "fast", J=10, K=1)
    monkeypatch.setattr(general, "_solve_flat", lambda w: None)
    strided = np.asfortranarray(wrenches)[5]  # not C-contiguous: the float checks' path
    assert not strided.flags.c_contiguous
    frozen = wrenches[7].copy()
    frozen.flags.writeable = False  # read-only: the float checks' path too
    for w in [*wrenches[::37], 1e-200 * wrenches[3], 1e200 * wrenches[4], strided, frozen,
              wrenches[6].tolist()]:
        a, b = lean.solve(w), general.solve(w)
        assert a.found and b.found
        for name in ("formulation", "backend", "solver", "status", "backend_status",
                     "iterations", "message", "build_time"):
            assert getattr(a, name) == getattr(b, name) or name == "build_time"
        for name in ("total_normal_force", "objective"):
            assert getattr(a, name) == pytest.approx(getattr(b, name), rel=1e-12)
        np.testing.assert_allclose(a.forces, b.forces, rtol=1e-9, atol=1e-12 * np.abs(
            b.forces).max())
        np.testing.assert_allclose(a.coefficients, b.coefficients, rtol=1e-9,
                                   atol=1e-12 * b.coefficients.max())
        assert a.residual <= 1e-9 and a.cone_violation <= 1e-9
        assert a.extras.keys() == b.extras.keys() >= {"route", "pivots", "polar_value",
                                                      "batch_size", "wrench_scale"}
        assert a.extras["polar_value"] == pytest.approx(b.extras["polar_value"], rel=1e-12)
        assert a.extras["wrench_scale"] == b.extras["wrench_scale"]
        assert a.solve_time >= a.backend_time + a.verification_time > 0
    for zero in (np.zeros(6), [0.0] * 6):  # the zero wrench, also read-only
        for sol in (lean.solve(zero), lean.solve(np.array(zero).copy())):
            assert sol.found and sol.total_normal_force == 0.0
    frozen_zero = np.zeros(6)
    frozen_zero.flags.writeable = False
    assert lean.solve(frozen_zero).found
    broken = gb.compile(grasp, "polar_lp", "fast", J=10, K=1)
    broken.space.S_T *= 1.5  # the lean path's forces fail verification: the reasons
    sol = broken.solve(wrenches[0])
    assert sol.status is gb.Status.VERIFICATION_FAILED and "equilibrium residual" in sol.message
    assert sol.extras["rejected_forces"].shape == (grasp.m, 4)


@pytest.mark.parametrize("model, m, J, K", [("elliptical", 6, 8, 2), ("hard", 5, 10, 1),
                                            ("mixed", 6, 6, 2), ("linear", 4, 10, 1)])
def test_compiled_active_set_pass_equals_the_numpy_loop(model, m, J, K):
    """Solve (compiled misses) and solve_reference (numpy) from fresh pools: same answers."""
    rng = np.random.default_rng(m * J)
    grasp = gb.scenarios.random_grasp(m, rng, model=model)
    wrenches, _ = gb.scenarios.random_wrenches(60, rng)
    wrenches[30:] = wrenches[30] + 0.02 * np.cumsum(wrenches[30:], axis=0)  # a trajectory
    Zs = wrenches / np.abs(wrenches).max(axis=1)[:, None]
    routes = [FastPolarLP(grasp, J=J, K=K, method="active_set") for _ in range(2)]
    Zs = Zs * routes[0].space.neg_inv_scale
    got, ref = routes[0]._route.solve(Zs), routes[1]._route.solve_reference(Zs)
    np.testing.assert_allclose(got.X.sum(axis=1), ref.X.sum(axis=1), rtol=1e-10)
    np.testing.assert_allclose(np.einsum("ij,ij->i", Zs, got.U), got.X.sum(axis=1), rtol=1e-9)
    assert (got.code == ref.code).mean() >= 0.9 and set(got.code) >= {POOL, PIVOT}
    Ws = routes[0].Ws
    for x, u in zip(got.X, got.U):
        assert certify(Ws, x, u)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", Ws[:, got.bases].transpose(1, 0, 2),
                                         got.X), Zs, atol=1e-10)
    pool = routes[0]._route.pool
    assert len(pool._known) == pool.size == len({tuple(k) for k in pool.keys[: pool.size]})
    # the pool persists: the same wrenches again are all answered by it
    again = routes[0]._route.solve(Zs)
    assert set(again.code) == {POOL}


def test_compiled_active_set_pass_hands_failed_simplices_to_the_fallback():
    rng = np.random.default_rng(11)
    grasp = gb.scenarios.random_grasp(6, rng, model="elliptical")
    wrenches, _ = gb.scenarios.random_wrenches(40, rng)
    primal, _ = optima(gb.compile(grasp, "primal_lp", J=8, K=2), wrenches)
    fast = gb.compile(grasp, "polar_lp", "fast", J=8, K=2, method="active_set", max_pivots=1)
    values, sols = optima(fast, wrenches)
    np.testing.assert_allclose(values, primal, rtol=1e-9)
    assert_verified(grasp, wrenches, sols)
    routes = {s.extras["route"] for s in sols}
    assert "highs" in routes and "active_set" in routes


@pytest.mark.slow
def test_auto_measures_both_routes_on_its_first_large_batch_and_keeps_the_cheaper():
    flask = gb.scenarios.whirling_flask("elliptical")
    _, wrenches = flask.trajectory(n_points=fast_polar.PROBE_MIN_BATCH + 6)
    primal, _ = optima(gb.compile(flask.grasp, "primal_lp", J=16, K=1), wrenches)
    fast = gb.compile(flask.grasp, "polar_lp", "fast", J=16, K=1)
    assert fast.route == "facets" and fast.route_probe == {}
    small = fast_polar.PROBE_MIN_BATCH - 1
    values, _ = optima(fast, wrenches[:small])  # too few wrenches to measure: the table
    assert fast.route_probe == {} and fast.route == "facets"
    values, sols = optima(fast, wrenches)
    probe = fast.facet_counts["route_probe"]
    assert set(probe) == {"facets", "active_set"} and min(probe.values()) > 0
    keep = probe["facets"] < fast_polar.PROBE_MARGIN * probe["active_set"]
    assert fast.route == ("facets" if keep else "active_set")
    np.testing.assert_allclose(values, primal, rtol=1e-9)
    assert_verified(flask.grasp, wrenches, sols)
    want = {"facets"} if fast.route == "facets" else {"active_set", "dual_simplex"}
    assert {s.extras["route"] for s in sols} <= want | {"highs"}
    again, _ = optima(fast, wrenches[::-1])  # the choice stays; no second probe
    assert fast.facet_counts["route_probe"] == probe
    np.testing.assert_allclose(again, primal[::-1], rtol=1e-9)
    assert fast.solve(wrenches[5]).extras["route"] == "facets"  # single solves: the table


def test_route_batches_join_with_their_nnls_rows_shifted():
    from gripbench.programs.fast_polar.polar_space import RouteBatch

    def batch(n, code, full):
        rb = RouteBatch.start(np.full((n, 6), float(code)), np.zeros((n, 6), dtype=np.intp),
                              np.zeros((n, 6)), code)
        rb.full.update(full)
        return rb

    joined = RouteBatch.concat(batch(2, 0, {1: np.ones(3)}), batch(3, 1, {0: np.zeros(3)}))
    assert joined.X.shape == (5, 6) and list(joined.code) == [0, 0, 1, 1, 1]
    assert sorted(joined.full) == [1, 2] and joined.full[2].sum() == 0.0


def _route_row(**kw):
    row = {"scenario": "flask", "model": "elliptical", "m": 3, "J": 16, "K": 1,
           "n_primitives": 54, "n_faces": 2614.0, "n_simplices": 3736.0,
           "facet_build_s": 0.1, "auto_route": "active_set", "facets_us": 30.0,
           "active_set_us": 25.0, "auto_us": 26.0, "socp_clarabel_us": 300.0,
           "socp_batch_us": 60.0, "note": ""}
    row.update(kw)
    row["auto_over_exact"] = row["auto_us"] / min(row["socp_clarabel_us"], row["socp_batch_us"])
    row.setdefault("auto_cpu_us", row["auto_us"])
    row.setdefault("exact_cpu_us", min(row["socp_clarabel_us"], row["socp_batch_us"]))
    row["auto_over_exact_cpu"] = row["auto_cpu_us"] / row["exact_cpu_us"]
    return row


def test_route_finding_says_where_auto_lost_and_why_from_the_table():
    from gripbench.report.findings import findings
    from gripbench.studies.route_costs import ROUTE_COLUMNS, _why_slower

    lost_probe = _route_row(J=32, auto_us=70.0, socp_batch_us=60.0)  # active set forced: 25
    lost_all = _route_row(J=10, K=4, n_primitives=216, facets_us=90.0, active_set_us=80.0,
                          auto_us=85.0, socp_batch_us=50.0)
    lost_load = _route_row(J=8, facets_us=70.0, active_set_us=75.0, auto_us=72.0,
                           socp_batch_us=65.0, auto_cpu_us=30.0, exact_cpu_us=60.0)
    for row in (lost_probe, lost_all, lost_load):
        row["note"] = _why_slower(row)
    assert "active_set forced took 25 us" in lost_probe["note"]
    assert "every fast route was slower" in lost_all["note"] and "N = 216" in lost_all["note"]
    assert "1.70x socp/batch" in lost_all["note"] and "CPU" not in lost_all["note"]
    assert "0.50x in CPU time (30 against 60 us)" in lost_load["note"]
    table = pd.DataFrame([_route_row(), lost_probe, lost_all, lost_load],
                         columns=list(ROUTE_COLUMNS))
    (found,) = findings({"routes": {"route_costs": table}})
    assert "in 1 of 4 cases" in found.claim
    from gripbench.report.findings import MAX_WORDS, word_count
    from gripbench.report.sections.routes import render_routes

    section = render_routes({"route_costs": table}, None)
    for row in (lost_probe, lost_all, lost_load):
        assert row["note"] in section  # the section says why; the finding counts and names
        loss = 100 * (row["auto_over_exact"] - 1)
        assert f"J = {row['J']}, K = {row['K']}, by {loss:.2g} %" in found.measured
    assert word_count(found.measured) <= MAX_WORDS
    assert found.values["auto_loses"] == 3
    assert found.values["auto_over_exact_max"] == pytest.approx(85.0 / 50.0)
    assert found.values["auto_over_exact_cpu_max"] == pytest.approx(85.0 / 50.0)
    table = pd.DataFrame([_route_row()], columns=list(ROUTE_COLUMNS))
    (found,) = findings({"routes": {"route_costs": table}})
    assert "in every case measured" in found.claim and "slower in none" in found.measured


def test_compile_kernels_loads_every_compiled_module_of_the_fast_backend():
    import sys

    from gripbench.kernel_warmup import compile_fast_polar_kernels

    assert compile_fast_polar_kernels() >= 0.0
    for name in ("gripbench.verify.kernel", "gripbench.programs.fast_polar.facet_kernel",
                 "gripbench.programs.fast_polar.simplex_kernel",
                 "gripbench.programs.fast_polar.active_set_kernel"):
        assert name in sys.modules and sys.modules[name].__name__ == name


@pytest.mark.parametrize("kinds", [None, ("hard",), ("linear",), ("elliptical",),
                                   ("frictionless", "hard", "linear", "elliptical")],
                         ids=lambda k: "flask" if k is None else "-".join(k))
def test_walk_over_the_edges_of_the_polar_reaches_the_best_face(random_fc_grasp, kinds):
    """From any face, the walk to better neighbours ends on a face of the largest z^T u_f."""
    if kinds is None:
        fast = FastPolarLP(gb.scenarios.whirling_flask("elliptical").grasp, J=10, K=1,
                           method="facets")
    else:
        fast = FastPolarLP(random_fc_grasp(len(kinds) + 20, m=5, kinds=kinds), J=6, K=2,
                           method="facets")
    t, route = fast.facets, fast._route
    starts, adj = t.adjacency_start, t.adjacency
    assert starts[0] == 0 and starts[-1] == len(adj) and np.all(np.diff(starts) >= 1)
    edges = {(f, int(g)) for f in range(t.n_faces) for g in adj[starts[f]:starts[f + 1]]}
    assert all((g, f) in edges for f, g in edges) and all(f != g for f, g in edges)
    assert np.array_equal(t.face_of[t.members[:, 0]], np.arange(t.n_faces))
    rng = np.random.default_rng(3)
    Z = rng.normal(size=(200, 6))
    begin = rng.integers(0, t.n_faces, size=len(Z))
    moved = 0
    for z, f in zip(Z, begin.tolist()):
        face = route._walk(z, f)
        best = (t.face_u @ z).max()
        assert t.face_u[face] @ z == pytest.approx(best, rel=1e-12, abs=1e-12)
        moved += face != f
    assert moved > len(Z) // 2  # the walks did go somewhere
