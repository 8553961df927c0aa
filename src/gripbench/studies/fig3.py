"""The Fig. 3 study: fingertip forces of the whirling flask over one period.

:func:`run` (the report's ``fig3`` study, and ``gripbench flask``) solves the flask with
the paper's polar LP and with the exact SOCP (:func:`fig3_tables`): tables
``fig3_forces`` and ``fig3_smoothness`` (:func:`smoothness`: how much each formulation's
forces jump along the period). The figure is drawn from ``fig3_forces`` alone by
:mod:`gripbench.report.sections.fig3`.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from gripbench.errors import GripbenchWarning
from gripbench.programs import is_exact

__all__ = ["FORCE_COLUMNS", "config", "fig3_tables", "run", "smoothness", "solve_flask"]

FORCE_COLUMNS = ("f_n", "f_o", "f_t", "f_s")
"""Force components per contact, in N except ``f_s`` in N mm."""

def config(quick: bool) -> dict[str, Any]:
    """Return the study's settings: both models at the paper's J = 10, K = 1."""
    return {"models": ["linear", "elliptical"], "J": 10, "K": 1,
            "n_points": 60 if quick else 300}


def run(config: dict[str, Any], out: Path) -> dict[str, pd.DataFrame]:
    """Fig. 3 forces (polar LP and exact SOCP, per model) and their smoothness."""
    forces, smooth = fig3_tables(config["models"], J=config["J"], K=config["K"],
                                 n_points=config["n_points"])
    return {"fig3_forces": forces, "fig3_smoothness": smooth}


def solve_flask(
    model: str = "linear",
    J: int = 10,
    K: int = 1,
    n_points: int = 300,
    formulation: str = "polar_lp",
) -> pd.DataFrame:
    """Solve the flask's dynamic force distribution along one period.

    Parameters
    ----------
    model : {"linear", "elliptical"}
        Soft-finger friction model.
    J, K : int
        Linearization resolution (ignored by the exact ``socp``).
    n_points : int
        Number of times over ``[0, period]`` (both ends included).
    formulation : str
        ``polar_lp`` (the paper's) or any other, e.g. ``socp`` for the exact cones.

    Returns
    -------
    DataFrame
        Tidy, one row per (time, contact): ``t`` (s), ``contact`` (1-3), ``f_n``, ``f_o``,
        ``f_t`` (N), ``f_s`` (N mm), ``total_normal_force`` (N, the sum over the three
        contacts at that time) and ``found``. Forces are NaN where no solution was found.
    """
    from gripbench.programs import compile as compile_problem
    from gripbench.scenarios.flask import whirling_flask

    flask = whirling_flask(model=model)
    times, wrenches = flask.trajectory(n_points)
    problem = compile_problem(flask.grasp, formulation=formulation, J=J, K=K)
    solutions = problem.solve_many(wrenches)
    m = flask.grasp.m
    found = np.array([s.found for s in solutions])
    missing = np.full((m, 4), np.nan)
    forces = np.array([s.forces if s.found else missing for s in solutions])
    total = np.array([s.total_normal_force if s.found else np.nan for s in solutions])
    if not found.all():
        warnings.warn(
            f"no force distribution found at {np.count_nonzero(~found)} of {len(times)} times",
            GripbenchWarning,
            stacklevel=2,
        )
    table = {
        "t": np.repeat(times, m),
        "contact": np.tile(np.arange(1, m + 1), len(times)),
        **{name: forces[:, :, k].ravel() for k, name in enumerate(FORCE_COLUMNS)},
        "total_normal_force": np.repeat(total, m),
        "found": np.repeat(found, m),
    }
    return pd.DataFrame(table)


def fig3_tables(
    models: tuple[str, ...] | list[str] = ("linear", "elliptical"),
    J: int = 10,
    K: int = 1,
    n_points: int = 300,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Fig. 3's forces for each model, polar LP and exact SOCP, and their smoothness.

    Returns
    -------
    forces : DataFrame
        :func:`solve_flask`'s rows with ``model``, ``formulation``, ``J`` and ``K``
        (0 for the exact SOCP).
    smooth : DataFrame
        :func:`smoothness` of ``forces``.
    """
    frames = []
    for model in models:
        for formulation in ("polar_lp", "socp"):
            frame = solve_flask(model, J=J, K=K, n_points=n_points, formulation=formulation)
            exact = is_exact(formulation)  # the default backend's class says so
            frame.insert(0, "K", 0 if exact else K)
            frame.insert(0, "J", 0 if exact else J)
            frame.insert(0, "formulation", formulation)
            frame.insert(0, "model", model)
            frames.append(frame)
    forces = pd.concat(frames, ignore_index=True)
    return forces, smoothness(forces)


def smoothness(forces: pd.DataFrame) -> pd.DataFrame:
    """Largest step and total variation of each formulation's contact forces over time.

    Per (model, formulation): ``largest_step_N`` is the largest change of a contact's
    force vector ``(f_n, f_o, f_t)`` between consecutive times (N), ``total_variation_N``
    the sum of those changes over the period and the contacts, ``largest_spin_step_Nmm``
    and ``spin_variation_Nmm`` the same for the spin moment ``f_s`` (N mm), and
    ``largest_total_step_N`` the largest change of the total normal force.
    """
    rows = []
    keys = [k for k in ("model", "formulation", "J", "K") if k in forces.columns]
    for key, part in forces.groupby(keys, sort=False):
        steps, spins = [], []
        for _, c in part.sort_values("t").groupby("contact"):
            f = c[["f_n", "f_o", "f_t"]].to_numpy()
            steps.append(np.linalg.norm(np.diff(f, axis=0), axis=1))
            spins.append(np.abs(np.diff(c["f_s"].to_numpy())))
        step, spin = np.concatenate(steps), np.concatenate(spins)
        total = part.drop_duplicates("t").sort_values("t")["total_normal_force"].to_numpy()
        rows.append({
            **dict(zip(keys, key if isinstance(key, tuple) else (key,))),
            "points": int(part["t"].nunique()),
            "largest_step_N": float(np.nanmax(step)),
            "total_variation_N": float(np.nansum(step)),
            "largest_spin_step_Nmm": float(np.nanmax(spin)),
            "spin_variation_Nmm": float(np.nansum(spin)),
            "largest_total_step_N": float(np.nanmax(np.abs(np.diff(total)))),
        })
    return pd.DataFrame(rows)
