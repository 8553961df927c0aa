"""The Findings at the top of the report: each claim of the paper beside what was measured.

Every number comes from the stored tables of the studies (never typed); each finding links
to the section that shows it. :func:`findings` returns :class:`Finding` objects whose
``values`` hold the numbers the sentence states (the report stores them in
``findings.csv``, so that they can be checked against the study tables).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from ..harness.metrics import closure_disagreements
from ..solver_matrix_report import MATRIX, kept_sentence, matrix_findings, solver_matrix_values
from ..speed_report import (
    ROUTES_HEADING,
    exact_batch_ratios,
    fingers_ratios,
    like_ratios,
    route_summary,
)
from .real_objects_section import real_objects_findings
from .sweep_sections import ERROR_METHOD

__all__ = ["Finding", "anchor", "findings", "findings_markdown", "nesting_check"]

SPEED = "Speed: the linearized DFD against the exact SOCP, single and batch"
FLASK_ERR = "Linearization error on the flask"
DISAGREE = "Where the linearization says no and the exact cones say yes"
DEGENERATE = "Step 4 of the paper on a degenerate face"
GEOMETRY = "Geometry of the linearization (no grasp involved)"
QUALITY = "Grasp quality: the Ferrari-Canny epsilon, linearized and exact"
FIG3 = "The flask's contact forces over one period (the paper's Fig. 3)"


def anchor(heading: str) -> str:
    """Return the GitHub anchor of a Markdown heading."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return "#" + text.replace(" ", "-")


@dataclass
class Finding:
    """One claim, what was measured (one or two sentences), the section, the numbers."""

    claim: str
    measured: str
    section: str
    values: dict[str, Any] = field(default_factory=dict)


def _g(v: float, digits: int = 3) -> str:
    return f"{v:.{digits}g}"


def _speed(t: dict[str, dict[str, pd.DataFrame]]) -> list[Finding]:
    if "speed" not in t:
        return []
    out = []
    ratios = like_ratios(t["speed"]["speed_flask"])
    bits, values = [], {}
    for r in ratios.itertuples():
        loop = ("" if r.exact_vectorized or r.mode == "single"
                else " (no batch path: its solve_many loops over solve)")
        bits.append(f"{r.model} {r.mode}: {_g(r.fast_us)} us against {_g(r.exact_us)} us "
                    f"for {r.exact}{loop}, **{_g(r.ratio)}x**")
        values[f"{r.model}_{r.mode}_ratio"] = r.ratio
        values[f"{r.model}_{r.mode}_fast_us"] = r.fast_us
        values[f"{r.model}_{r.mode}_exact_us"] = r.exact_us
    if bits:
        out.append(Finding(
            "Linearization makes dynamic force distribution fast because it is an LP.",
            "Per-wrench medians on the flask (J = 10, K = 1), polar_lp/fast against the "
            "fastest exact SOCP path of the same mode: " + "; ".join(bits) + ".",
            SPEED, values))
    fits = t["speed"]["speed_fits"]
    rows, values = [], {}
    for r in fits[fits["study"].str.startswith("fingers")].itertuples():
        if r.path.startswith("polar_lp/fast") or r.path.startswith("socp/"):
            rows.append(f"{r.path} {r.mode} m^{_g(r.exponent, 2)} (r^2 = {_g(r.r2, 2)})")
            values[f"{r.path}_{r.mode}_exponent_m"] = r.exponent
            values[f"{r.path}_{r.mode}_r2_m"] = r.r2
    res = fits[fits["study"].str.startswith("resolution")]
    for r in res[res.path == "polar_lp/fast"].itertuples():
        rows.append(f"{r.path} {r.mode} against N: N^{_g(r.exponent, 2)} "
                    f"(r^2 = {_g(r.r2, 2)})")
        values[f"{r.path}_{r.mode}_exponent_N"] = r.exponent
        values[f"{r.path}_{r.mode}_r2_N"] = r.r2
    text = "Fitted log-log growth of the per-wrench median: " + "; ".join(rows) + "."
    by_m = fingers_ratios(t["speed"]["speed_fingers"])
    bits = []
    for mode, part in by_m.groupby("mode", sort=False):
        lo, hi = part.loc[part.m.idxmin()], part.loc[part.m.idxmax()]
        bits.append(f"{mode} {_g(lo.ratio)}x at m = {int(lo.m)} and {_g(hi.ratio)}x at "
                    f"m = {int(hi.m)}")
        values[f"{mode}_ratio_m{int(lo.m)}"] = lo.ratio
        values[f"{mode}_ratio_m{int(hi.m)}"] = hi.ratio
    if bits:
        text += (" Like against like, the fastest exact path over polar_lp/fast: "
                 + "; ".join(bits) + " (the exact paths do not depend on N).")
    if rows:
        out.append(Finding("The cost grows as O(m l) (fingers times edges).", text, SPEED,
                           values))
    return out


def _exact_batch(t: dict[str, dict[str, pd.DataFrame]]) -> list[Finding]:
    if "speed" not in t:
        return []
    flask = exact_batch_ratios(t["speed"]["speed_flask"])
    fingers = exact_batch_ratios(t["speed"]["speed_fingers"])
    bits, values = [], {}
    for r in flask.itertuples():
        model = getattr(r, "model", "flask")
        bits.append(f"flask {model}: {_g(r.batch_us)} us against {_g(r.clarabel_us)} us, "
                    f"**{_g(r.ratio)}x**")
        values[f"flask_{model}_exact_batch_ratio"] = r.ratio
        values[f"flask_{model}_socp_batch_us"] = r.batch_us
        values[f"flask_{model}_clarabel_batch_us"] = r.clarabel_us
    for r in fingers.itertuples():
        values[f"m{int(r.m)}_exact_batch_ratio"] = r.ratio
    if not fingers.empty:
        bits.append("seeded random soft-linear grasps: " + ", ".join(
            f"{_g(r.ratio)}x at m = {int(r.m)}" for r in fingers.itertuples()))
    if not bits:
        return []
    return [Finding(
        "(Not in the paper.) The exact SOCP has a structure no general solver uses: six "
        "equality rows and m small cones per wrench.",
        "socp/batch (an interior-point method on that structure, compiled, wrenches side by "
        "side) against socp/clarabel (a kept solver), solve_many against solve_many, "
        "per-wrench medians: " + "; ".join(bits) + ".", SPEED, values)]


def _routes(t: dict[str, dict[str, pd.DataFrame]]) -> list[Finding]:
    if "routes" not in t:
        return []
    s = route_summary(t["routes"]["route_costs"])
    if s["losing"]:
        won = s["cases"] - s["auto_loses"]
        claim = (f"The linearized DFD beat the exact SOCP in batch in {won} of {s['cases']} "
                 "cases (polar_lp/fast, route chosen automatically).")
        where = "It was slower in " + "; ".join(s["losing"])
    else:
        claim = ("The linearized DFD beat the exact SOCP in batch in every case measured "
                 "(polar_lp/fast, route chosen automatically).")
        where = "It was never slower"
    values = {k: s[k] for k in ("cases", "auto_facets", "auto_over_exact_min",
                                "auto_over_exact_max", "auto_over_exact_cpu_max",
                                "auto_loses")}
    return [Finding(
        claim,
        f"Over {s['cases']} cases (flask J x K grid, random grasps of every contact type up "
        f"to 10 fingers, a fresh problem every round), solve_many with auto took "
        f"{_g(s['auto_over_exact_min'])} to {_g(s['auto_over_exact_max'])} of the fastest "
        f"exact path's per-wrench wall time (socp/clarabel or socp/batch, both solve_many), "
        f"at most {_g(s['auto_over_exact_cpu_max'])} of its process CPU time; {where}.",
        ROUTES_HEADING, values)]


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


def _errors(t: dict[str, dict[str, pd.DataFrame]]) -> list[Finding]:
    if "sweeps" not in t:
        return []
    res = t["sweeps"]["results"]
    flask = res[(res["scenario"] == "flask") & (res["method"] == ERROR_METHOD)
                & res["rel_error"].notna()]
    out = []
    if not flask.empty:
        ell = flask[flask["model"] == "elliptical"]
        med = ell.groupby(["J", "K"])["rel_error"].median()
        (j0, k0), (j1, k1) = min(med.index), max(med.index)
        nest = nesting_check(res)
        values = {"coarse_median": med[(j0, k0)], "fine_median": med[(j1, k1)], **{
            k: v for k, v in nest.items() if k != "worst"}}
        text = (f"Flask, soft-elliptical, median relative error of the LP optimum: "
                f"{_g(med[(j0, k0)])} at J = {j0}, K = {k0} against {_g(med[(j1, k1)])} "
                f"at J = {j1}, K = {k1}. Nested refinements raised the optimum for "
                f"{nest['nested_rises']} of {nest['nested_pairs']} wrench comparisons; "
                f"non-nested ones for {nest['non_nested_rises']} of "
                f"{nest['non_nested_pairs']}")
        text += (f", worst {_g(nest['worst_rise'])} relative ({nest['worst']})."
                 if nest["non_nested_rises"] else ".")
        out.append(Finding("Greater J and K improve the linearization.", text, FLASK_ERR,
                           values))
        out += _bicone(res, med)
    table = closure_disagreements(res, by=("scenario", "method", "model", "J", "K"))
    study = table[(table["scenario"] == "random-exact") & (table["method"] == ERROR_METHOD)] \
        if not table.empty else table
    if not study.empty:
        per_j = study.groupby("J")[["fc_no_exact_yes", "grasps"]].sum()
        bits = [f"J = {j}: {int(r.fc_no_exact_yes)} of {int(r.grasps)}"
                for j, r in per_j.iterrows()]
        values = {f"refused_J{j}": int(r.fc_no_exact_yes) for j, r in per_j.iterrows()}
        out.append(Finding(
            "The linearized force-closure test refuses grasps that the exact test accepts.",
            "Grasp evaluations (grasp, model, K) of the random-exact scenario refused by the "
            "linearized test although the exact conic test accepts them: "
            + "; ".join(bits) + ".", DISAGREE, values))
    return out


def _bicone(res: pd.DataFrame, med: pd.Series) -> list[Finding]:
    """Elliptical K = 1 against the soft-linear bicone: same LP optima, error plateau."""
    rows = res[(res["scenario"] == "flask") & (res["method"] == ERROR_METHOD)
               & res["found"].astype(bool)]
    lin = rows[rows["model"] == "linear"].set_index(["J", "wrench"])["optimum"]
    ell = rows[(rows["model"] == "elliptical") & (rows["K"] == 1)].set_index(
        ["J", "wrench"])["optimum"]
    both = pd.concat([lin.rename("lin"), ell.rename("ell")], axis=1, join="inner")
    if both.empty or 1 not in med.index.get_level_values("K"):
        return []
    diff = float(((both.ell - both.lin).abs() / both.lin.abs()).max())
    k1 = med.xs(1, level="K")
    jmax = int(k1.index.max())
    (j1, k_fine) = max(med.index)
    values = {"optimum_max_rel_diff": diff, "ell_K1_median_Jmax": float(k1[jmax]),
              "ell_finest_median": float(med[(j1, k_fine)])}
    return [Finding(
        "Elliptical K = 1 is the bicone (the same edges) and plateaus.",
        f"On the flask the elliptical LP optima at K = 1 equal the soft-linear ones to "
        f"{_g(diff)} relative over {len(both)} (J, wrench) pairs; its median error stays at "
        f"{_g(float(k1[jmax]))} at J = {jmax} (K = 1) against "
        f"{_g(float(med[(j1, k_fine)]))} at J = {j1}, K = {k_fine}.", FLASK_ERR, values)]


def _degenerate(t: dict[str, dict[str, pd.DataFrame]]) -> list[Finding]:
    if "degenerate" not in t:
        return []
    d = t["degenerate"]["degenerate_face"].set_index("recovery")
    p, a = d.loc["pinv"], d.loc["auto"]
    values = {"face_size": int(p.face_size), "face_rank": int(p.face_rank),
              "pinv_min_coefficient": float(p.min_coefficient),
              "pinv_min_normal_force": float(p.min_normal_force),
              "auto_total": float(a.total_normal_force), "primal": float(a.primal_optimum)}
    return [Finding(
        "Step 4 recovers the forces with lambda_1 = -pinv(W_1) w_ext.",
        f"On the symmetric square grasp the supporting face holds {int(p.face_size)} "
        f"primitive wrenches of rank {int(p.face_rank)}: pinv gives coefficients down to "
        f"{_g(float(p.min_coefficient))} and a normal force of "
        f"{_g(float(p.min_normal_force))} N, rejected as `{p.status}`; gripbench's default "
        f"(`{a.used}`) returns {_g(float(a.total_normal_force), 6)} N, the primal LP's "
        f"optimum {_g(float(a.primal_optimum), 6)} N.", DEGENERATE, values)]


def _smooth(t: dict[str, dict[str, pd.DataFrame]]) -> list[Finding]:
    if "fig3" not in t:
        return []
    s = t["fig3"]["fig3_smoothness"]
    bits, values = [], {}
    for model, part in s.groupby("model", sort=False):
        lp = part[part.formulation == "polar_lp"].iloc[0]
        ex = part[part.formulation == "socp"].iloc[0]
        bits.append(f"{model}: largest step {_g(lp.largest_step_N)} N (LP) against "
                    f"{_g(ex.largest_step_N)} N (exact), total variation "
                    f"{_g(lp.total_variation_N)} N against {_g(ex.total_variation_N)} N")
        values.update({f"{model}_lp_step": lp.largest_step_N,
                       f"{model}_exact_step": ex.largest_step_N,
                       f"{model}_lp_tv": lp.total_variation_N,
                       f"{model}_exact_tv": ex.total_variation_N})
    return [Finding("Fig. 3: the LP's contact forces over the period (smoothness not shown).",
                    f"Over {int(s.points.iloc[0])} points of one period: " + "; ".join(bits)
                    + ".", FIG3, values)]


def _quality(t: dict[str, dict[str, pd.DataFrame]]) -> list[Finding]:
    if "quality" not in t:
        return []
    ranking = t["quality"]["quality_ranking"].sort_values(["J", "K"])
    coarse, fine = ranking.iloc[0], ranking.iloc[-1]
    values = {"n_grasps": int(fine.n_grasps),
              "coarse_J": int(coarse.J), "coarse_K": int(coarse.K),
              "coarse_median_error": float(coarse.median_error),
              "coarse_tau": float(coarse.kendall_tau),
              "fine_J": int(fine.J), "fine_K": int(fine.K),
              "fine_median_error": float(fine.median_error),
              "fine_tau": float(fine.kendall_tau)}
    return [Finding(
        "The linearization makes polyhedral grasp analysis (here: the Ferrari-Canny "
        "epsilon) applicable to soft fingers.",
        f"Over {values['n_grasps']} random soft-elliptical grasps the linearized epsilon is "
        f"below the exact one by a median {_g(100 * values['coarse_median_error'])} % at "
        f"J = {values['coarse_J']}, K = {values['coarse_K']} and "
        f"{_g(100 * values['fine_median_error'])} % at J = {values['fine_J']}, "
        f"K = {values['fine_K']}; it ranks the grasps like the exact epsilon with Kendall "
        f"tau {_g(values['coarse_tau'])} and {_g(values['fine_tau'])}.",
        QUALITY, values)]


def _solver_matrix(t: dict[str, dict[str, pd.DataFrame]]) -> list[Finding]:
    if "solver_matrix" not in t:
        return []
    tables = t["solver_matrix"]
    text = " ".join(matrix_findings(tables["solver_matrix"]))
    if "kept_osqp" in tables:
        text += " " + kept_sentence(tables["kept_osqp"])
    return [Finding("(Not in the paper, which solves one LP.) Each objective on every "
                    "formulation and solver that answers it.", text, MATRIX,
                    solver_matrix_values(tables))]


def findings(tables: dict[str, dict[str, pd.DataFrame]]) -> list[Finding]:
    """List the findings that the stored studies support (a study not run gives none)."""
    return [*_speed(tables), *_exact_batch(tables), *_routes(tables), *_errors(tables),
            *_degenerate(tables), *_quality(tables), *_smooth(tables), *_solver_matrix(tables),
            *[Finding(**f) for f in real_objects_findings(tables)]]


def findings_markdown(found: list[Finding]) -> str:
    """Render the Findings section: one bullet per claim, the measurement and a section link."""
    lines = ["## Findings", "",
             "Each claim of the paper beside what this run measured (numbers from the stored "
             "tables; see [findings.csv](findings.csv)).", ""]
    for f in found:
        lines.append(f"- **Paper:** {f.claim} **Measured:** {f.measured} "
                     f"([section]({anchor(f.section)}))")
    if not found:
        lines.append("- No study that supports a finding was run.")
    return "\n".join(lines)


def findings_table(found: list[Finding]) -> pd.DataFrame:
    """One row per stated number: ``claim``, ``name``, ``value``."""
    rows = [{"claim": f.claim, "name": k, "value": float(v)}
            for f in found for k, v in f.values.items()
            if isinstance(v, (int, float, np.integer, np.floating))]
    return pd.DataFrame(rows, columns=["claim", "name", "value"])
