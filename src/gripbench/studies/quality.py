"""The grasp-quality study: how the linearization distorts the Ferrari-Canny epsilon.

:func:`run` (a report study: ``run(config, out) -> tables``) measures, for the L1 epsilon of
:func:`gripbench.grasp_quality`:

* ``quality_flask``: the linearized epsilon of the flask (soft-linear and soft-elliptical)
  over ``J`` and ``K`` against the exact bracket, with the relative error
  ``(exact - linearized) / exact`` (exact = the bracket's midpoint; the bracket's own
  relative width is in ``exact_gap``) and the time of each evaluation;
* ``quality_random``: the same on a seeded population of random soft-elliptical grasps, one
  row per grasp and resolution;
* ``quality_ranking``: per ``(J, K)``, Kendall's tau between the linearized and the exact
  epsilon over the population (1: the linearization ranks the grasps exactly as the exact
  cones do).

The section is :mod:`gripbench.report.sections.quality`.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

__all__ = ["config", "run"]


def config(quick: bool) -> dict[str, Any]:
    """Return the study's settings (quick: a small population and a looser bracket)."""
    return {
        "J": [4, 8] if quick else [4, 8, 16],
        "K": [1, 2],
        "flask_torque_scale_mm": 100.0,
        "flask_tol": 1e-3,
        "n_grasps": 4 if quick else 12,
        "m": 4,
        "seed": 14,
        "random_tol": 1e-2 if quick else 3e-3,
    }


def _timed(fn: Any, *args: Any, **kwargs: Any) -> tuple[Any, float]:
    start = time.perf_counter()
    value = fn(*args, **kwargs)
    return value, time.perf_counter() - start


def _rows(grasp: Any, label: str, cfg: dict[str, Any], L: float, tol: float,
          refines_K: bool) -> list[dict[str, Any]]:
    from gripbench.analysis.quality import grasp_quality

    exact, t_exact = _timed(grasp_quality, grasp, torque_scale=L, exact=True, tol=tol,
                            time_limit=None)  # a stored table: no wall-time bound
    rows = []
    for J in cfg["J"]:
        for K in (cfg["K"] if refines_K else [1]):
            lin, t_lin = _timed(grasp_quality, grasp, torque_scale=L, J=J, K=K)
            rows.append({
                "grasp": label, "torque_scale": L, "J": J, "K": K, "linearized": lin.value,
                "exact": exact.value, "exact_lower": exact.lower, "exact_upper": exact.upper,
                "exact_gap": exact.gap, "error": (exact.value - lin.value) / exact.value,
                "time_linearized_s": t_lin, "time_exact_s": t_exact,
                "exact_lps": exact.n_lps,
            })
    return rows


def run(cfg: dict[str, Any], out: Path | None = None) -> dict[str, pd.DataFrame]:
    """Run the study: the tables ``quality_flask``, ``quality_random``, ``quality_ranking``."""
    from scipy.stats import kendalltau

    from gripbench.scenarios.flask import whirling_flask
    from gripbench.scenarios.random_grasps import random_geometry

    flask_rows = []
    for model in ("linear", "elliptical"):
        grasp = whirling_flask(model).grasp
        flask_rows += _rows(grasp, f"flask soft-{model}", cfg, cfg["flask_torque_scale_mm"],
                            cfg["flask_tol"], model == "elliptical")
    rng = np.random.default_rng(cfg["seed"])
    random_rows = []
    for i in range(cfg["n_grasps"]):
        grasp = random_geometry(cfg["m"], rng, models=("elliptical",)).grasp("elliptical")
        random_rows += _rows(grasp, f"random {i}", cfg, 1.0, cfg["random_tol"], True)
    flask = pd.DataFrame(flask_rows)
    random = pd.DataFrame(random_rows)
    ranking = []
    for (J, K), group in random.groupby(["J", "K"]):
        tau = kendalltau(group["linearized"], group["exact"])
        ranking.append({"J": J, "K": K, "n_grasps": len(group), "kendall_tau": tau.statistic,
                        "p_value": tau.pvalue, "median_error": group["error"].median(),
                        "max_error": group["error"].max()})
    return {"quality_flask": flask, "quality_random": random,
            "quality_ranking": pd.DataFrame(ranking)}
