"""The "Real objects" section of the report and its Findings, from the stored tables only.

Reads the tables of :mod:`gripbench.studies.real_objects`: the linearization error of
grasps sampled on meshes beside random-sphere grasps (ratio of medians), the linearized
test's refusals by ``J``, the Ferrari-Canny epsilon linearized against exact with the
Kendall tau of one object's ranking, and the per-wrench time against the number of fingers.
Its Findings are gripbench's observations (``kind = observation``), none a claim of the
paper; they join the report's ``findings.csv``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from gripbench.errors import GripbenchError
from gripbench.report.markdown import markdown_table, title
from gripbench.report.verdict import OBSERVATION, Finding

__all__ = [
    "HEADING",
    "epsilon_table",
    "error_table",
    "real_objects_findings",
    "refusal_table",
    "render_real_objects",
    "timing_table",
]

HEADING = "Real objects: the linearization on grasps sampled on meshes"
EXACT_PATHS = ("socp/batch", "socp/clarabel")


def error_table(rows: pd.DataFrame) -> pd.DataFrame:
    """Median and largest LP-over-exact error by model, J, K: objects, random, ratio of medians."""
    lp = rows[(rows["method"] == "polar_lp/highs") & rows["rel_error"].notna()]
    stats = lp.groupby(["model", "J", "K", "scenario"])["rel_error"].agg(
        ["median", "max", "size"]).unstack("scenario")
    out = pd.DataFrame({
        "objects_median": stats[("median", "objects")],
        "random_median": stats[("median", "random")],
        "objects_max": stats[("max", "objects")], "random_max": stats[("max", "random")],
        "objects_n": stats[("size", "objects")], "random_n": stats[("size", "random")],
    }).reset_index()
    out["ratio_of_medians"] = out["objects_median"] / out["random_median"]
    return out


def refusal_table(rows: pd.DataFrame) -> pd.DataFrame:
    """Per scenario and J: grasp evaluations (grasp, model, K) exact-yes, linearized-no."""
    lp = rows[(rows["method"] == "polar_lp/highs") & (rows["fc_exact"] == 1)]
    per = lp.drop_duplicates(["scenario", "case", "model", "J", "K"])
    per = per.assign(refused=per["fc_linearized"] == 0)
    out = per.groupby(["scenario", "J"])["refused"].agg(refused="sum", evaluations="size")
    out = out.reset_index()
    out["share"] = out["refused"] / out["evaluations"]
    return out


def epsilon_table(eps: pd.DataFrame) -> pd.DataFrame:
    """Per (J, K): median relative error of the linearized epsilon, and Kendall's tau."""
    from scipy.stats import kendalltau

    out = []
    for (J, K), g in eps.groupby(["J", "K"]):
        err = (g["exact"] - g["linearized"]) / g["exact"]
        tau = kendalltau(g["linearized"], g["exact"])
        out.append({"J": J, "K": K, "grasps": len(g), "median_error": err.median(),
                    "max_error": err.max(), "zero_linearized": int((g["linearized"] <= 0).sum()),
                    "kendall_tau": tau.statistic, "p_value": tau.pvalue})
    return pd.DataFrame(out)


def timing_table(timing: pd.DataFrame) -> pd.DataFrame:
    """Per m: per-wrench medians (us) of each path and the best exact over polar_lp/fast.

    Exact paths are those the ``exact`` column marks (asked of the backend class when the
    study ran).
    """
    wide = timing.pivot_table(index="m", columns="method", values="median_s") * 1e6
    named = (set(timing.loc[timing["exact"].astype(bool), "method"])
             if "exact" in timing.columns else set(EXACT_PATHS))  # tables before the column
    exact = [p for p in wide.columns if p in named]
    out = wide.reset_index()
    out.columns.name = None
    if "polar_lp/fast" in wide.columns and exact:
        best = wide[exact].min(axis=1)
        out["best_exact"] = wide[exact].idxmin(axis=1).to_numpy()
        out["exact_over_fast"] = (best / wide["polar_lp/fast"]).to_numpy()
    return out


def _have(t: dict[str, dict[str, pd.DataFrame]]) -> dict[str, pd.DataFrame] | None:
    tables = t.get("real_objects")
    if not tables or "real_objects_rows" not in tables:
        return None
    return tables


def _finding(claim: str, measured: str, section: str, values: dict[str, Any],
             source: str) -> Finding:
    # value names carry the study's name: findings.csv is one table for every study
    return Finding(claim, measured, section,
                   {f"real_objects_{k}": v for k, v in values.items()},
                   kind=OBSERVATION, source=(f"{source}.csv",))


def real_objects_findings(t: dict[str, dict[str, pd.DataFrame]]) -> list[Finding]:
    """Return the study's Findings: gripbench's observations, none of them a claim of the paper.

    None when the study was not run or was skipped.
    """
    tables = _have(t)
    if tables is None:
        return []
    out: list[Finding] = []
    err = error_table(tables["real_objects_rows"]).dropna(subset=["ratio_of_medians"])
    ell = err[err["model"] == "elliptical"] if (err["model"] == "elliptical").any() else err
    if not ell.empty:
        lo = ell.sort_values(["J", "K"]).iloc[0]
        hi = ell.sort_values(["J", "K"]).iloc[-1]
        values = {f"{w}_{s}_median": r[f"{s}_median"] for w, r in (("coarse", lo), ("fine", hi))
                  for s in ("objects", "random")}
        values.update(coarse_ratio=lo.ratio_of_medians, fine_ratio=hi.ratio_of_medians)
        out.append(_finding(
            "The linearization error on grasps sampled on real meshes",
            f"Soft-elliptical, median LP optimum over exact minus 1: real objects "
            f"{lo.objects_median:.3g} against random-sphere {lo.random_median:.3g} at J = "
            f"{int(lo.J)}, K = {int(lo.K)} (ratio of medians **{lo.ratio_of_medians:.3g}**); "
            f"{hi.objects_median:.3g} against {hi.random_median:.3g} at J = {int(hi.J)}, "
            f"K = {int(hi.K)} (**{hi.ratio_of_medians:.3g}**).", HEADING, values,
            "real_objects_rows"))
    ref = refusal_table(tables["real_objects_rows"])
    if not ref.empty:
        bits, values = [], {}
        for J, g in ref.groupby("J"):
            parts = []
            for r in g.itertuples():
                parts.append(f"{r.scenario} {int(r.refused)} of {int(r.evaluations)}")
                values[f"{r.scenario}_refused_share_J{int(J)}"] = r.share
            bits.append(f"J = {int(J)}: " + ", ".join(parts))
        out.append(_finding(
            "The linearized force-closure test refuses grasps that the exact test accepts.",
            "Grasp evaluations (grasp, model, K) that the exact test accepts and the "
            "linearized one refuses, real objects against random-sphere: " + "; ".join(bits)
            + ".", HEADING, values, "real_objects_rows"))
    eps = tables.get("real_objects_epsilon")
    if eps is not None and not eps.empty:
        e = epsilon_table(eps).sort_values(["J", "K"])
        lo, hi = e.iloc[0], e.iloc[-1]
        out.append(_finding(
            "How the linearized Ferrari-Canny epsilon ranks the grasps of one object, against "
            "the exact epsilon",
            f"{int(hi.grasps)} grasps of {eps['object'].iloc[0]}: median relative error of "
            f"the linearized epsilon {lo.median_error:.3g} at J = {int(lo.J)}, K = "
            f"{int(lo.K)} and {hi.median_error:.3g} at J = {int(hi.J)}, K = {int(hi.K)}; "
            f"Kendall tau {lo.kendall_tau:.3g} and **{hi.kendall_tau:.3g}**.", HEADING,
            {"coarse_median_error": lo.median_error, "fine_median_error": hi.median_error,
             "coarse_tau": lo.kendall_tau, "fine_tau": hi.kendall_tau},
            "real_objects_epsilon"))
    timing = tables.get("real_objects_timing")
    if timing is not None and not timing.empty:
        tt = timing_table(timing)
        if "exact_over_fast" in tt.columns:
            lo, hi = tt.iloc[0], tt.iloc[-1]
            out.append(_finding(
                "On real-object grasps, polar_lp/fast against the fastest exact path",
                f"Grasps on {timing['object'].iloc[0]} (J = {int(timing['J'].iloc[0])}, "
                f"K = {int(timing['K'].iloc[0])}, solve_many): the fastest exact "
                f"path over polar_lp/fast per wrench, **{lo.exact_over_fast:.3g}x** at m = "
                f"{int(lo.m)} ({lo.best_exact}) and **{hi.exact_over_fast:.3g}x** at m = "
                f"{int(hi.m)} ({hi.best_exact}).", HEADING,
                {f"exact_over_fast_m{int(r.m)}": r.exact_over_fast for r in tt.itertuples()},
                "real_objects_timing"))
    return out


def _plot(err: pd.DataFrame, tt: pd.DataFrame) -> Any:
    from gripbench.harness.plots import figure

    fig = figure(9, 3.4, top=0.3, wspace=0.35)
    ax1, ax2 = fig.subplots(1, 2)
    for (model, K), g in err.groupby(["model", "K"]):
        for scen, style in (("objects", "o-"), ("random", "x--")):
            ax1.plot(g["J"], g[f"{scen}_median"], style, label=f"{scen} {model} K={K}")
    ax1.set_xscale("log", base=2)
    ax1.set_yscale("log")
    ax1.set_xlabel("J")
    ax1.set_ylabel("median LP / exact - 1")
    ax1.set_title("linearization error")
    ax1.legend(fontsize=6)
    for col in [c for c in tt.columns if "/" in c]:
        ax2.plot(tt["m"], tt[col], "o-", label=col)
    ax2.set_xscale("log")
    ax2.set_yscale("log")
    ax2.set_xlabel("m (fingers)")
    ax2.set_ylabel("us per wrench (median)")
    ax2.set_title("time per wrench, solve_many")
    ax2.legend(fontsize=7)
    return fig


def _grasp_pictures(grasps: pd.DataFrame, ctx: Any) -> str | None:
    """Draw one grasp per finger count (needs the mesh: none without the extra)."""
    from gripbench.harness.plots import figure
    from gripbench.model.contact import Contact
    from gripbench.model.contact_models import SoftFinger
    from gripbench.model.grasp import Grasp
    from gripbench.objects import load, plot_grasp

    try:
        obj = load(grasps["object"].iloc[0])
    except GripbenchError:  # the extra missing (MissingExtraError), or the mesh
        return None
    counts = sorted(grasps["m"].unique())
    fig = figure(3 * len(counts), 3.2, top=0.15)
    for k, m in enumerate(counts):
        g = grasps[grasps["m"] == m]
        contacts = [Contact(np.array(r[["x", "y", "z"]], dtype=float),
                            np.array(r[["nx", "ny", "nz"]], dtype=float),
                            np.array(r[["ox", "oy", "oz"]], dtype=float),
                            model=SoftFinger(float(r["mu"]), float(r["mu_s"]), "elliptical"))
                    for _, r in g.iterrows()]
        forces = g[["f_n", "f_o", "f_t", "f_s"]].to_numpy()
        ax = fig.add_subplot(1, len(counts), k + 1, projection="3d")
        plot_grasp(obj, Grasp(contacts), None if np.isnan(forces).any() else forces, ax=ax)
    return ctx.save(fig, "real_objects_grasps.png")


def render_real_objects(tables: dict[str, pd.DataFrame], ctx: Any) -> str | None:
    """Render the section from the stored tables (one line when the study was skipped)."""
    if "real_objects_skipped" in tables:
        return f"## {HEADING}\n\n{tables['real_objects_skipped']['reason'].iloc[0]}"
    if "real_objects_rows" not in tables:
        return None
    cat, rows = tables["real_objects_catalogue"], tables["real_objects_rows"]
    used = cat[cat["refused"].isna() | (cat["refused"] == "")]
    cfg = ctx.manifest.get("studies", {}).get("real_objects", {}).get("config", {})
    mu, patch = cfg.get("mu", float("nan")), cfg.get("patch", float("nan"))
    cases = rows.loc[rows["scenario"] == "objects", "case"].astype(str)
    grasped = cases.str.replace(r"-m\d+-g\d+$", "", regex=True).nunique()
    n_grasps = rows.groupby("scenario")["case"].nunique()
    err, ref = error_table(rows), refusal_table(rows)
    tt = timing_table(tables["real_objects_timing"])
    eps = epsilon_table(tables["real_objects_epsilon"])
    parts = [
        f"## {HEADING}", "",
        f"{len(used)} of {len(cat)} catalogue objects loaded (pybullet_data meshes, SI "
        f"units, density 1000 kg/m^3; masses {used['mass_kg'].min():.3g} to "
        f"{used['mass_kg'].max():.3g} kg), {len(cat) - len(used)} were refused by the loader "
        f"(why: `real_objects_catalogue.csv`); {grasped} gave grasps"
        + (" (the others ran out of tries)" if grasped < len(used) else "")
        + ". Grasps: antipodal seeds (ray "
        "casts) plus points even by area, kept by the exact force-closure test; wrenches: "
        "gravity in a random direction plus a disturbance of up to half the weight. The "
        f"random-sphere grasps ({n_grasps.get('random', 0)}, beside "
        f"{n_grasps.get('objects', 0)} on the objects) are the `random` scenario with the "
        "same test and finger count (its own friction draws, mu in 0.2 .. 0.8; on the objects "
        f"mu = {mu:g} and mu_s = 3 pi / 16 mu a, a patch of radius a = {patch:g} of the "
        "object's size). The error counts (`*_n`) grow with J: the LP has no answer "
        "for a grasp the linearized test refuses.", "",
        title("LP optimum over exact, minus 1: real objects beside random-sphere grasps"),
        markdown_table(err, ".3g"), "",
        title("Exact test accepts, linearized test refuses: grasp evaluations by J"),
        markdown_table(ref, ".3g"), "",
        title(f"Ferrari-Canny epsilon on {tables['real_objects_epsilon']['object'].iloc[0]}: "
              "linearized against exact, and Kendall tau of the ranking"),
        markdown_table(eps, ".3g"), "",
        title("Per-wrench median time (us, solve_many) against m"),
        markdown_table(tt, ".3g"),
    ]
    image = ctx.save(_plot(err, tt), "real_objects.png")
    if image:
        parts += ["", image]
    grasps = tables.get("real_objects_grasps")
    if grasps is not None and not grasps.empty:
        pic = _grasp_pictures(grasps, ctx)
        if pic:
            parts += ["", "One grasp per finger count, with the forces (green) that hold "
                      "its weight (socp), the friction cones in blue:", "", pic]
    return "\n".join(parts)
