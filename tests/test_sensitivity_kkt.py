"""The sensitivity's KKT solves: kept-row LU, its SVD fallback, the polished point's factors."""

from __future__ import annotations

import numpy as np
import pytest

import gripbench as gb
from gripbench.analysis import conic_ift
from gripbench.analysis.conic_ift import (
    ConeProgram,
    polish,
    project,
    projection_derivative,
    solve_cone_program,
)
from gripbench.analysis.kkt_factor import KKTFactor, kkt_matrix
from gripbench.analysis.sensitivity import compute_sensitivity

CONES = [("zero", 3), ("nonneg", 5), ("soc", 4), ("soc", 3), ("soc", 4)]
ROWS = sum(size for _, size in CONES)


def _reference_projection(v):
    """Per-block projection onto the dual cone and its derivative (the textbook formulas)."""
    z, D, row = v.copy(), np.zeros((len(v), len(v))), 0
    for kind, size in CONES:
        blk, sl = v[row: row + size], slice(row, row + size)
        if kind == "zero":
            D[sl, sl] = np.eye(size)
        elif kind == "nonneg":
            z[sl] = np.maximum(blk, 0.0)
            D[sl, sl] = np.diag((blk > 0).astype(float))
        else:
            t, y = blk[0], blk[1:]
            r = np.linalg.norm(y)
            if r <= t:
                D[sl, sl] = np.eye(size)
            elif r <= -t:
                z[sl] = 0.0
            else:
                u = y / r
                z[sl] = 0.5 * (1 + t / r) * np.concatenate([[r], y])
                B = np.zeros((size, size))
                B[0, 0], B[0, 1:], B[1:, 0] = 1.0, u, u
                B[1:, 1:] = (1 + t / r) * np.eye(size - 1) - (t / r) * np.outer(u, u)
                D[sl, sl] = 0.5 * B
        row += size
    return z, D


def _random_v(rng):
    v = rng.normal(size=ROWS)
    row = 8
    for _, size in CONES[2:]:  # one block inside, one polar, one in between, in turn
        k = rng.integers(3)
        v[row] = [2.0, -2.0, 0.3][k] * np.linalg.norm(v[row + 1: row + size])
        row += size
    return v


@pytest.mark.parametrize("seed", range(5))
def test_vectorized_projections_match_the_per_block_formulas(seed):
    rng = np.random.default_rng(seed)
    for _ in range(20):
        v = _random_v(rng)
        z, D = _reference_projection(v)
        assert np.allclose(project(CONES, v), z, rtol=0, atol=1e-14)
        assert np.allclose(projection_derivative(CONES, v)[0], D, rtol=0, atol=1e-14)


@pytest.mark.parametrize("seed", range(5))
def test_kept_row_lu_solves_the_full_kkt_system(seed):
    rng = np.random.default_rng(seed)
    n = ROWS + 1  # more variables than rows: a full-rank A keeps M invertible
    L = rng.normal(size=(n, n))
    P, A = L @ L.T * (seed % 2) + np.eye(n), rng.normal(size=(ROWS, n))
    D = projection_derivative(CONES, _random_v(rng))[0]
    factor = KKTFactor(P, A, D)
    M = kkt_matrix(P, A, D)
    assert factor.size < len(M) or not np.any(~D.any(axis=1))
    for rhs in (rng.normal(size=len(M)), rng.normal(size=(len(M), 6))):
        assert np.allclose(factor.solve(rhs), np.linalg.solve(M, rhs), rtol=1e-9, atol=1e-9)
    assert factor.ok and 0.0 < factor.rcond <= 1.0


def test_singular_kkt_least_squares_and_null_space():
    rng = np.random.default_rng(7)
    n = 6
    A = rng.normal(size=(ROWS, n))
    A[1] = A[0]  # two equal equality rows: their multipliers are not unique
    D = projection_derivative(CONES, _random_v(rng))[0]
    factor = KKTFactor(np.zeros((n, n)), A, D)
    M = kkt_matrix(np.zeros((n, n)), A, D)
    rhs = M @ rng.normal(size=(len(M), 3))  # consistent
    y, null, inconsistency = factor.lstsq(rhs, 1e-9)
    assert np.allclose(M @ y, rhs, atol=1e-9)
    assert inconsistency < 1e-10
    sig = np.linalg.svd(M, compute_uv=False)
    assert len(null) == int(np.sum(sig <= 1e-9 * sig[0]))
    assert len(null) >= 1
    assert np.allclose(M @ null.T, 0.0, atol=1e-9)
    assert np.allclose(null @ null.T, np.eye(len(null)), atol=1e-12)
    assert factor.rcond < conic_ift.RCOND_LU


def _flask_program(objective, formulation="socp"):
    kind, options = ("elliptical", {}) if formulation == "socp" else ("linear", {"J": 8, "K": 2})
    flask = gb.scenarios.whirling_flask(kind)
    problem = gb.compile(flask.grasp, formulation, objective=objective, **options)
    return problem, flask.trajectory(5)[1]


@pytest.mark.parametrize(("formulation", "objective"), [
    ("socp", "sum_normal"), ("socp", "max_normal"), ("socp", "norm2"),
    ("polar_lp", "sum_normal"), ("primal_lp", "max_normal"), ("qp", "norm2")])
def test_lu_and_svd_paths_give_the_same_sensitivity(formulation, objective, monkeypatch):
    # where the optimal forces are not unique (smooth False) any solution of the linearized
    # conditions is a subgradient and the two may pick different ones: compared where smooth
    problem, wrenches = _flask_program(objective, formulation)
    compared = 0
    for w in wrenches:
        lu = compute_sensitivity(problem, w)
        with monkeypatch.context() as patch:
            patch.setattr(conic_ift, "RCOND_LU", np.inf)  # every system through the SVD
            svd = compute_sensitivity(problem, w)
        assert lu.found and svd.found and lu.smooth == svd.smooth and lu.notes == svd.notes
        if not lu.smooth:
            continue
        compared += 1
        for name in lu.d_forces:
            scale = max(np.abs(svd.d_forces[name]).max(), 1e-12)
            assert np.abs(lu.d_forces[name] - svd.d_forces[name]).max() <= 1e-9 * scale
            vscale = max(np.abs(svd.d_value[name]).max(), 1e-12)
            assert np.abs(lu.d_value[name] - svd.d_value[name]).max() <= 1e-12 * vscale
    assert compared >= 2


def test_polished_point_carries_the_factors_of_its_own_v():
    problem, wrenches = _flask_program("sum_normal")
    from gripbench.analysis.sensitivity_model import SensitivityModel

    model = SensitivityModel(problem.grasp, "exact", "sum_normal", 10, 1)
    prog: ConeProgram = model.program
    for w in wrenches:
        model.set_wrench(w / np.abs(w).max())
        sol = solve_cone_program(prog)
        residual, point = polish(prog, sol)
        assert residual <= 1e-13
        v = sol.z - sol.s
        assert np.allclose(point.D, projection_derivative(prog.cones, v)[0], atol=1e-12)
        M = kkt_matrix(prog.P, prog.A, point.D)
        rhs = np.arange(len(M), dtype=float)
        assert np.allclose(M @ point.factor.solve(rhs), rhs, atol=1e-8)


@pytest.mark.parametrize(("formulation", "objective"), [
    ("socp", "sum_normal"), ("socp", "max_normal"), ("socp", "norm2"), ("qp", "norm2")])
def test_backend_multipliers_give_the_re_solves_gradients(formulation, objective):
    problem, _ = _flask_program(objective, formulation)
    flask = gb.scenarios.whirling_flask("elliptical" if formulation == "socp" else "linear")
    starts = []
    for w in flask.trajectory(12)[1]:
        reused = compute_sensitivity(problem, w, reuse=True)
        resolved = compute_sensitivity(problem, w)
        starts.append(reused.start)
        assert resolved.start == "resolve"
        assert reused.found and resolved.found
        assert reused.smooth == resolved.smooth and reused.notes == resolved.notes
        assert np.allclose(reused.forces, resolved.forces, rtol=0,
                           atol=1e-9 * np.abs(resolved.forces).max())
        if not reused.smooth:
            continue
        overall = max(np.abs(j).max() for j in resolved.d_forces.values())
        for name in reused.d_forces:
            err = np.abs(reused.d_forces[name] - resolved.d_forces[name]).max()
            # derivatives that are zero agree to round-off: 1e-14 of the largest derivative
            # and of the value (the floors 1e-15 and 1e-16 were at float64's resolution: the
            # exact active-set forces of qp/daqp missed them by 2e-14 and 6e-15)
            assert err <= 1e-9 * max(np.abs(resolved.d_forces[name]).max(), 1e-5 * overall), name
            vscale = max(np.abs(resolved.d_value[name]).max(), 1e-4 * abs(resolved.value))
            assert np.abs(reused.d_value[name] - resolved.d_value[name]).max() <= 1e-10 * vscale
    assert starts.count("backend") >= len(starts) // 2  # the fast path is the usual one


def test_lp_edges_always_re_solve():
    problem, wrenches = _flask_program("sum_normal", "polar_lp")
    assert all(compute_sensitivity(problem, w, reuse=True).start == "resolve" for w in wrenches)


def test_the_answers_own_forces_stand_in_where_the_re_solve_stops_short():
    # the flask with linear soft fingers: Clarabel's tight re-solve ends "AlmostSolved" on
    # some wrenches of the trajectory; the sensitivity then starts from the answer's forces
    flask = gb.scenarios.whirling_flask("linear")
    problem = gb.compile(flask.grasp, "socp")
    fallbacks = 0
    for w in flask.trajectory(30)[1]:
        sol = problem.solve(w)
        sens = compute_sensitivity(problem, w, solution=sol)
        assert sens.found, sens.notes
        if sens.start != "backend":
            continue
        fallbacks += 1
        # (the backend's answers on these wrenches are loose: about 1e-5 of the forces)
        assert np.allclose(sens.forces, sol.forces, rtol=0, atol=1e-4 * np.abs(sol.forces).max())
        # the optimum and the forces are homogeneous of degree one in the wrench
        assert w @ sens.d_value["wrench"] == pytest.approx(sens.value, rel=1e-7)
        assert np.allclose(sens.d_forces["wrench"] @ w, sens.forces, rtol=0,
                           atol=1e-7 * np.abs(sens.forces).max())
    assert fallbacks >= 1
