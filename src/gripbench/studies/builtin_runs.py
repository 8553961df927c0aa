"""The experiments of the built-in studies: each ``run(config, out)`` returns its tables.

This is the only report module that solves problems (it is imported when a study runs,
never when a report is rendered). Each function takes the JSON-able configuration its
study's ``config(quick)`` made (:mod:`gripbench.report.builtin`) and returns
``{table name: DataFrame}``; :func:`gripbench.report.study.run_studies` stores them.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from gripbench.analysis.closure import force_closure
from gripbench.harness.store import ResultStore
from gripbench.harness.sweep import ScenarioSpec, SweepConfig, all_methods, parse_methods, run_sweep
from gripbench.harness.tasks import Method
from gripbench.model.contact_models import HardFinger, SoftFinger
from gripbench.model.grasp import Grasp
from gripbench.model.linearization_geometry import geometry_table
from gripbench.plugins.loading import loaded_plugins
from gripbench.programs import BUILTIN_BACKENDS
from gripbench.programs import compile as compile_problem
from gripbench.report.progress import bar, progress_enabled
from gripbench.scenarios.flask import whirling_flask
from gripbench.studies.flask_figure import fig3_tables

__all__ = [
    "default_sweeps",
    "describe_sweeps",
    "plugin_methods",
    "run_comparison",
    "run_degenerate",
    "run_fig3",
    "run_flask_facts",
    "run_geometry",
    "run_routes",
    "run_speed",
    "run_sweeps",
    "square_grasp",
]

FLASK_J = (4, 6, 8, 10, 12, 16, 24, 32)
"""The flask error grid's J (the paper's J = 10 included)."""
FLASK_K = (1, 2, 3, 4, 6, 8)
FLASK_POINTS = 100
"""Points over one period in the flask error sweep (Fig. 3 and the speed study use 300)."""
RANDOM_M = (2, 3, 5, 10)
"""Finger counts of the random sweep (3 grasps each; :data:`LARGE_M` 2 grasps each)."""
LARGE_M = (20, 50)
"""Finger counts of the random sweep's large grasps."""
ACCURACY_METHODS = ("polar_lp/highs", "primal_lp/highs", "socp/clarabel")
"""The random sweep's methods: the paper's polar LP, the primal LP and the exact SOCP on
Clarabel (the reference); the flask sweep runs the polar LP, Clarabel and cvxpy."""
OTHER_METHODS = ("socp/cvxpy", "polar_lp/fast", "qp/qpsolvers")
"""Run on the random grasps up to 10 fingers at ``J`` in {4, 8}, ``K = 1`` (the QP costs
up to seconds per wrench beyond; the fast backend is timed over the whole range by the
speed and routes studies)."""


# -- sweeps --------------------------------------------------------------------------------
def default_sweeps(quick: bool = False) -> list[SweepConfig]:
    """Return the sweeps of the default report.

    Full (every method in mode ``single``; the speed and routes studies time the batch
    paths, every backend of the fast LP and the vectorized exact SOCP, like against like):

    * ``flask``: the flask over one period (100 points, soft-linear and soft-elliptical)
      with ``J`` in 4..32 (the paper's 10 included) and ``K`` in 1..8: the polar LP,
      Clarabel and cvxpy (the primal LP reaches the polar LP's optima; the speed study
      times it on the same grid);
    * ``random``: random force-closure grasps of 2, 3, 5 and 10 fingers (3 grasps each)
      and of 20 and 50 fingers (``random-large``, 2 grasps each), 8 wrenches each,
      soft-linear, soft-elliptical and mixed contacts, ``J`` in {4, 8, 16} and ``K`` in
      {1, 2, 4}, the methods of :data:`ACCURACY_METHODS`;
    * ``random-others``: the grasps up to 10 fingers (the same seed draws them) at ``J``
      in {4, 8}, ``K = 1``, with cvxpy, the fast backend and the QP
      (:data:`OTHER_METHODS`);
    * ``random-exact`` (accuracy only, not timed): grasps kept by the *exact*
      force-closure test, for the disagreements of the linearized test.

    Quick (tests, CI): every registered method but the QP on the flask at 12 points,
    ``J`` in {4, 8, 10}, ``K`` in {1, 2}; a few small random grasps in both modes.

    With plugins loaded (``gripbench report --plugin FILE``), every sweep also runs the
    methods they registered (:func:`plugin_methods`) and records the plugins.
    """
    sweeps = _default_sweeps(quick)
    extra, plugins = plugin_methods(), loaded_plugins()
    if not plugins:
        return sweeps
    return [replace(cfg, plugins=plugins, methods=None if cfg.methods is None else
                    (*cfg.methods, *(m for m in extra if m not in cfg.methods)))
            for cfg in sweeps]


def plugin_methods() -> tuple[Method, ...]:
    """Return the methods registered beyond gripbench's own (``--plugin`` files, modules)."""
    return tuple(m for m in all_methods() if (m.formulation, m.backend) not in BUILTIN_BACKENDS)


def _default_sweeps(quick: bool) -> list[SweepConfig]:
    no_qp = tuple(m for m in all_methods() if m.formulation != "qp")
    disagree = parse_methods(["polar_lp/highs", "socp/clarabel"])
    both = ("single", "batch")
    if quick:
        return [
            SweepConfig((ScenarioSpec.make("flask", n_points=12),), J=(4, 8, 10), K=(1, 2),
                        methods=no_qp, label="flask"),
            SweepConfig((ScenarioSpec.make("random", m=[3, 10], n_grasps=1, n_wrenches=4),),
                        models=("linear", "elliptical"), J=(4, 8), K=(1, 2), label="random",
                        modes=both),
            SweepConfig((ScenarioSpec.make("random-exact", m=[3], n_grasps=3, n_wrenches=3),),
                        J=(4, 8), K=(1, 2), methods=disagree, timing=False,
                        label="random-exact"),
        ]
    models = ["linear", "elliptical", "mixed"]
    accuracy = tuple(Method.parse(m) for m in ACCURACY_METHODS)
    flask_methods = tuple(Method.parse(m) for m in ("polar_lp/highs", "socp/clarabel",
                                                     "socp/cvxpy"))
    return [
        SweepConfig((ScenarioSpec.make("flask", n_points=FLASK_POINTS),), J=FLASK_J, K=FLASK_K,
                    methods=flask_methods, label="flask"),
        SweepConfig((ScenarioSpec.make("random", m=list(RANDOM_M), n_grasps=3, n_wrenches=8,
                                       models=models),),
                    J=(4, 8, 16), K=(1, 2, 4), methods=accuracy, label="random"),
        SweepConfig((ScenarioSpec.make("random", m=list(LARGE_M), n_grasps=2, n_wrenches=8,
                                       models=models),),
                    J=(4, 8, 16), K=(1, 2, 4), methods=accuracy, label="random-large"),
        SweepConfig((ScenarioSpec.make("random", m=list(RANDOM_M), n_grasps=3, n_wrenches=8,
                                       models=models),),
                    J=(4, 8), K=(1,), methods=tuple(Method.parse(m) for m in OTHER_METHODS),
                    label="random-others"),
        SweepConfig((ScenarioSpec.make("random-exact", n_grasps=10),), J=(4, 8, 16),
                    K=(1, 2, 4), methods=disagree, timing=False, label="random-exact"),
    ]


def describe_sweeps(sweeps: list[SweepConfig]) -> list[dict[str, Any]]:
    """JSON-able description of sweeps (the study's configuration; equal ones resume)."""
    return [cfg.describe() for cfg in sweeps]


def run_sweeps(config: dict[str, Any], out: Path) -> dict[str, pd.DataFrame | None]:
    """Run the default sweeps into ``<out>/results.csv`` (resumed task by task)."""
    store = ResultStore(Path(out) / "results.csv")
    for cfg in default_sweeps(config["quick"]):
        run_sweep(cfg, store, progress=progress_enabled())
    return {"results": None}


# -- flask facts ---------------------------------------------------------------------------
FLASK_TORQUE_SCALE_MM = 100.0
"""The torque scale ``L`` of the flask's epsilon fact (about the contacts' distance)."""


def _flask_epsilon(grasp: Any, J: int, K: int, tol: float) -> dict[str, float]:
    """Compute the flask's linearized L1 epsilon and the exact bracket (relative width ``tol``)."""
    from gripbench.analysis.quality import grasp_quality

    lin = grasp_quality(grasp, torque_scale=FLASK_TORQUE_SCALE_MM, J=J, K=K)
    exact = grasp_quality(grasp, torque_scale=FLASK_TORQUE_SCALE_MM, exact=True, tol=tol,
                          time_limit=None)  # a stored table: no wall-time bound
    return {"torque_scale_mm": FLASK_TORQUE_SCALE_MM, "epsilon": lin.value,
            "epsilon_exact_lower": exact.lower, "epsilon_exact_upper": exact.upper}


def run_flask_facts(config: dict[str, Any], out: Path) -> dict[str, pd.DataFrame]:
    """Compute the flask's primitive wrenches, closure verdicts and total normal force range."""
    J, K, n_points = config["J"], config["K"], config["n_points"]
    flask = whirling_flask("linear")
    grasp = flask.grasp
    lin = grasp.linearize(J, K)
    _, wrenches = flask.trajectory(n_points)
    W = lin.W
    shown = np.where(np.abs(W) < 1e-12 * np.abs(W).max(), 0.0, W)  # round-off zeros
    wrench_table = pd.DataFrame(shown.T, columns=["f_x", "f_y", "f_z", "tau_x", "tau_y",
                                                  "tau_z"])
    wrench_table.insert(0, "wrench", [f"w{i + 1}.{j + 1}" for i, j in
                                      zip(lin.contact_of_column, lin.edge_of_column)])
    facts = {"J": J, "K": K, "n_points": n_points, "n_primitives": W.shape[1],
             "m": grasp.m, **_flask_epsilon(grasp, J, K, config.get("epsilon_tol", 1e-3)),
             "force_closure": int(force_closure(grasp, J=J, K=K)),
             "exact_force_closure": int(force_closure(grasp, exact=True))}
    for name, formulation in (("lp", "polar_lp"), ("exact", "socp")):
        sols = compile_problem(grasp, formulation, J=J, K=K).solve_many(wrenches)
        totals = np.array([s.total_normal_force for s in sols if s.found])
        facts[f"{name}_found"] = len(totals)
        facts[f"{name}_min"] = float(totals.min()) if len(totals) else np.nan
        facts[f"{name}_max"] = float(totals.max()) if len(totals) else np.nan
    return {"flask_primitive_wrenches": wrench_table, "flask_facts": pd.DataFrame([facts])}


# -- Fig. 3 --------------------------------------------------------------------------------
def run_fig3(config: dict[str, Any], out: Path) -> dict[str, pd.DataFrame]:
    """Fig. 3 forces (polar LP and exact SOCP, per model) and their smoothness."""
    forces, smooth = fig3_tables(config["models"], J=config["J"], K=config["K"],
                                 n_points=config["n_points"])
    return {"fig3_forces": forces, "fig3_smoothness": smooth}


# -- geometry ------------------------------------------------------------------------------
def run_geometry(config: dict[str, Any], out: Path) -> dict[str, pd.DataFrame]:
    """Compute the inscribed ratio rho and volume fraction per model, J, K (grasp-independent)."""
    models = {
        "hard": HardFinger(0.2),
        "soft-linear": SoftFinger(0.2, 0.4, "linear"),
        "soft-elliptical": SoftFinger(0.2, 0.4, "elliptical"),
    }
    return {"geometry": geometry_table(models, config["J"], config["K"])}


# -- side by side --------------------------------------------------------------------------
def run_comparison(config: dict[str, Any], out: Path) -> dict[str, pd.DataFrame]:
    """Every formulation and backend side by side on the flask (one timing method)."""
    from gripbench.studies.comparison import compare_on_flask, summarize_comparison

    table = compare_on_flask(J=config["J"], K=config["K"], n_points=config["n_points"])
    return {"flask_comparison": summarize_comparison(table)}


# -- speed and scaling ---------------------------------------------------------------------
def run_speed(config: dict[str, Any], out: Path) -> dict[str, pd.DataFrame]:
    """Run the speed study: flask per-wrench times per path and mode, and the scaling study."""
    from gripbench.studies.speed import flask_speed_ratio
    from gripbench.studies.speed_scaling import scaling_study

    sc = config["scaling"]
    models = ("linear", "elliptical")
    with bar(len(models) + len(sc["m"]) + len(sc["J"]) * len(sc["K"]), "speed") as steps:
        frames = []
        for model in models:
            frames.append(flask_speed_ratio(n_points=config["n_points"],
                                            repeats=config["rounds"], model=model,
                                            single_every=config.get("single_every", 1)))
            steps.set_postfix_str(f"flask {model}")
            steps.update(1)

        def step(label: str) -> None:
            steps.set_postfix_str(label)
            steps.update(1)

        res = scaling_study(ms=sc["m"], Js=sc["J"], Ks=sc["K"], n_points=sc["n_points"],
                            repeats=sc["rounds"], on_step=step)
    flask = pd.concat(frames, ignore_index=True)
    return {"speed_flask": flask, "speed_fingers": res.fingers,
            "speed_resolution": res.resolution, "speed_fits": res.fits}


# -- the fast backend's routes -------------------------------------------------------------
def run_routes(config: dict[str, Any], out: Path) -> dict[str, pd.DataFrame]:
    """Each route of polar_lp/fast (forced and ``auto``) against the exact batch paths."""
    from gripbench.studies.route_costs import route_costs

    grid = [tuple(jk) for jk in config["flask_grid"]]
    with bar(1, "routes") as steps:
        cases = [tuple(c) for c in config.get("random_cases", [])]
        table = route_costs(flask_grid=grid, fingers=config["fingers"], random_cases=cases,
                            n_wrenches=config["n_wrenches"], rounds=config["rounds"])
        steps.update(1)
    return {"route_costs": table}


# -- the paper's step 4 on a degenerate face -----------------------------------------------
def square_grasp(mu: float = 0.5, mu_s: float = 0.2) -> Grasp:
    """Four soft-linear contacts at 90 degrees on the unit circle (z = 0), normals inward.

    Its supporting faces hold more than six primitive wrenches (the grasp is symmetric).
    """
    ang = np.arange(4) * np.pi / 2
    pos = np.column_stack([np.cos(ang), np.sin(ang), np.zeros(4)])
    return Grasp.from_arrays(pos, -pos, SoftFinger(mu, mu_s), tangents=[(0, 0, 1)] * 4)


def run_degenerate(config: dict[str, Any], out: Path) -> dict[str, pd.DataFrame]:
    """Compare the paper's pinv recovery with gripbench's default and NNLS on the square grasp."""
    grasp = square_grasp(config["mu"], config["mu_s"])
    w_ext = np.asarray(config["w_ext"], dtype=float)
    J, K = config["J"], config["K"]
    primal = compile_problem(grasp, "primal_lp", J=J, K=K).solve(w_ext)
    rows = []
    for recovery in ("pinv", "auto", "nnls"):
        sol = compile_problem(grasp, "polar_lp", J=J, K=K, recovery=recovery).solve(w_ext)
        forces = sol.forces if sol.found else sol.extras.get("rejected_forces")
        coef = sol.coefficients if sol.found else sol.extras.get("rejected_coefficients")
        face = sol.extras.get("face_size")
        rows.append({
            "recovery": recovery,
            "used": sol.extras.get("recovery", recovery),
            "face_size": face,
            "face_rank": _face_rank(grasp, J, K, w_ext),
            "found": bool(sol.found),
            "status": sol.status.value,
            "min_coefficient": float(np.min(coef)) if coef is not None else np.nan,
            "min_normal_force": float(np.min(forces[:, 0])) if forces is not None else np.nan,
            "total_normal_force": float(forces[:, 0].sum()) if forces is not None else np.nan,
            "primal_optimum": float(primal.total_normal_force),
            "residual": float(sol.residual),
        })
    return {"degenerate_face": pd.DataFrame(rows)}


def _face_rank(grasp: Grasp, J: int, K: int, w_ext: np.ndarray) -> int:
    """Rank of the supporting face's primitive wrenches (at most 6)."""
    from gripbench.programs.lp.recovery import active_face

    lin = grasp.linearize(J, K)
    problem = compile_problem(grasp, "polar_lp", J=J, K=K)
    problem.solve(w_ext)
    u = problem.lp.primal()  # type: ignore[attr-defined]  # the polar LP's kept HiGHS model
    face = active_face(lin.W, u, problem.tolerances.active)
    return int(np.linalg.matrix_rank(lin.W[:, face]))
