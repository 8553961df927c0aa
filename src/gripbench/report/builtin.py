"""The built-in studies of the default report, registered in report order.

Each entry names its settings (``config(quick)``), its experiment
(``gripbench.studies.builtin_runs:run_...``, imported only when it runs) and its section
(:mod:`.sections.builtin`, :mod:`.sections.speed`).
"""

from __future__ import annotations

from typing import Any

from gripbench.plugins.loading import loaded_plugins
from gripbench.report.sections.builtin import (
    render_comparison,
    render_degenerate,
    render_fig3,
    render_flask_facts,
    render_geometry,
    render_sweeps,
)
from gripbench.report.sections.real_objects import render_real_objects
from gripbench.report.sections.solver_matrix import render_solver_matrix
from gripbench.report.sections.speed import render_routes, render_speed
from gripbench.report.study import Study, register_study
from gripbench.studies import quality as quality_study
from gripbench.studies import real_objects
from gripbench.studies.builtin_runs import plugin_methods

__all__ = ["BUILTIN"]

_RUNS = "gripbench.studies.builtin_runs"


def _with_plugins(config: dict[str, Any]) -> dict[str, Any]:
    """``config`` with the loaded plugins (``--plugin``) recorded, when there are any.

    A study whose table holds the plugins' backends records them, so that resuming its
    folder with other plugins (or none) is refused instead of keeping the old table.
    """
    plugins = loaded_plugins()
    return {**config, "plugins": list(plugins)} if plugins else config


def _sweeps(quick: bool) -> dict[str, Any]:
    from gripbench.studies.builtin_runs import default_sweeps, describe_sweeps

    return {"quick": quick, "sweeps": describe_sweeps(default_sweeps(quick))}


def _flask(quick: bool) -> dict[str, Any]:
    return {"J": 10, "K": 1, "n_points": 12 if quick else 300,
            "epsilon_tol": 1e-2 if quick else 1e-3}


def _fig3(quick: bool) -> dict[str, Any]:
    return {"models": ["linear", "elliptical"], "J": 10, "K": 1,
            "n_points": 60 if quick else 300}


def _geometry(quick: bool) -> dict[str, Any]:
    return {"J": [4, 8, 10] if quick else [4, 6, 8, 10, 12, 16, 24, 32],
            "K": [1, 2] if quick else [1, 2, 3, 4, 6, 8]}


def _comparison(quick: bool) -> dict[str, Any]:
    return _with_plugins({"J": 10, "K": 1, "n_points": 12 if quick else 100})


def _speed(quick: bool) -> dict[str, Any]:
    return _with_plugins(_speed_settings(quick))


def _speed_settings(quick: bool) -> dict[str, Any]:
    if quick:  # three rounds: a batch path's one block per round is one sample, and one
        # preemption of a loaded machine would be the whole figure with one round
        return {"n_points": 30, "rounds": 3, "single_every": 1,
                "scaling": {"m": [3, 10], "J": [4, 8], "K": [1, 2], "n_points": 20,
                            "rounds": 3}}
    return {"n_points": 300, "rounds": 5, "single_every": 10,
            "scaling": {"m": [3, 5, 10, 20, 50], "J": [4, 8, 16, 32], "K": [1, 2, 4, 8],
                        "n_points": 100, "rounds": 1}}


def _routes(quick: bool) -> dict[str, Any]:
    if quick:
        return {"flask_grid": [[4, 1], [10, 1]], "fingers": [3],
                "random_cases": [["elliptical", 4, 8, 2]], "n_wrenches": 20, "rounds": 1}
    return {"flask_grid": [[4, 1], [8, 1], [10, 1], [8, 2], [16, 1], [16, 2], [8, 4],
                           [32, 1], [10, 4], [32, 4]],
            "fingers": [3, 4, 6, 8, 10],
            "random_cases": [["elliptical", 10, 8, 2], ["elliptical", 6, 8, 2],
                             ["elliptical", 4, 10, 4], ["hard", 10, 10, 1],
                             ["mixed", 10, 8, 2]],
            "n_wrenches": 300, "rounds": 1}


def _degenerate(quick: bool) -> dict[str, Any]:
    return {"mu": 0.5, "mu_s": 0.2, "J": 8, "K": 1, "w_ext": [-1.0, -1.0, 0.0, 0.0, 0.0, -1.0]}


def _solver_matrix(quick: bool) -> dict[str, Any]:
    return _with_plugins(_solver_matrix_settings(quick))


def _solver_matrix_settings(quick: bool) -> dict[str, Any]:
    # kept small: the matrix runs every installed objective x formulation x solver; the
    # kept-OSQP comparison on the flask at J = 16, K = 4, along the whole 300-point
    # trajectory (10 ms steps, the flask's default) and a 3000-point one (1 ms steps: 300
    # wrenches in ten runs of 30 consecutive ones, spread over the period)
    # and the kept DAQP model beside qpsolvers' DAQP along the same 300-point trajectory
    if quick:
        return {"J": 6, "K": 1, "n_flask": 3, "n_random": 1, "n_wrenches": 3, "seed": 2024,
                "kept": [{"n_points": 300, "count": 6, "J": 8, "K": 2, "rounds": 1}],
                "kept_daqp": {"n_points": 12, "J": 8, "K": 2, "rounds": 1, "warmup": 2}}
    return {"J": 8, "K": 2, "n_flask": 6, "n_random": 2, "n_wrenches": 4, "seed": 2024,
            "kept": [{"n_points": 300, "J": 16, "K": 4, "rounds": 1},
                     {"n_points": 3000, "count": 300, "windows": 10, "J": 16, "K": 4,
                      "rounds": 1}],
            "kept_daqp": {"n_points": 300, "J": 16, "K": 4, "rounds": 5, "warmup": 20}}


def _real_objects(quick: bool) -> dict[str, Any]:
    """Return the real-objects settings, with plugins' LP and exact backends timed too."""
    cfg = real_objects.config(quick)
    if "skipped" in cfg:
        return cfg
    timed = list(cfg["timing"]["methods"])
    extra = [m.label for m in plugin_methods() if m.formulation != "qp" and m.label not in timed]
    if extra:
        cfg = {**cfg, "timing": {**cfg["timing"], "methods": timed + extra}}
    return _with_plugins(cfg)


BUILTIN = [
    Study("flask", "flask facts", _flask, f"{_RUNS}:run_flask_facts", render_flask_facts, 10),
    Study("sweeps", "sweeps", _sweeps, f"{_RUNS}:run_sweeps", render_sweeps, 20),
    Study("degenerate", "step 4 on a degenerate face", _degenerate,
          f"{_RUNS}:run_degenerate", render_degenerate, 30),
    Study("geometry", "geometry", _geometry, f"{_RUNS}:run_geometry", render_geometry, 40),
    Study("quality", "grasp quality", quality_study.config, "gripbench.studies.quality:run",
          quality_study.render, 45),
    Study("fig3", "Fig. 3 trajectories", _fig3, f"{_RUNS}:run_fig3", render_fig3, 50),
    Study("comparison", "side by side", _comparison, f"{_RUNS}:run_comparison",
          render_comparison, 60),
    Study("speed", "speed and scaling", _speed, f"{_RUNS}:run_speed", render_speed, 70),
    Study("routes", "fast backend routes", _routes, f"{_RUNS}:run_routes", render_routes, 72),
    Study("solver_matrix", "solver matrix", _solver_matrix,
          "gripbench.studies.solver_matrix:run_study", render_solver_matrix, 75),
    Study("real_objects", "real objects", _real_objects,
          "gripbench.studies.real_objects:run", render_real_objects, 80),
]
"""The default report's studies (registered on import)."""

for _study in BUILTIN:
    register_study(_study, replace=True)
