"""The sweeps study: the default benchmark sweeps into ``results.csv``.

:func:`config` gives the study's settings (the sweeps' descriptions: equal ones resume),
:func:`run` runs them into ``<out>/results.csv``, resumed task by task (the crash-safe
store writes that table itself; the study returns it as ``None``). The section is
:func:`gripbench.report.sections.sweep.render_sweeps`.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import pandas as pd

from gripbench.harness.progress import progress_enabled
from gripbench.harness.store import ResultStore
from gripbench.harness.sweep import ScenarioSpec, SweepConfig, all_methods, parse_methods, run_sweep
from gripbench.harness.tasks import Method
from gripbench.plugins.loading import loaded_plugins
from gripbench.studies.plugin_backends import plugin_methods

__all__ = [
    "ACCURACY_METHODS",
    "OTHER_METHODS",
    "config",
    "default_sweeps",
    "describe_sweeps",
    "run",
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


def _default_sweeps(quick: bool) -> list[SweepConfig]:
    no_qp = tuple(m for m in all_methods() if "sum_normal" in m.objectives)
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


def config(quick: bool) -> dict[str, Any]:
    """Return the study's settings: the sweeps it runs, described (equal ones resume)."""
    return {"quick": quick, "sweeps": describe_sweeps(default_sweeps(quick))}


def run(config: dict[str, Any], out: Path) -> dict[str, pd.DataFrame | None]:
    """Run the default sweeps into ``<out>/results.csv`` (resumed task by task)."""
    store = ResultStore(Path(out) / "results.csv")
    for cfg in default_sweeps(config["quick"]):
        run_sweep(cfg, store, progress=progress_enabled())
    return {"results": None}
