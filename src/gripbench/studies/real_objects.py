"""The "Real objects" study: the paper's question asked on grasps sampled on real meshes.

:func:`run` (a report study: ``run(config, out) -> tables``) measures, on grasps sampled on
catalogue meshes (:mod:`gripbench.objects`) beside seeded random grasps on a sphere (the
``random`` scenario, kept by the same exact force-closure test):

* ``real_objects_rows``: per grasp, contact model, wrench and ``(J, K)``, the polar LP's
  optimum over the exact SOCP's (``rel_error``) and the force-closure verdicts (an
  accuracy sweep, not timed);
* ``real_objects_epsilon``: the Ferrari-Canny epsilon of the grasps of one object,
  linearized at each ``(J, K)`` and exact (a certified bracket);
* ``real_objects_timing``: per-wrench time (``solve_many``) against the number of fingers
  for the fastest linearized path (``polar_lp/fast``) and the exact ones (``socp/batch``,
  ``socp/clarabel``) on grasps of one object, measured side by side in one run;
* ``real_objects_catalogue``: the objects asked for, their mass and size, or why they were
  left out.

Without the ``objects`` extra the study returns one table, ``real_objects_skipped``, with
the reason. It returns tables and nothing else; the section is rendered by
:mod:`gripbench.report.sections.real_objects`.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

__all__ = ["ROW_COLUMNS", "config", "missing_extra", "run", "set_n_objects"]

ROW_COLUMNS = ("scenario", "case", "model", "m", "wrench", "J", "K", "method", "found",
               "status", "optimum", "exact_optimum", "rel_error", "fc_linearized",
               "fc_exact")
"""The columns of the sweep rows the study keeps."""


_N_OBJECTS: list[int | None] = [None]


def set_n_objects(n: int | None) -> None:
    """Set how many catalogue objects the next :func:`config` asks for (None: the default).

    ``gripbench report --objects N`` calls it; a number beyond the catalogue means all of it.
    """
    if n is not None and (isinstance(n, bool) or not isinstance(n, int) or n < 1):
        from gripbench.errors import InputError

        raise InputError(f"the number of objects must be an integer >= 1, got {n!r}")
    _N_OBJECTS[0] = n


def missing_extra() -> str | None:
    """Return why the study cannot run here (the ``objects`` extra missing), else None."""
    import importlib.util

    for module in ("trimesh", "pybullet_data"):
        try:
            found = importlib.util.find_spec(module) is not None
        except (ImportError, ValueError):
            found = False
        if not found:
            return (f"skipped: {module} is not installed (pip install "
                    '"gripbench[objects]")')
    return None


def config(quick: bool, n_objects: int | None = None) -> dict[str, Any]:
    """Return the study's settings (``n_objects``: catalogue objects; default 20, quick 3).

    Without the ``objects`` extra: ``{"skipped": reason}`` (the report's header shows it).
    The plugins' LP and exact backends (``--plugin``) are timed too, and the plugins
    recorded.
    """
    from gripbench.studies.plugin_backends import plugin_methods, with_plugins

    reason = missing_extra()
    if reason is not None:
        return {"skipped": reason}
    n_objects = _N_OBJECTS[0] if n_objects is None else n_objects
    n = (3 if quick else 20) if n_objects is None else int(n_objects)
    cfg: dict[str, Any] = {
        "n_objects": n, "m": [3], "n_grasps": 1, "n_wrenches": 3 if quick else 4,
        "models": ["linear", "elliptical"], "J": [4, 8] if quick else [4, 8, 16],
        "K": [1, 2] if quick else [1, 2, 4], "mu": 0.5, "patch": 0.05, "seed": 28,
        "epsilon": {"object": "bunny", "m": 3, "n_grasps": 4 if quick else 8,
                    "J": [4, 8] if quick else [4, 8, 16], "K": [1, 2],
                    "tol": 3e-2 if quick else 1e-2},
        "timing": {"object": "bunny", "m": [3, 6] if quick else [3, 5, 10, 20], "J": 8,
                   "K": 2, "n_wrenches": 20 if quick else 100, "rounds": 2 if quick else 5,
                   "methods": ["polar_lp/fast", "socp/batch", "socp/clarabel"]},
    }
    timed = list(cfg["timing"]["methods"])
    extra = [m.label for m in plugin_methods()
             if "sum_normal" in m.objectives and m.label not in timed]
    if extra:
        cfg = {**cfg, "timing": {**cfg["timing"], "methods": timed + extra}}
    return with_plugins(cfg)


def _skipped(reason: str) -> dict[str, pd.DataFrame]:
    return {"real_objects_skipped": pd.DataFrame({"reason": [reason]})}


def _catalogue(names: list[str], density: float = 1000.0) -> pd.DataFrame:
    from gripbench.errors import InputError
    from gripbench.objects import load

    rows = []
    for name in names:
        try:
            rows.append({**load(name, density=density).describe(), "refused": ""})
        except InputError as exc:
            rows.append({"object": name, "refused": str(exc)})
    return pd.DataFrame(rows)


def _accuracy(cfg: dict[str, Any], names: list[str], progress: bool | None) -> pd.DataFrame:
    from gripbench.harness.sweep import ScenarioSpec, SweepConfig, parse_methods, run_sweep

    methods = parse_methods(["polar_lp/highs", "socp/clarabel"])
    common = {"m": cfg["m"], "n_grasps": cfg["n_grasps"], "n_wrenches": cfg["n_wrenches"],
              "models": cfg["models"]}
    frames = []
    specs = [("objects", ScenarioSpec.make(
        "objects", objects=names, mu=cfg["mu"], patch=cfg["patch"], **common)),
        # the same count of random-sphere grasps, kept by the same (exact) test
        ("random", ScenarioSpec.make("random", closure="exact", **{
            **common, "n_grasps": cfg["n_grasps"] * len(names)}))]
    for label, spec in specs:
        sweep = SweepConfig((spec,), models=tuple(cfg["models"]), J=tuple(cfg["J"]),
                            K=tuple(cfg["K"]), methods=methods, timing=False,
                            seed=cfg["seed"], label=f"real-objects-{label}")
        frames.append(run_sweep(sweep, None, progress=progress))
    rows = pd.concat(frames, ignore_index=True)
    return rows[list(ROW_COLUMNS)]


def _epsilon(cfg: dict[str, Any]) -> pd.DataFrame:
    from gripbench.analysis.quality import grasp_quality
    from gripbench.objects import default_model, load, sample_grasps

    e = cfg["epsilon"]
    obj = load(e["object"])
    grasps = sample_grasps(obj, n_fingers=e["m"], n=e["n_grasps"], seed=cfg["seed"],
                           model=default_model(obj, cfg["mu"], cfg["patch"]),
                           closure="exact", progress=False)
    L = obj.size / 2  # one torque scale for every grasp of the object
    rows = []
    for g, grasp in enumerate(grasps):
        start = time.perf_counter()
        exact = grasp_quality(grasp, torque_scale=L, exact=True, tol=e["tol"])
        t_exact = time.perf_counter() - start
        for J in e["J"]:
            for K in e["K"]:
                start = time.perf_counter()
                lin = grasp_quality(grasp, torque_scale=L, J=J, K=K)
                rows.append({"object": obj.name, "grasp": g, "torque_scale": L, "J": J,
                             "K": K, "linearized": lin.value, "exact": exact.value,
                             "exact_lower": exact.lower, "exact_upper": exact.upper,
                             "exact_gap": exact.gap,
                             "time_linearized_s": time.perf_counter() - start,
                             "time_exact_s": t_exact})
    return pd.DataFrame(rows)


def _timing(cfg: dict[str, Any], progress: bool | None) -> pd.DataFrame:
    """Per-wrench ``solve_many`` medians of each path on one grasp per finger count.

    Timed like the speed study (:func:`gripbench.harness.path_timing.measure_paths`): an
    untimed warm-up, the fast backend's route settled outside the timed rounds, ``rounds``
    rounds with the paths taking turns, each compiling afresh. ``median_s`` is the median
    over the rounds of the batch's wall time per wrench, ``solver_s`` the solver's own share
    (when the backend reports one); ``wrenches`` counts the wrenches every round found;
    ``formulation``, ``backend`` and ``exact`` (asked of the backend class) say what each
    method is.
    """
    from gripbench.harness.path_timing import BATCH, measure_paths
    from gripbench.harness.tasks import Method
    from gripbench.objects.scenario import objects_cases

    t = cfg["timing"]
    cases = objects_cases(seed=cfg["seed"], objects=[t["object"]], m=t["m"], n_grasps=1,
                          n_wrenches=t["n_wrenches"], models=["elliptical"],
                          closure="linearized", mu=cfg["mu"], patch=cfg["patch"])
    paths = [(Method.parse(label), BATCH) for label in t["methods"]]
    frames = []
    for case in cases:
        samples = measure_paths(case.grasp("elliptical"), case.wrenches, J=t["J"], K=t["K"],
                                repeats=int(t.get("rounds", 5)), paths=paths)
        found = samples.groupby(["path", "wrench"])["found"].all().groupby("path").sum()
        per_round = samples.groupby(["path", "round"])[["time_s", "solver_s"]].mean()
        table = per_round.groupby("path").median()
        kind = samples.groupby("path")[["formulation", "backend", "exact"]].first()
        frames.append(pd.DataFrame({
            "m": int(case.info["m"]), "method": table.index,
            "formulation": kind["formulation"].reindex(table.index).to_numpy(),
            "backend": kind["backend"].reindex(table.index).to_numpy(),
            "exact": kind["exact"].reindex(table.index).to_numpy().astype(bool),
            "median_s": table["time_s"].to_numpy(), "solver_s": table["solver_s"].to_numpy(),
            "wrenches": found.reindex(table.index).to_numpy().astype(int)}))
    out = pd.concat(frames, ignore_index=True)
    out.insert(0, "object", t["object"])
    out["J"], out["K"] = t["J"], t["K"]
    return out


def _pictures(cfg: dict[str, Any]) -> pd.DataFrame:
    """One grasp per finger count on the timing object, with the forces holding its weight."""
    from gripbench.objects import default_model, load, sample_grasps
    from gripbench.programs import solve

    t = cfg["timing"]
    obj = load(t["object"])
    rows = []
    for m in t["m"]:
        grasp = sample_grasps(obj, n_fingers=m, n=1, seed=cfg["seed"], closure="exact",
                              model=default_model(obj, cfg["mu"], cfg["patch"]),
                              progress=False)[0]
        sol = solve(grasp, obj.gravity_wrench(), formulation="socp")
        forces = sol.forces if sol.found and sol.forces is not None else np.full((m, 4), np.nan)
        for i, c in enumerate(grasp.contacts):
            rows.append({"object": obj.name, "m": m, "contact": i,
                         **dict(zip(("x", "y", "z"), c.position)),
                         **dict(zip(("nx", "ny", "nz"), c.normal)),
                         **dict(zip(("ox", "oy", "oz"), c.tangent)),
                         **dict(zip(("f_n", "f_o", "f_t", "f_s"), forces[i])),
                         "mu": getattr(c.model, "mu", np.nan),
                         "mu_s": getattr(c.model, "mu_s", np.nan)})
    return pd.DataFrame(rows)


def run(cfg: dict[str, Any], out: Path | None = None, progress: bool | None = None
        ) -> dict[str, pd.DataFrame]:
    """Run the study; return its tables (one ``real_objects_skipped`` without the extra)."""
    from gripbench.objects import MissingExtraError, catalog
    from gripbench.objects.scenario import pick_objects

    if "skipped" in cfg:
        print(f"real_objects: {cfg['skipped']}", flush=True)
        return _skipped(cfg["skipped"])
    try:
        names = pick_objects(int(cfg["n_objects"]), catalog())
    except MissingExtraError as exc:
        return _skipped(str(exc))
    cat = _catalogue(names)
    cat["order"] = np.arange(len(cat))
    # the objects the loader accepts, so that the sphere gets as many grasps as they do
    loaded = cat.loc[cat["refused"] == "", "object"].tolist() or names
    return {"real_objects_catalogue": cat,
            "real_objects_rows": _accuracy(cfg, loaded, progress),
            "real_objects_epsilon": _epsilon(cfg),
            "real_objects_timing": _timing(cfg, progress),
            "real_objects_grasps": _pictures(cfg)}
