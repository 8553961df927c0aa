"""The built-in studies of the default report, registered in report order.

Each entry joins a study module of :mod:`gripbench.studies` (its ``config(quick)``, and its
``run``, imported only when the study runs) with its section in
:mod:`gripbench.report.sections` (``render(tables, ctx)``, from the stored tables alone).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

from gripbench.report.sections.batch_speed import render_batch_speed
from gripbench.report.sections.comparison import render_comparison
from gripbench.report.sections.degenerate import render_degenerate
from gripbench.report.sections.fig3 import render_fig3
from gripbench.report.sections.flask_facts import render_flask_facts
from gripbench.report.sections.geometry import render_geometry
from gripbench.report.sections.quality import render_quality
from gripbench.report.sections.real_objects import render_real_objects
from gripbench.report.sections.routes import render_routes
from gripbench.report.sections.solver_matrix import render_solver_matrix
from gripbench.report.sections.speed import render_speed
from gripbench.report.sections.sweep import render_sweeps
from gripbench.report.study import Study, register_study

__all__ = ["BUILTIN", "study_config"]


def study_config(module: str) -> Callable[[bool], dict[str, Any]]:
    """``config(quick)`` of the study module ``gripbench.studies.<module>``, imported on call.

    Rendering a report imports no study module (nor the solvers they import).
    """

    def config(quick: bool) -> dict[str, Any]:
        return importlib.import_module(f"gripbench.studies.{module}").config(quick)

    config.__doc__ = f"The settings of :mod:`gripbench.studies.{module}`."
    return config


def _builtin(name: str, title: str, module: str, render: Any, order: int,
           in_report: bool = True) -> Study:
    return Study(name, title, study_config(module), f"gripbench.studies.{module}:run", render,
                 order, in_report)


BUILTIN = [
    _builtin("flask", "flask facts", "flask_facts", render_flask_facts, 10),
    _builtin("sweeps", "sweeps", "sweeps", render_sweeps, 20),
    _builtin("degenerate", "step 4 on a degenerate face", "degenerate", render_degenerate, 30),
    _builtin("geometry", "geometry", "geometry", render_geometry, 40),
    _builtin("quality", "grasp quality", "quality", render_quality, 45),
    _builtin("fig3", "Fig. 3 trajectories", "fig3", render_fig3, 50),
    _builtin("comparison", "side by side", "comparison", render_comparison, 60),
    _builtin("speed", "speed and scaling", "speed", render_speed, 70),
    _builtin("batch_speed", "exact SOCP batched against Clarabel", "batch_speed",
           render_batch_speed, 71, in_report=False),
    _builtin("routes", "fast backend routes", "route_costs", render_routes, 72),
    _builtin("solver_matrix", "solver matrix", "solver_matrix", render_solver_matrix, 75),
    _builtin("real_objects", "real objects", "real_objects", render_real_objects, 80),
]
"""The default report's studies (registered on import)."""

for _study in BUILTIN:
    register_study(_study, replace=True)
