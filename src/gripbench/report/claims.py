"""The paper's claims, each quoted, measured from the stored tables and given a verdict.

Every function takes the stored tables of all studies (``{study: {table: DataFrame}}``)
and returns the claims those tables can speak to (none when the study did not run). The
quote is the paper's own words (Zheng & Qian, with its section or equation); the verdict
is computed from the numbers by the rule stated in each function's docstring, never typed.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from gripbench.report.headings import DEGENERATE, FLASK_ERR, SPEED
from gripbench.report.sections.speed import BATCH, FAST, SINGLE
from gripbench.report.sections.sweep import ERROR_METHOD
from gripbench.report.verdict import CLAIM, CONTRADICTED, NOT_TESTED, PARTLY, SUPPORTED, Finding, g

__all__ = ["GENERAL_LP", "MIN_FIT_POINTS", "PAPER_MS", "nesting_check", "paper_claims"]

Tables = dict[str, dict[str, pd.DataFrame]]
GENERAL_LP = "polar_lp/highs"
"""The paper's algorithm on a general LP solver (HiGHS), as the paper ran it on Matlab's."""
PAPER_MS = 26.6
"""The paper's only timing: CPU milliseconds per point of the flask on a Pentium IV (Sec. 4)."""
BELOW_EXACT = -1e-6
"""A linearized optimum this far (relative) below the exact one would contradict inscribing."""
SAME_VALUE = 1e-6
"""Largest relative difference of two optima that are the same value (round-off)."""
MIN_FIT_POINTS = 3
"""A growth exponent fitted to fewer points (a quick run's two sizes) tests nothing."""
LINEAR_EXP, PARTLY_EXP, GROWS_EXP = 1.2, 1.5, 0.1
"""Growth exponents: at most ``LINEAR_EXP`` is linear (or better), up to ``PARTLY_EXP``
partly; a cost grows with N when its exponent exceeds ``GROWS_EXP``."""


def _claim(short: str, quote: str, where: str, measured: str, verdict: str, section: str,
           values: dict[str, Any], *source: str) -> Finding:
    return Finding(short, measured, section, values, kind=CLAIM, quote=quote, where=where,
                   verdict=verdict, source=source)


def _linearized(res: pd.DataFrame) -> pd.DataFrame:
    return res[(res["J"] > 0) & res["found"].astype(bool) & res["rel_error"].notna()]


def _inscribed(t: Tables) -> list[Finding]:
    """Judge inscribing: supported when no linearized optimum is below the exact one."""
    if "sweeps" not in t:
        return []
    rows = _linearized(t["sweeps"]["results"])
    if rows.empty:
        return []
    below = int((rows["rel_error"] < BELOW_EXACT).sum())
    low = float(rows["rel_error"].min())
    values = {"solves": len(rows), "below_exact": below, "lowest_rel_error": low}
    verdict = SUPPORTED if below == 0 else CONTRADICTED
    text = (f"Consequence tested: the LP optimum is never below the exact one. Below it in "
            f"{below} of {len(rows)} linearized solves (flask and random grasps, every J, K); "
            f"lowest relative error {g(low)}.")
    return [_claim("The polyhedral sections are inscribed.",
                   "the vertices of S\u0304_li and S\u0304_ei fall on the boundaries of "
                   "S_li and S_ei", "Sec. 2, eq. (9)", text, verdict, FLASK_ERR, values,
                   "results")]


def nesting_check(results: pd.DataFrame, method: str = ERROR_METHOD) -> dict[str, Any]:
    """Wrench-by-wrench: whether refinements of (J, K) ever raise the LP optimum.

    Over every pair of resolutions ``(J, K) -> (J', K')`` with ``J' >= J``, ``K' >= K``
    of the flask and random rows of ``method``: ``nested_rises`` counts wrenches whose
    optimum rose (beyond 1e-9 relative) under a nested refinement (``J | J'``, ``K | K'``),
    ``non_nested_rises`` under the others, ``worst`` describes the largest rise.
    """
    rows = results[(results["method"] == method) & results["found"].astype(bool)
                   & results["scenario"].isin(["flask", "random"])]
    key = ["scenario", "case", "model", "wrench"]
    wide = rows.pivot_table(index=key, columns=["J", "K"], values="optimum")
    cols = list(wide.columns)
    values = wide.to_numpy(dtype=float)
    out: dict[str, Any] = {"nested_pairs": 0, "nested_rises": 0, "non_nested_pairs": 0,
                           "non_nested_rises": 0, "worst_rise": 0.0, "worst": ""}
    for i, a in enumerate(cols):
        finer = [j for j, b in enumerate(cols) if j != i and b[0] >= a[0] and b[1] >= a[1]]
        if not finer:
            continue
        base = values[:, i:i + 1]
        with np.errstate(invalid="ignore", divide="ignore"):
            rise = (values[:, finer] - base) / np.abs(base)  # (wrenches, finer columns)
        known = ~np.isnan(rise)
        rose = np.where(known, rise, -np.inf) > 1e-9
        for c, j in enumerate(finer):
            b = cols[j]
            kind = "nested" if b[0] % a[0] == 0 and b[1] % a[1] == 0 else "non_nested"
            out[f"{kind}_pairs"] += int(known[:, c].sum())
            out[f"{kind}_rises"] += int(rose[:, c].sum())
            if kind == "non_nested" and rose[:, c].any():
                r = int(np.nanargmax(np.where(known[:, c], rise[:, c], -np.inf)))
                if rise[r, c] > out["worst_rise"]:
                    where = wide.index[r]
                    out["worst_rise"] = float(rise[r, c])
                    out["worst"] = (f"{where[1]} ({where[2]}), wrench {where[3]}: "
                                    f"J, K = {a[0]}, {a[1]} -> {b[0]}, {b[1]}")
    return out


def _quality(t: Tables) -> list[Finding]:
    """Judge "greater J and K improve the linearization quality".

    Supported when the finest median error is below the
    coarsest and no refinement raised an optimum; partly when only non-nested ones did;
    contradicted when a nested one did or the error did not fall.
    """
    if "sweeps" not in t:
        return []
    res = t["sweeps"]["results"]
    flask = res[(res["scenario"] == "flask") & (res["method"] == ERROR_METHOD)
                & (res["model"] == "elliptical") & res["rel_error"].notna()]
    if flask.empty:
        return []
    med = flask.groupby(["J", "K"])["rel_error"].median()
    (j0, k0), (j1, k1) = min(med.index), max(med.index)
    nest = nesting_check(res)
    values = {"coarse_median": float(med[(j0, k0)]), "fine_median": float(med[(j1, k1)]),
              **{k: v for k, v in nest.items() if k != "worst"}}
    fell = values["fine_median"] < values["coarse_median"]
    if not fell or nest["nested_rises"]:
        verdict = CONTRADICTED
    else:
        verdict = PARTLY if nest["non_nested_rises"] else SUPPORTED
    text = (f"Flask, elliptical, median relative error {g(values['coarse_median'])} at "
            f"J, K = {j0}, {k0}; {g(values['fine_median'])} at {j1}, {k1}. Nested "
            f"refinements (J to 2J, K to 2K) raised the optimum in {nest['nested_rises']} of "
            f"{nest['nested_pairs']} comparisons, other refinements in "
            f"{nest['non_nested_rises']} of {nest['non_nested_pairs']}")
    text += f" (worst {g(nest['worst_rise'])})." if nest["non_nested_rises"] else "."
    return [_claim("Finer linearizations are more accurate.",
                   "Greater J and K improve the linearization quality",
                   "Sec. 2, after eq. (9)", text, verdict, FLASK_ERR, values, "results")]


def _fits(t: Tables, study: str) -> pd.DataFrame:
    fits = t["speed"]["speed_fits"]
    return fits[fits["study"].str.startswith(study)]


def _exponent(fits: pd.DataFrame, path: str, mode: str) -> float | None:
    row = fits[(fits["path"] == path) & (fits["mode"] == mode)]
    return None if row.empty else float(row["exponent"].iloc[0])


def _too_few(fits: pd.DataFrame) -> str | None:
    """Say so when the fits rest on fewer than :data:`MIN_FIT_POINTS` sizes, else None."""
    points = int(fits["points"].min()) if "points" in fits and len(fits) else 0
    if points >= MIN_FIT_POINTS:
        return None
    return f" Only {points} sizes: too few to fit a growth rate."


def _cost(t: Tables) -> list[Finding]:
    """Judge "greater J and K increase computation cost".

    Supported when every LP path's exponent against N exceeds
    ``GROWS_EXP``, partly when some do, contradicted when none does.
    """
    if "speed" not in t:
        return []
    fits = _fits(t, "resolution")
    paths = [(GENERAL_LP, SINGLE), (FAST, SINGLE), (FAST, BATCH)]
    exps = {f"{p} {m}": e for p, m in paths if (e := _exponent(fits, p, m)) is not None}
    if not exps:
        return []
    grows = sum(e > GROWS_EXP for e in exps.values())
    verdict = SUPPORTED if grows == len(exps) else PARTLY if grows else CONTRADICTED
    span, few = fits["range"].iloc[0], _too_few(fits)
    text = ("Per-wrench median against the number of primitive wrenches N (flask, N = "
            f"{span}): " + ", ".join(f"{k} N^{g(e, 2)}" for k, e in exps.items())
            + f"; {grows} of {len(exps)} grow (exponent above {GROWS_EXP})."
            + (few or ""))
    verdict = NOT_TESTED if few else verdict
    values = {f"{k.replace(' ', '_')}_exponent_N": e for k, e in exps.items()}
    return [_claim("Finer linearizations cost more time.",
                   "Greater J and K ... increase computation cost", "Sec. 2, after eq. (9)",
                   text, verdict, SPEED, values, "speed_fits", "speed_resolution")]


def _value(t: Tables) -> list[Finding]:
    """Judge Theorem 1: supported when the polar LP's optima equal the primal LP's (round-off)."""
    if "speed" not in t:
        return []
    flask = t["speed"]["speed_flask"]
    polar = flask[flask["formulation"] == "polar_lp"] if "formulation" in flask.columns \
        else flask[flask["path"].str.startswith("polar_lp")]  # tables stored before the column
    if polar.empty or "max_rel_diff" not in polar:
        return []
    diff = float(polar["max_rel_diff"].max())
    found = bool(polar["all_found"].astype(bool).all())
    verdict = SUPPORTED if found and diff <= SAME_VALUE else CONTRADICTED
    n = int(polar["n_samples"].max())
    text = (f"The polar LP's value against the primal LP's optimum (HiGHS), flask, both "
            f"models, polar_lp/highs and polar_lp/fast, {n} wrenches each: largest relative "
            f"difference {g(diff, 2)}; every wrench solved: {'yes' if found else 'no'}.")
    return [_claim("The polar LP gives the minimum total normal force.",
                   "Substituting it into (19) yields the minimum value s_min = p(-w_ext)",
                   "Sec. 3.2, Theorem 1", text, verdict, SPEED,
                   {"polar_max_rel_diff": diff}, "speed_flask")]


def _step4(t: Tables) -> list[Finding]:
    """Judge eq. (20): contradicted when pinv's coefficients go below zero on a face."""
    if "degenerate" not in t:
        return []
    d = t["degenerate"]["degenerate_face"].set_index("recovery")
    p, a = d.loc["pinv"], d.loc["auto"]
    values = {"face_size": int(p.face_size), "face_rank": int(p.face_rank),
              "pinv_min_coefficient": float(p.min_coefficient),
              "pinv_min_normal_force": float(p.min_normal_force),
              "auto_total": float(a.total_normal_force), "primal": float(a.primal_optimum)}
    scale = max(abs(values["auto_total"]), 1.0)
    verdict = CONTRADICTED if values["pinv_min_coefficient"] < -1e-9 * scale else SUPPORTED
    text = (f"Symmetric square grasp: the supporting face holds {int(p.face_size)} primitive "
            f"wrenches of rank {int(p.face_rank)}; pinv gives coefficients down to "
            f"{g(values['pinv_min_coefficient'])} (`{p.status}`). gripbench's default "
            f"(`{a.used}`) returns {g(values['auto_total'], 6)} N, the primal LP's "
            f"{g(values['primal'], 6)} N.")
    return [_claim("Step 4's pseudoinverse gives non-negative coefficients.",
                   "The components of I_1 from (20) are all non-negative",
                   "Sec. 3.2, eq. (20)", text, verdict, DEGENERATE, values, "degenerate_face")]


def _linear_in_m(t: Tables) -> list[Finding]:
    """Judge "O(ml), linear with the finger number".

    Supported when every LP path's exponent against m is at most ``LINEAR_EXP``,
    partly up to ``PARTLY_EXP``, contradicted above.
    """
    if "speed" not in t:
        return []
    fits = _fits(t, "fingers")
    lp = {f"{p} {m}": e for p, m in [(FAST, SINGLE), (FAST, BATCH), (GENERAL_LP, SINGLE)]
          if (e := _exponent(fits, p, m)) is not None}
    if not lp:
        return []
    exact = {f"{p} {m}": e for p, m in [("socp/clarabel", SINGLE), ("socp/batch", BATCH)]
             if (e := _exponent(fits, p, m)) is not None}
    worst = max(lp.values())
    verdict = SUPPORTED if worst <= LINEAR_EXP else PARTLY if worst <= PARTLY_EXP \
        else CONTRADICTED
    few = _too_few(fits)
    verdict = NOT_TESTED if few else verdict
    text = (f"Per-wrench median against m = {fits['range'].iloc[0]} fingers: "
            + ", ".join(f"{k} m^{g(e, 2)}" for k, e in lp.items()) + ".")
    if exact:
        text += " The exact SOCP, beside it: " + ", ".join(
            f"{k} m^{g(e, 2)}" for k, e in exact.items()) + "."
    text += few or ""
    values = {f"{k.replace(' ', '_')}_exponent_m": e for k, e in {**lp, **exact}.items()}
    return [_claim("The cost is linear in the number of fingers.",
                   "the time complexity of the algorithm is O(ml) and linear with the "
                   "finger number", "Sec. 3.4", text, verdict, SPEED, values, "speed_fits",
                   "speed_fingers")]


def _han(t: Tables) -> list[Finding]:
    """State the nearest measured to Han et al.'s LMI method (not implemented: not tested)."""
    if "speed" not in t:
        return []
    fits = _fits(t, "fingers")
    exact = _exponent(fits, "socp/clarabel", SINGLE)
    lp = _exponent(fits, FAST, SINGLE)
    if exact is None or lp is None:
        return []
    text = ("Han et al.'s LMI method (polynomial) is not implemented here. The nearest "
            f"measured: the exact SOCP on Clarabel, an interior-point method, grows as "
            f"m^{g(exact, 2)}, against m^{g(lp, 2)} for polar_lp/fast (single).")
    return [_claim("The LP is essentially faster than Han et al.'s LMI method.",
                   "essentially faster than the polynomial time complexity of Han et al.'s "
                   "algorithm", "Sec. 3.4", text, NOT_TESTED, SPEED,
                   {"socp/clarabel_single_exponent_m": exact,
                    "polar_lp/fast_single_exponent_m": lp}, "speed_fits")]


def _single_us(flask: pd.DataFrame, path: str) -> float | None:
    rows = flask[(flask["path"] == path) & (flask["mode"] == SINGLE)]
    return None if rows.empty else float(rows["median_us"].median())


def _pentium(t: Tables) -> list[Finding]:
    """State ours beside the paper's 26.6 ms on a Pentium IV (not re-measured: not tested)."""
    if "speed" not in t:
        return []
    flask = t["speed"]["speed_flask"]
    general, fast = _single_us(flask, GENERAL_LP), _single_us(flask, FAST)
    if general is None or fast is None:
        return []
    J, K = int(flask["J"].iloc[0]), int(flask["K"].iloc[0])
    text = (f"Matlab on a Pentium IV is not re-measured. Here, per flask point (J = {J}, "
            f"K = {K}, one solve call; the machine under Assumptions): polar_lp/highs "
            f"{g(general)} us, polar_lp/fast {g(fast)} us: {PAPER_MS * 1e3 / general:,.0f} and "
            f"{PAPER_MS * 1e3 / fast:,.0f} times less than the paper's {PAPER_MS} ms.")
    return [_claim("The paper's timing: 26.6 ms per point.",
                   "The required CPU time on Pentium-IV PC for a point is 26.6 ms",
                   "Sec. 4", text, NOT_TESTED, SPEED,
                   {"paper_ms": PAPER_MS, "general_lp_single_us": general,
                    "fast_single_us": fast}, "speed_flask")]


def paper_claims(tables: Tables) -> list[Finding]:
    """Return the paper's claims the stored tables speak to, in the paper's order."""
    return [*_inscribed(tables), *_quality(tables), *_cost(tables), *_step4(tables),
            *_value(tables), *_linear_in_m(tables), *_han(tables), *_pentium(tables)]
