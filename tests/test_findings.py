"""The Findings: the paper's claims apart from gripbench's observations.

Each is rendered from small synthetic stored tables; a claim's verdict follows the numbers.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from gripbench.report.findings import (
    CLAIM,
    CONTRADICTED,
    CSV_COLUMNS,
    MAX_WORDS,
    NOT_TESTED,
    OBSERVATION,
    PARTLY,
    SUPPORTED,
    Finding,
    findings,
    findings_markdown,
    findings_table,
    word_count,
)


def _degenerate(min_coefficient: float) -> dict:
    face = pd.DataFrame([
        {"recovery": "pinv", "used": "pinv", "face_size": 8, "face_rank": 6,
         "status": "verification_failed" if min_coefficient < 0 else "optimal",
         "min_coefficient": min_coefficient, "min_normal_force": -0.1,
         "total_normal_force": 2.0, "primal_optimum": 2.0},
        {"recovery": "auto", "used": "duals", "face_size": 8, "face_rank": 6,
         "status": "optimal", "min_coefficient": 0.0, "min_normal_force": 0.0,
         "total_normal_force": 2.0, "primal_optimum": 2.0}])
    return {"degenerate": {"degenerate_face": face}}


def _fits(m_exp: dict[tuple[str, str], float], n_exp: dict[tuple[str, str], float]):
    rows = [{"path": p, "mode": mode, "study": "fingers (J=10, K=1)", "variable": "m",
             "exponent": e, "r2": 0.99, "points": 5, "range": "3-50"}
            for (p, mode), e in m_exp.items()]
    rows += [{"path": p, "mode": mode, "study": "resolution (flask)", "variable":
              "n_primitives", "exponent": e, "r2": 0.9, "points": 4, "range": "18-186"}
             for (p, mode), e in n_exp.items()]
    return pd.DataFrame(rows)


def _speed_rows(us: dict[tuple[str, str], float], **keys) -> list[dict]:
    return [{**keys, "path": p, "mode": mode, "median_us": v, "vectorized": mode == "batch",
             "J": 10, "K": 1, "all_found": True, "max_rel_diff": 1e-14, "n_samples": 30}
            for (p, mode), v in us.items()]


FLASK_US = {("polar_lp/fast", "single"): 5.0, ("polar_lp/fast", "batch"): 4.0,
            ("polar_lp/highs", "single"): 200.0, ("socp/clarabel", "single"): 150.0,
            ("socp/clarabel", "batch"): 160.0, ("socp/batch", "batch"): 40.0}
FITS_M = {("polar_lp/fast", "single"): 0.9, ("polar_lp/fast", "batch"): 1.0,
          ("polar_lp/highs", "single"): 1.1, ("socp/clarabel", "single"): 1.0}
FITS_N = {("polar_lp/highs", "single"): 0.5, ("polar_lp/fast", "single"): 0.3,
          ("polar_lp/fast", "batch"): 0.4}


def _speed(fingers_batch_m5: float = 40.0, fits_m=FITS_M, fits_n=FITS_N) -> dict:
    flask = pd.DataFrame(_speed_rows(FLASK_US, model="linear"))
    fingers = []
    for m in (3, 5, 10):
        us = {("polar_lp/fast", "single"): 5.0 * m, ("socp/clarabel", "single"): 100.0 * m,
              ("polar_lp/fast", "batch"): 4.0 * m,
              ("socp/batch", "batch"): fingers_batch_m5 if m == 5 else 20.0 * m}
        fingers += _speed_rows(us, m=m, n_primitives=12 * m)
    return {"speed": {"speed_flask": flask, "speed_fingers": pd.DataFrame(fingers),
                      "speed_fits": _fits(fits_m, fits_n)}}


def _one(found: list[Finding], quote_part: str) -> Finding:
    (f,) = [f for f in found if quote_part in f.quote]
    return f


@pytest.mark.parametrize("min_coefficient, verdict", [(-0.21, CONTRADICTED), (0.0, SUPPORTED)])
def test_step_4_verdict_follows_the_smallest_pinv_coefficient(min_coefficient, verdict):
    f = _one(findings(_degenerate(min_coefficient)), "are all non-negative")
    assert f.kind == CLAIM and f.verdict == verdict and f.where == "Sec. 3.2, eq. (20)"
    assert f"{min_coefficient:.3g}" in f.measured and f.source == ("degenerate_face",)


@pytest.mark.parametrize("worst, verdict", [(1.1, SUPPORTED), (1.3, PARTLY),
                                            (2.0, CONTRADICTED)])
def test_linear_in_m_verdict_follows_the_largest_lp_exponent(worst, verdict):
    fits = {**FITS_M, ("polar_lp/highs", "single"): worst}
    f = _one(findings(_speed(fits_m=fits)), "O(ml)")
    assert f.verdict == verdict
    assert f"polar_lp/highs single m^{worst:.2g}" in f.measured
    assert "socp/clarabel single m^1" in f.measured  # the exact SOCP's growth beside it


@pytest.mark.parametrize("exponents, verdict", [((0.5, 0.3, 0.4), SUPPORTED),
                                                ((0.5, -0.2, 0.4), PARTLY),
                                                ((0.0, -0.2, 0.05), CONTRADICTED)])
def test_cost_of_refinement_verdict_counts_growing_paths(exponents, verdict):
    fits = dict(zip(FITS_N, exponents))
    f = _one(findings(_speed(fits_n=fits)), "increase computation cost")
    assert f.verdict == verdict


def test_a_growth_fitted_to_two_sizes_tests_nothing():
    found = findings(_speed())
    f = _one(found, "O(ml)")
    assert f.verdict == SUPPORTED
    speed = _speed()
    speed["speed"]["speed_fits"]["points"] = 2  # a quick run: m = 3 and 10 only
    for part in ("O(ml)", "increase computation cost"):
        f = _one(findings(speed), part)
        assert f.verdict == NOT_TESTED and "Only 2 sizes" in f.measured
        assert word_count(f.measured) <= MAX_WORDS


def test_claims_this_run_cannot_test_are_said_so_with_the_paper_numbers():
    found = findings(_speed())
    han = _one(found, "Han et al.")
    pentium = _one(found, "Pentium-IV")
    assert han.verdict == pentium.verdict == NOT_TESTED
    assert "LMI" in han.measured and "polynomial" in han.measured
    assert "26.6 ms" in pentium.measured
    assert pentium.values["fast_single_us"] == 5.0
    assert "5,320 times less" in pentium.measured  # 26.6 ms / 5 us


def test_speed_is_counted_case_by_case_and_names_where_it_was_slower():
    # m = 5 batch: socp/batch 19.48 us against polar_lp/fast 20 us: 2.7 % slower
    (f,) = [f for f in findings(_speed(fingers_batch_m5=19.48))
            if f.kind == OBSERVATION and f.source == ("speed_flask", "speed_fingers")]
    assert "Faster in 7 of 8 cases, slower at m = 5 batch, by 2.7 %" in f.measured
    assert "never" not in f.measured and "every" not in f.measured
    assert f.values["speed_faster"] == 7 and f.values["speed_cases"] == 8
    (f,) = [f for f in findings(_speed()) if f.source == ("speed_flask", "speed_fingers")]
    assert "Faster in 8 of 8 cases, slower in none" in f.measured


def test_where_the_speed_comes_from_compares_general_solvers_then_backends():
    (f,) = [f for f in findings(_speed()) if f.claim.startswith("Where the speed")]
    # socp/clarabel 150 us over polar_lp/highs 200 us: the LP is not faster on general
    # solvers; polar_lp/fast is 40x polar_lp/highs; socp/batch 4x socp/clarabel (batch)
    assert "the LP is not faster than the SOCP" in f.measured
    assert f.values["general_lp_over_socp"] == pytest.approx(0.75)
    assert f.values["fast_over_general_lp"] == pytest.approx(40.0)
    assert f.values["socp_batch_over_clarabel"] == pytest.approx(4.0)


def _sweep_rows(rel_errors: dict[tuple[int, int], list[float]]) -> pd.DataFrame:
    rows = []
    for (J, K), errs in rel_errors.items():
        for w, e in enumerate(errs):
            rows.append({"scenario": "flask", "case": "flask", "model": "elliptical",
                         "wrench": w, "J": J, "K": K, "method": "polar_lp/highs",
                         "formulation": "polar_lp", "found": True, "optimum": 1.0 + e,
                         "exact_optimum": 1.0, "rel_error": e, "fc_linearized": 1.0,
                         "fc_exact": 1.0, "m": 3})
    return pd.DataFrame(rows)


@pytest.mark.parametrize("errors, inscribed, quality", [
    ({(4, 1): [0.1, 0.2], (8, 1): [0.05, 0.1], (8, 2): [0.01, 0.02]}, SUPPORTED, SUPPORTED),
    ({(4, 1): [0.1, 0.2], (6, 1): [0.11, 0.1], (8, 1): [0.05, 0.1]}, SUPPORTED, PARTLY),
    ({(4, 1): [0.1, 0.2], (8, 1): [0.15, 0.1]}, SUPPORTED, CONTRADICTED),  # 4 -> 8 rose
    ({(4, 1): [0.1, -0.01], (8, 1): [0.05, -0.02]}, CONTRADICTED, SUPPORTED),
])
def test_inscribing_and_refinement_verdicts_follow_the_sweep_rows(errors, inscribed, quality):
    found = findings({"sweeps": {"results": _sweep_rows(errors)}})
    assert _one(found, "fall on the boundaries").verdict == inscribed
    assert _one(found, "improve the linearization quality").verdict == quality


def test_every_finding_is_short_and_the_csv_has_kind_quote_where_verdict_source():
    tables = {**_speed(fingers_batch_m5=19.48), **_degenerate(-0.2),
              "sweeps": {"results": _sweep_rows({(4, 1): [0.1, 0.2], (8, 1): [0.05, 0.1]})}}
    found = findings(tables)
    assert {f.kind for f in found} == {CLAIM, OBSERVATION}
    for f in found:
        assert word_count(f.measured) <= MAX_WORDS, (f.claim, word_count(f.measured))
        if f.kind == CLAIM:
            assert f.quote and f.where and f.source
    csv = findings_table(found)
    assert list(csv.columns) == CSV_COLUMNS
    claims = csv[csv["kind"] == CLAIM]
    assert set(claims["verdict"]) <= {SUPPORTED, PARTLY, CONTRADICTED, NOT_TESTED}
    assert (csv.loc[csv["kind"] == OBSERVATION, "verdict"].fillna("") == "").all()
    step4 = csv[csv["quote"].str.contains("non-negative", na=False)]
    assert step4["verdict"].iloc[0] == CONTRADICTED
    assert step4.loc[step4["name"] == "pinv_min_coefficient", "value"].iloc[0] == -0.2
    text = findings_markdown(found)
    assert "Paper:" not in text and "(Not in the paper" not in text
    assert text.index("The paper's claims") < text.index("gripbench's observations")
    assert '"The components of I_1 from (20) are all non-negative"' in text
    assert "**contradicted**" in text and "[degenerate_face.csv](degenerate_face.csv)" in text


def test_a_finding_refuses_a_verdict_outside_the_vocabulary():
    with pytest.raises(ValueError, match="verdict"):
        Finding("x", "y", "", kind=CLAIM, quote="q", where="w", verdict="probably")
    with pytest.raises(ValueError, match="observation"):
        Finding("x", "y", "", kind=OBSERVATION, verdict=SUPPORTED)


def test_word_count_counts_words():
    assert word_count("Faster in 19 of 20 cases;  slower at m = 5") == 11
    assert np.isclose(MAX_WORDS, 60)


def test_a_source_named_with_its_suffix_links_the_table_once():
    """A study that names its table ``x.csv`` got a link to ``x.csv.csv`` (a missing file)."""
    f = Finding("A claim.", "A measurement.", "Real objects", kind=OBSERVATION,
                source=("real_objects_rows.csv", "speed_fits"))
    assert f.source == ("real_objects_rows", "speed_fits")
    text = findings_markdown([f])
    assert "[real_objects_rows.csv](real_objects_rows.csv)" in text
    assert ".csv.csv" not in text and "[speed_fits.csv](speed_fits.csv)" in text
