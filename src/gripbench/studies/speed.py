"""The speed study: whether the linearized DFD earns its place against the exact SOCP.

Every path (a :class:`~gripbench.harness.tasks.Method` and a mode, ``single`` or ``batch``)
is timed by :func:`gripbench.harness.path_timing.measure_paths`. Ratios compare like with
like: single against single, batch against batch; ``vectorized`` says whether a backend's
``solve_many`` is a batch path of its own or a loop over ``solve``.

* ``polar_lp/fast``: :mod:`gripbench.programs.fast_polar.backend`, batch and single;
* ``polar_lp/highs``, ``primal_lp/highs``: kept HiGHS models, single;
* ``socp/clarabel``: the exact SOCP on a kept Clarabel solver, single and batch;
  ``socp/clarabel (solver call)`` is the same run's bare ``update`` + ``solve`` time;
* every other registered ``socp`` backend with a batch path of its own (``socp/batch``),
  batch and single.

:func:`flask_speed_ratio` times them on the flask (each round compiles every path afresh;
build times are recorded apart); optima of the linearized paths are checked against the
primal LP's of the same run. The scaling part (:mod:`gripbench.studies.speed_scaling`)
repeats the measurement over the number of fingers ``m`` and over the resolution
``(J, K)`` of the elliptical flask.

:func:`config` and :func:`run` are the report's ``speed`` study (tables ``speed_flask``,
``speed_fingers``, ``speed_resolution``, ``speed_fits``), also run by ``gripbench speed``
(``--out``) into a folder of its own. The section is :mod:`gripbench.report.sections.speed`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd

from gripbench.harness.path_timing import (
    BATCH,
    CLARABEL,
    FAST,
    PRIMAL,
    SINGLE,
    MethodPath,
    measure_paths,
    plugin_paths,
    socp_batch_paths,
    summarize,
)
from gripbench.harness.tasks import Method
from gripbench.programs import compile as compile_problem
from gripbench.scenarios.flask import whirling_flask
from gripbench.studies.plugin_backends import with_plugins
from gripbench.studies.speed_scaling import scaling_study

__all__ = ["MODELS", "config", "flask_paths", "flask_speed_ratio", "run"]

MODELS = ("linear", "elliptical")
"""The flask's soft-finger models the study times (both by default)."""


def config(quick: bool) -> dict[str, Any]:
    """Return the report's settings (the plugins recorded: their backends are timed too)."""
    if quick:  # three rounds: a batch path's one block per round is one sample, and one
        # preemption of a loaded machine would be the whole figure with one round
        return with_plugins({"n_points": 30, "rounds": 3, "single_every": 1,
                             "scaling": {"m": [3, 10], "J": [4, 8], "K": [1, 2],
                                         "n_points": 20, "rounds": 3}})
    return with_plugins({"n_points": 300, "rounds": 5, "single_every": 10,
                         "scaling": {"m": [3, 5, 10, 20, 50], "J": [4, 8, 16, 32],
                                     "K": [1, 2, 4, 8], "n_points": 100, "rounds": 1}})


def run(config: dict[str, Any], out: Path) -> dict[str, pd.DataFrame]:
    """Run the study: flask per-wrench times per path and mode, and the scaling study.

    Besides the report's settings (:func:`config`), ``config`` may hold ``J`` and ``K``
    (of the flask part, default 10 and 1), ``models`` (default both) and ``scaling: None``
    (the flask part only: then only ``speed_flask`` is returned).
    """
    from gripbench.harness.progress import bar

    sc = config.get("scaling")
    models = tuple(config.get("models", MODELS))
    J, K = int(config.get("J", 10)), int(config.get("K", 1))
    steps_total = len(models) + (len(sc["m"]) + len(sc["J"]) * len(sc["K"]) if sc else 0)
    with bar(steps_total, "speed") as steps:
        frames = []
        for model in models:
            frames.append(flask_speed_ratio(n_points=config["n_points"], J=J, K=K,
                                            repeats=config["rounds"], model=model,
                                            single_every=config.get("single_every", 1)))
            steps.set_postfix_str(f"flask {model}")
            steps.update(1)

        def step(label: str) -> None:
            steps.set_postfix_str(label)
            steps.update(1)

        tables = {"speed_flask": pd.concat(frames, ignore_index=True)}
        if sc:
            res = scaling_study(ms=sc["m"], Js=sc["J"], Ks=sc["K"], n_points=sc["n_points"],
                                repeats=sc["rounds"], on_step=step)
            tables.update({"speed_fingers": res.fingers, "speed_resolution": res.resolution,
                           "speed_fits": res.fits})
    return tables


def flask_paths() -> tuple[MethodPath, ...]:
    """Return the paths of the flask comparison (exact batch backends and plugins included)."""
    return (
        (Method.parse(FAST), BATCH),
        (Method.parse(FAST), SINGLE),
        (Method("polar_lp", "highs"), SINGLE),
        (Method.parse(PRIMAL), SINGLE),
        (Method.parse(CLARABEL), SINGLE),
        (Method.parse(CLARABEL), BATCH),
        *socp_batch_paths(),
        *plugin_paths(),
    )


def flask_speed_ratio(
    n_points: int = 300,
    J: int = 10,
    K: int = 1,
    repeats: int = 5,
    model: str = "linear",
    single_every: int = 1,
) -> pd.DataFrame:
    """Run the flask comparison: per-(path, mode) medians of every path.

    Parameters
    ----------
    n_points : int
        Wrenches over one period of the whirling flask.
    J, K : int
    repeats : int
        Timed rounds (see :func:`measure_paths`).
    model : {"linear", "elliptical"}
        Soft-finger model of the flask.
    single_every : int
        Mode ``single`` paths solve every ``single_every``-th wrench (see
        :func:`measure_paths`).

    Returns
    -------
    pandas.DataFrame
        :func:`summarize`'s table with the set-up columns ``model``, ``J``, ``K``,
        ``n_points``, ``rounds``, ``single_every`` and the fast backend's facet counts (``n_faces``,
        ``n_simplices``, ``max_face_size``, ``n_primitives``).
    """
    flask = whirling_flask(model)
    _, wrenches = flask.trajectory(n_points=n_points)
    samples = measure_paths(flask.grasp, wrenches, J=J, K=K, repeats=repeats,
                            paths=flask_paths(), single_every=single_every)
    table = summarize(samples)
    fc = compile_problem(flask.grasp, "polar_lp", "fast", J=J, K=K).facet_counts  # type: ignore[attr-defined]
    setup = {"model": model, "J": J, "K": K, "n_points": n_points, "rounds": repeats,
             "single_every": max(1, int(single_every))}
    for key in ("n_faces", "n_simplices", "max_face_size", "n_primitives"):
        setup[key] = fc.get(key)
    for k, (name, value) in enumerate(setup.items()):
        table.insert(k, name, value)
    return table
