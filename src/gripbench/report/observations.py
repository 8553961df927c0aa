"""gripbench's observations: what the paper does not claim, measured from the stored tables.

Exact against linearized speed (counted case by case, never "always"), where the speed
comes from, what each modelling layer adds to the solver's own time, the fast backend's
automatic route, the bicone plateau, refusals of the
linearized force-closure test, smoothness of the forces, objectives, the epsilon ranking.
Each function takes the stored tables of all studies and returns the observations they
support (none when the study did not run).
"""

from __future__ import annotations

import pandas as pd

from gripbench.harness.metrics import closure_disagreements
from gripbench.report.claims import GENERAL_LP
from gripbench.report.headings import DISAGREE, FIG3, FLASK_ERR, QUALITY, SPEED
from gripbench.report.sections.layer_costs import layer_findings
from gripbench.report.sections.real_objects import real_objects_findings
from gripbench.report.sections.routes import ROUTES_HEADING, route_summary
from gripbench.report.sections.solver_matrix import MATRIX, solver_matrix_values
from gripbench.report.sections.speed import (
    FAST,
    SINGLE,
    exact_batch_ratios,
    fingers_ratios,
    like_ratios,
)
from gripbench.report.sections.sweep import ERROR_METHOD
from gripbench.report.verdict import Finding, g

__all__ = ["MAX_LISTED", "observations"]

Tables = dict[str, dict[str, pd.DataFrame]]
MAX_LISTED = 3
"""At most this many exceptions are named in a sentence (the tables list them all)."""


def _percent(value: float) -> str:
    """Two significant digits below 10 (``2.6``), whole numbers above (``230``)."""
    return f"{value:.2g}" if abs(value) < 10 else f"{value:.0f}"


def _slower(cases: list[tuple[str, float]]) -> str:
    """Name the cases where the fast path was slower: ``(label, exact over fast)``."""
    worse = [(label, r) for label, r in cases if r < 1.0]
    if not worse:
        return "slower in none"
    named = "; ".join(f"{label}, by {_percent(100 * (1 / r - 1))} %"
                      for label, r in worse[:MAX_LISTED])
    more = f" and {len(worse) - MAX_LISTED} more" if len(worse) > MAX_LISTED else ""
    return f"slower at {named}{more}"


def _speed(t: Tables) -> list[Finding]:
    """Count the cases where polar_lp/fast beat the fastest exact path of the same mode."""
    if "speed" not in t:
        return []
    flask = like_ratios(t["speed"]["speed_flask"])
    by_m = fingers_ratios(t["speed"]["speed_fingers"])
    cases: list[tuple[str, float]] = []
    values: dict[str, float] = {}
    for r in flask.itertuples():
        cases.append((f"flask {r.model} {r.mode}", r.ratio))
        values.update({f"{r.model}_{r.mode}_ratio": r.ratio,
                       f"{r.model}_{r.mode}_fast_us": r.fast_us,
                       f"{r.model}_{r.mode}_exact_us": r.exact_us})
    for r in by_m.itertuples():
        cases.append((f"m = {int(r.m)} {r.mode}", r.ratio))
        values[f"{r.mode}_ratio_m{int(r.m)}"] = r.ratio
    if not cases:
        return []
    faster = sum(r >= 1.0 for _, r in cases)
    values.update(speed_cases=len(cases), speed_faster=faster)
    shown = "; ".join(f"{r.model} {r.mode} **{g(r.ratio)}x**" for r in flask.itertuples())
    text = (f"Faster in {faster} of {len(cases)} cases, {_slower(cases)}. Exact over fast, "
            f"flask (J = 10, K = 1): {shown}.")
    span = (f", m = {int(by_m.m.min())} to {int(by_m.m.max())}" if not by_m.empty else "")
    return [Finding("polar_lp/fast against the fastest exact SOCP path of the same mode "
                    f"(flask and random grasps{span}).", text, SPEED, values,
                    source=("speed_flask", "speed_fingers"))]


def _where_speed(t: Tables) -> list[Finding]:
    """Compare LP with SOCP on general solvers, then each structure-exploiting backend."""
    if "speed" not in t:
        return []
    flask = t["speed"]["speed_flask"]
    model = "linear" if "linear" in set(flask["model"]) else flask["model"].iloc[0]
    part = flask[flask["model"] == model].set_index(["path", "mode"])["median_us"]
    need = [(GENERAL_LP, SINGLE), ("socp/clarabel", SINGLE), (FAST, SINGLE)]
    if any(k not in part.index for k in need):
        return []
    general = part[("socp/clarabel", SINGLE)] / part[(GENERAL_LP, SINGLE)]
    fast = part[(GENERAL_LP, SINGLE)] / part[(FAST, SINGLE)]
    batch = exact_batch_ratios(flask)
    batch = batch[batch["model"] == model] if "model" in batch else batch
    values = {"general_lp_over_socp": float(general), "fast_over_general_lp": float(fast)}
    lp_vs = ("is not faster than" if general < 1.2 else f"is {g(general, 2)}x faster than")
    text = (f"Flask ({model}, single): on general solvers the LP {lp_vs} the SOCP "
            f"(socp/clarabel over polar_lp/highs {g(general, 2)}x). The speed is the "
            f"backends': polar_lp/fast {g(fast, 2)}x over polar_lp/highs")
    if not batch.empty:
        values["socp_batch_over_clarabel"] = float(batch["ratio"].iloc[0])
        text += f"; socp/batch {g(values['socp_batch_over_clarabel'], 2)}x over " \
                "socp/clarabel (batch)"
    return [Finding("Where the speed comes from: LP against SOCP, or the backend.",
                    text + ".", SPEED, values, source=("speed_flask",))]


def _routes(t: Tables) -> list[Finding]:
    """Count the cases where the fast backend's automatic route beat the exact SOCP."""
    if "routes" not in t:
        return []
    table = t["routes"]["route_costs"]
    s = route_summary(table)
    won = s["cases"] - s["auto_loses"]
    claim = (f"polar_lp/fast (route auto) beat the exact SOCP in batch in {won} of "
             f"{s['cases']} cases." if s["auto_loses"] else
             "polar_lp/fast (route auto) beat the exact SOCP in batch in every case measured.")
    cases = [(f"{r.scenario} m = {r.m}, J = {r.J}, K = {r.K}", 1 / r.auto_over_exact)
             for r in table.itertuples()]
    text = (f"Per-wrench wall time over the fastest exact path: {g(s['auto_over_exact_min'])} "
            f"to {g(s['auto_over_exact_max'])}; {_slower(cases)}; process CPU time at most "
            f"{g(s['auto_over_exact_cpu_max'])}.")
    values = {k: s[k] for k in ("cases", "auto_facets", "auto_over_exact_min",
                                "auto_over_exact_max", "auto_over_exact_cpu_max",
                                "auto_loses")}
    return [Finding(claim, text, ROUTES_HEADING, values, source=("route_costs",))]


def _bicone(t: Tables) -> list[Finding]:
    """Compare elliptical K = 1 with the soft-linear bicone: same LP optima, error plateau."""
    if "sweeps" not in t:
        return []
    res = t["sweeps"]["results"]
    rows = res[(res["scenario"] == "flask") & (res["method"] == ERROR_METHOD)
               & res["found"].astype(bool)]
    ell_all = rows[(rows["model"] == "elliptical") & rows["rel_error"].notna()]
    med = ell_all.groupby(["J", "K"])["rel_error"].median()
    lin = rows[rows["model"] == "linear"].set_index(["J", "wrench"])["optimum"]
    ell = rows[(rows["model"] == "elliptical") & (rows["K"] == 1)].set_index(
        ["J", "wrench"])["optimum"]
    both = pd.concat([lin.rename("lin"), ell.rename("ell")], axis=1, join="inner")
    if both.empty or med.empty or 1 not in med.index.get_level_values("K"):
        return []
    diff = float(((both.ell - both.lin).abs() / both.lin.abs()).max())
    k1 = med.xs(1, level="K")
    jmax = int(k1.index.max())
    j1, k_fine = max(med.index)
    values = {"optimum_max_rel_diff": diff, "ell_K1_median_Jmax": float(k1[jmax]),
              "ell_finest_median": float(med[(j1, k_fine)])}
    text = (f"Flask: elliptical LP optima at K = 1 equal the soft-linear ones to {g(diff)} "
            f"over {len(both)} (J, wrench) pairs; median error {g(float(k1[jmax]))} at "
            f"J = {jmax}, K = 1 against {g(float(med[(j1, k_fine)]))} at J = {j1}, "
            f"K = {k_fine}, as the paper's K > 1 for the elliptical model implies.")
    return [Finding("Elliptical at K = 1 is the bicone (the same edges) and its error "
                    "plateaus in J.", text, FLASK_ERR, values, source=("results",))]


def _refusals(t: Tables) -> list[Finding]:
    """Count grasps the linearized force-closure test refuses and the exact test accepts."""
    if "sweeps" not in t:
        return []
    table = closure_disagreements(t["sweeps"]["results"],
                                  by=("scenario", "method", "model", "J", "K"))
    if table.empty:
        return []
    study = table[(table["scenario"] == "random-exact") & (table["method"] == ERROR_METHOD)]
    if study.empty:
        return []
    per_j = study.groupby("J")[["fc_no_exact_yes", "grasps"]].sum()
    bits = [f"J = {j}: {int(r.fc_no_exact_yes)} of {int(r.grasps)}" for j, r in per_j.iterrows()]
    values = {f"refused_J{j}": int(r.fc_no_exact_yes) for j, r in per_j.iterrows()}
    return [Finding("The linearized force-closure test refuses grasps that the exact test "
                    "accepts.", "Random grasp evaluations (grasp, model, K) refused by the "
                    "linearized test although the exact conic test accepts them: "
                    + "; ".join(bits) + ".", DISAGREE, values, source=("results",))]


def _smooth(t: Tables) -> list[Finding]:
    """Compare the largest step and total variation of the forces, LP against exact."""
    if "fig3" not in t:
        return []
    s = t["fig3"]["fig3_smoothness"]
    bits, values = [], {}
    for model, part in s.groupby("model", sort=False):
        lp = part[part.formulation == "polar_lp"].iloc[0]
        ex = part[part.formulation == "socp"].iloc[0]
        bits.append(f"{model}: largest step {g(lp.largest_step_N)} N (LP) against "
                    f"{g(ex.largest_step_N)} N (exact), total variation "
                    f"{g(lp.total_variation_N)} against {g(ex.total_variation_N)} N")
        values.update({f"{model}_lp_step": lp.largest_step_N,
                       f"{model}_exact_step": ex.largest_step_N,
                       f"{model}_lp_tv": lp.total_variation_N,
                       f"{model}_exact_tv": ex.total_variation_N})
    return [Finding("The LP's forces move from vertex to vertex of the polyhedral cone; Fig. 3 "
                    "does not show their smoothness.", f"Over {int(s.points.iloc[0])} points "
                    "of one period: " + "; ".join(bits) + ".", FIG3, values,
                    source=("fig3_smoothness",))]


def _quality(t: Tables) -> list[Finding]:
    """Compare the linearized Ferrari-Canny epsilon with the exact one: error, ranking."""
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
    text = (f"Over {values['n_grasps']} random soft-elliptical grasps: below the exact "
            f"epsilon by a median {g(100 * values['coarse_median_error'])} % at "
            f"J, K = {values['coarse_J']}, {values['coarse_K']} and "
            f"{g(100 * values['fine_median_error'])} % at {values['fine_J']}, "
            f"{values['fine_K']}; Kendall tau against the exact ranking "
            f"{g(values['coarse_tau'])} and {g(values['fine_tau'])}.")
    return [Finding("The linearized Ferrari-Canny epsilon ranks soft-finger grasps like the "
                    "exact one.", text, QUALITY, values, source=("quality_ranking",))]


def _best(rows: pd.DataFrame) -> pd.Series | None:
    ok = rows[rows["success"] >= 1.0]
    return None if ok.empty else ok.loc[ok["sgm_single_us"].idxmin()]


def _objectives(t: Tables) -> list[Finding]:
    """Name per objective the fastest fully successful combination, what fell short, kept OSQP."""
    if "solver_matrix" not in t:
        return []
    tables = t["solver_matrix"]
    matrix = tables["solver_matrix"]
    name = "{0.formulation}/{0.backend}/{0.solver}".format
    bits = []
    for objective, rows in matrix.groupby("objective", sort=False):
        best = _best(rows)
        bits.append(f"{objective} {name(best)} ({best['sgm_single_us']:.0f} us)"
                    if best is not None else f"{objective} none")
    short = matrix[matrix["success"] < 1.0]
    rates: dict[str, list[str]] = {}
    for r in short.itertuples():
        rates.setdefault(name(r), []).append(f"{r.success:.0%}")
    failing = [f"{k} ({', '.join(dict.fromkeys(v))})" for k, v in sorted(rates.items())]
    text = "Fastest fully successful, single: " + "; ".join(bits) + "."
    if failing:
        more = f" and {len(failing) - MAX_LISTED} more" if len(failing) > MAX_LISTED else ""
        text += " Below full success: " + ", ".join(failing[:MAX_LISTED]) + more + "."
    kept = tables.get("kept_osqp")
    if kept is not None and not kept.empty:
        first = kept.groupby("n_points", sort=False).head(2) if "n_points" in kept else kept
        n = f" ({int(first['n_points'].iloc[0])}-point trajectory)" if "n_points" in kept \
            else ""
        text += (" Kept OSQP over qpsolvers' OSQP" + n + ": " + ", ".join(
            f"{r.speedup:.2f}x {r.mode}" for r in first.head(2).itertuples()) + ".")
    found = [Finding("Each objective on every formulation and solver that answers it (the "
                     "paper solves one LP).", text, MATRIX, solver_matrix_values(tables),
                     source=tuple(n for n in ("solver_matrix", "kept_osqp") if n in tables))]
    daqp = tables.get("kept_daqp")
    if daqp is not None and not daqp.empty:
        first = daqp.iloc[0]
        found.append(Finding(
            "A hot-started QP (qp/daqp: one DAQP model per grasp) against qpsolvers' DAQP "
            "set up afresh per call.",
            f"Elliptical flask, {int(first['n_points'])}-point trajectory, J = "
            f"{int(first['J'])}, K = {int(first['K'])}: " + ", ".join(
                f"**{r.ratio:.2f}x** {r.mode}" for r in daqp.itertuples())
            + f"; {first['daqp_mean_iterations']:.2f} DAQP iterations per wrench after the "
            f"first ({first['daqp_cold_mean_iterations']:.1f} from an empty working set); "
            f"optima within {daqp['rel_diff_daqp'].max():.1e} of Clarabel's.",
            MATRIX, solver_matrix_values(tables), source=("kept_daqp",)))
    return found


def observations(tables: Tables) -> list[Finding]:
    """Return gripbench's observations that the stored tables support."""
    return [*_speed(tables), *_where_speed(tables), *_routes(tables), *_bicone(tables),
            *_refusals(tables), *_smooth(tables), *_quality(tables), *_objectives(tables),
            *layer_findings(tables), *real_objects_findings(tables)]
