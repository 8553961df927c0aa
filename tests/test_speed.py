"""The speed study (gripbench.studies.speed) and its machinery (gripbench.harness.path_timing).

Speeds are reported, never asserted.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import gripbench as gb
from gripbench.harness import path_timing
from gripbench.report.sections import routes as routes_report
from gripbench.report.sections import speed as speed_report
from gripbench.studies import speed, speed_scaling


@pytest.fixture(scope="module")
def tiny_flask():
    return speed.flask_speed_ratio(n_points=12, repeats=1)


@pytest.fixture(scope="module")
def tiny_scaling():
    return speed_scaling.scaling_study(ms=(3, 4), Js=(4,), Ks=(1, 2), n_points=8)


def _tables(flask, res):
    return {"speed_flask": flask, "speed_fingers": res.fingers,
            "speed_resolution": res.resolution, "speed_fits": res.fits}


@pytest.mark.slow
def test_flask_table_has_every_path_in_both_modes_and_agreeing_optima(tiny_flask):
    pairs = set(zip(tiny_flask.path, tiny_flask["mode"]))
    assert {(path_timing.FAST, "batch"), (path_timing.FAST, "single"),
            ("polar_lp/highs", "single"), (path_timing.PRIMAL, "single"),
            (path_timing.CLARABEL, "single"), (path_timing.CLARABEL, "batch"),
            (path_timing.CLARABEL_CALL, "single")} <= pairs
    assert tiny_flask.all_found.all()
    linear = tiny_flask[~tiny_flask["exact"]]
    assert (linear.max_rel_diff <= 1e-9).all()
    assert (tiny_flask.n_samples == 12).all()  # one round of 12 wrenches per path
    assert set(tiny_flask.route[tiny_flask.path == path_timing.FAST]) == {"facets"}
    assert (tiny_flask.n_primitives == 36).all()
    fast = tiny_flask[tiny_flask.path == path_timing.FAST]
    assert fast.vectorized.all()  # the fast backend has a batch path of its own


@pytest.mark.slow
def test_flask_table_splits_the_wall_time_into_solver_and_overhead(tiny_flask):
    paths = tiny_flask[~tiny_flask.path.str.endswith("(solver call)")]
    assert {"wall_us", "solver_us", "overhead_us", "verification_us"} <= set(paths.columns)
    assert paths["solver_us"].notna().all()  # every built-in path reports its solver time
    assert ((paths["solver_us"] > 0) & (paths["solver_us"] <= paths["wall_us"])).all()
    np.testing.assert_allclose(paths["solver_us"] + paths["overhead_us"], paths["wall_us"],
                               rtol=1e-12)
    assert (paths["verification_us"] < paths["overhead_us"]).all()
    call = tiny_flask[tiny_flask.path == path_timing.CLARABEL_CALL]
    assert call["solver_us"].isna().all()  # a solver time itself, not a path


def test_like_ratios_compare_single_with_single_and_batch_with_batch(tiny_flask):
    ratios = speed_report.like_ratios(tiny_flask)
    assert set(ratios["mode"]) == {"single", "batch"}
    for r in ratios.itertuples():
        same = tiny_flask[tiny_flask["mode"] == r.mode]
        exact = same[same["exact"] & ~same.path.str.contains("call")]
        fast = same[same.path == path_timing.FAST].median_us.iloc[0]
        assert r.exact_us == exact.median_us.min()
        assert r.ratio == pytest.approx(exact.median_us.min() / fast)
    text = speed_report.format_flask(tiny_flask)
    assert "ratio linear single" in text and "ratio linear batch" in text


@pytest.mark.slow
def test_exact_batch_ratios_divide_clarabel_by_the_structured_batch_path(tiny_flask,
                                                                        tiny_scaling):
    for table in (tiny_flask, tiny_scaling.fingers):
        ratios = speed_report.exact_batch_ratios(table)
        assert len(ratios)
        batch = table[table["mode"] == "batch"]
        for r in ratios.to_dict("records"):
            rows = batch
            for key in ("model", "m"):
                if key in r:
                    rows = rows[rows[key] == r[key]]
            mine = rows[rows.path == "socp/batch"].median_us.iloc[0]
            kept = rows[rows.path == "socp/clarabel"].median_us.iloc[0]
            assert (r["batch_us"], r["clarabel_us"]) == (mine, kept)
            assert r["ratio"] == pytest.approx(kept / mine)


def test_rows_carry_the_formulation_backend_and_exactness_their_class_states(tiny_flask):
    """Exact is asked of the backend class (``programs.is_exact``), not read off the label."""
    from gripbench.programs import is_exact

    paths = tiny_flask[tiny_flask.path != path_timing.CLARABEL_CALL]
    for row in paths.itertuples():
        assert row.path == f"{row.formulation}/{row.backend}"
        assert row.exact == is_exact(row.formulation, row.backend)
    assert set(paths.loc[paths["exact"], "formulation"]) == {"socp"}
    assert not paths.loc[~paths["exact"], "formulation"].isin(["socp"]).any()


@pytest.mark.slow
def test_measure_paths_rotates_rounds_and_records_builds():
    flask = gb.scenarios.whirling_flask("linear")
    _, wrenches = flask.trajectory(5)
    paths = [(m, mode) for m, mode in speed.flask_paths() if m.formulation != "socp"]
    samples = path_timing.measure_paths(flask.grasp, wrenches, repeats=2, paths=paths,
                                        warmup=False)
    assert len(samples) == 2 * 5 * len(paths)
    assert set(samples["round"]) == {0, 1}
    assert (samples.time_s > 0).all() and (samples.build_s > 0).all()
    many = samples[(samples.path == path_timing.FAST) & (samples["mode"] == "batch")]
    # solve_many's per-wrench time is the amortized batch time: one value per round
    assert many.groupby("round").time_s.nunique().eq(1).all()


def test_fit_exponent_recovers_a_power_law():
    sizes = np.array([3, 5, 10, 20, 50])
    slope, r2 = speed_scaling.fit_exponent(sizes, 7.0 * sizes**1.5)
    assert slope == pytest.approx(1.5) and r2 == pytest.approx(1.0)
    noisy = 2.0 * sizes * np.exp(np.random.default_rng(0).normal(scale=0.05, size=5))
    assert speed_scaling.fit_exponent(sizes, noisy)[0] == pytest.approx(1.0, abs=0.15)
    assert np.isnan(speed_scaling.fit_exponent([4, 4], [1.0, 2.0])[0])


def test_smooth_wrenches_are_a_closed_smooth_curve():
    w = speed_scaling.smooth_wrenches(200, np.random.default_rng(1), radius=2.0)
    assert w.shape == (200, 6)
    steps = np.linalg.norm(np.diff(np.vstack([w, w[:1]]), axis=0), axis=1)
    assert steps.max() < 0.2 * np.linalg.norm(w, axis=1).max()  # closes on itself smoothly


@pytest.mark.slow
def test_scaling_study_tables_and_fits(tiny_scaling):
    res = tiny_scaling
    assert set(res.fingers.m) == {3, 4}
    assert res.fingers.all_found.all() and res.resolution.all_found.all()
    linear = res.fingers[~res.fingers["exact"]]
    assert (linear.max_rel_diff <= 1e-9).all()
    every = {(m.label, mode) for m, mode in speed_scaling.scaling_paths()}
    for _, part in res.fingers.groupby("m"):  # every path at every m
        assert every <= set(zip(part.path, part["mode"]))
    # J x K: the linearized paths at each resolution, the exact ones once (J = K = 0)
    lin = {(m.label, mode) for m, mode in speed_scaling.linearized_paths()}
    exact_rows = res.resolution[res.resolution.J == 0]
    assert set(zip(exact_rows.path, exact_rows["mode"])) >= {
        (m.label, mode) for m, mode in speed_scaling.exact_paths()}
    assert exact_rows.groupby(["path", "mode"]).size().eq(1).all()
    for _, part in res.resolution[res.resolution.J > 0].groupby(["J", "K"]):
        assert set(zip(part.path, part["mode"])) == lin
    assert set(zip(res.resolution.J, res.resolution.K)) == {(0, 0), (4, 1), (4, 2)}
    # ratios at every resolution divide by the exact paths' medians of the same mode
    best = exact_rows[~exact_rows.path.str.contains("call")].groupby("mode").median_us.min()
    rows = res.resolution[res.resolution.J > 0]
    np.testing.assert_allclose(rows.exact_over_path, rows["mode"].map(best) / rows.median_us)
    assert set(res.fits.study) == {"fingers (J=10, K=1)", "resolution (flask)"}
    assert {"single", "batch"} <= set(res.fits["mode"])
    against_n = res.fits[res.fits.study.str.startswith("resolution")]
    assert not against_n.path.str.startswith("socp").any()  # timed once: no fit against N


@pytest.mark.slow
def test_single_paths_can_solve_a_subset_of_the_wrenches():
    flask = gb.scenarios.whirling_flask("linear")
    _, wrenches = flask.trajectory(9)
    paths = [(m, mode) for m, mode in speed.flask_paths()
             if m.formulation != "socp" or m.backend == "clarabel"]
    samples = path_timing.measure_paths(flask.grasp, wrenches, repeats=1, paths=paths,
                                        warmup=False, single_every=3)
    single = samples[samples["mode"] == "single"]
    batch = samples[samples["mode"] == "batch"]
    assert set(single.wrench) == {0, 3, 6} and set(batch.wrench) == set(range(9))
    table = path_timing.summarize(samples)
    assert (table.loc[table["mode"] == "single", "n_samples"] == 3).all()
    linear = table[~table["exact"]]
    assert (linear.max_rel_diff <= 1e-9).all()  # compared wrench by wrench, same indices


def test_route_summary_counts_the_cases_where_auto_loses():
    table = pd.DataFrame({
        "scenario": ["flask", "flask", "random"], "m": [3, 3, 8], "J": [4, 32, 10],
        "K": [1, 8, 1], "n_primitives": [18, 768, 96], "auto_route": ["facets",
                                                                      "active_set", "facets"],
        "facets_us": [10.0, np.nan, 30.0], "active_set_us": [20.0, 50.0, 20.0],
        "auto_over_exact": [0.1, 1.5, 0.2], "note": ["", "facet table not built", ""]})
    s = routes_report.route_summary(table)
    assert (s["cases"], s["auto_facets"], s["both_timed"], s["facets_faster"]) == (3, 2, 2, 1)
    assert s["auto_loses"] == 1 and "J = 32, K = 8" in s["losing"][0]
    assert (s["auto_over_exact_min"], s["auto_over_exact_max"]) == (0.1, 1.5)


@pytest.mark.slow
def test_markdown_and_plots_from_tables(tiny_flask, tiny_scaling, tmp_path):
    tables = _tables(tiny_flask, tiny_scaling)
    text = speed_report.speed_markdown(tables)
    assert text.count("**") >= 10  # every table under a one-line bold title
    assert "Growth exponents" in text and "Like against like" in text
    assert "against the number of fingers m: fastest exact" in text
    files = speed_report.speed_plots(tmp_path, tables)
    assert len(files) == 2 and all(f.exists() and f.stat().st_size > 1000 for f in files)


@pytest.mark.slow
def test_the_speed_command_prints_the_medians_and_the_ratios(capsys):
    from gripbench.cli import main

    assert main(["speed", "--n-points", "6", "--repeats", "1", "--model", "linear"]) == 0
    out = capsys.readouterr().out
    assert "Per-wrench medians" in out and "polar_lp/fast" in out
    assert "ratio linear single" in out


@pytest.mark.slow
def test_the_fast_batch_route_is_settled_before_the_timed_rounds():
    """The ``auto`` probe (both routes run) happens once, untimed, not in every fresh round."""
    from gripbench.programs.fast_polar.backend import PROBE_MIN_BATCH

    flask = gb.scenarios.whirling_flask("linear")
    _, wrenches = flask.trajectory(n_points=2 * PROBE_MIN_BATCH)
    paths = path_timing.settle_routes(speed.flask_paths()[:2], flask.grasp, wrenches, 10, 1)
    (batch, _), (single, _) = paths
    method = dict(batch.options)["method"]
    assert method in ("facets", "active_set") and single.options == ()
    timed = gb.compile(flask.grasp, "polar_lp", backend="fast", J=10, K=1, method=method)
    timed.solve_many(wrenches)
    assert timed.route == method and timed.route_probe == {}  # no probe in a timed round
    auto = gb.compile(flask.grasp, "polar_lp", backend="fast", J=10, K=1)
    auto.solve_many(wrenches)
    assert set(auto.route_probe) == {"facets", "active_set"}  # what the rounds used to time
    samples = path_timing.measure_paths(flask.grasp, wrenches, repeats=1,
                                        paths=speed.flask_paths()[:2])
    assert set(samples.loc[samples["mode"] == "batch", "route"]) <= {"facets", "active_set"}
