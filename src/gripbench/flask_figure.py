"""Reproduce the paper's Fig. 3: fingertip forces of the whirling flask over one period."""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Literal

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from .errors import GripbenchWarning
from .programs import compile as compile_problem
from .scenarios.flask import whirling_flask

__all__ = ["FORCE_COLUMNS", "plot_fig3", "reproduce_fig3", "solve_flask"]

FORCE_COLUMNS = ("f_n", "f_o", "f_t", "f_s")
"""Force components per contact, in N except ``f_s`` in N mm."""

_PANELS = (
    ("f_n", "normal force $f_n$ (N)"),
    ("f_o", "tangential force $f_o$ (N)"),
    ("f_t", "tangential force $f_t$ (N)"),
    ("f_s", "spin moment $f_s$ (N mm)"),
)


def solve_flask(
    model: Literal["linear", "elliptical"] = "linear",
    J: int = 10,
    K: int = 1,
    n_points: int = 300,
) -> pd.DataFrame:
    """Solve the flask's dynamic force distribution along one period with the polar LP.

    Parameters
    ----------
    model : {"linear", "elliptical"}
        Soft-finger friction model.
    J, K : int
        Linearization resolution.
    n_points : int
        Number of times over ``[0, period]`` (both ends included).

    Returns
    -------
    DataFrame
        Tidy, one row per (time, contact): ``t`` (s), ``contact`` (1-3), ``f_n``, ``f_o``,
        ``f_t`` (N), ``f_s`` (N mm), ``total_normal_force`` (N, the sum over the three
        contacts at that time) and ``found``. Forces are NaN where no solution was found.
    """
    flask = whirling_flask(model=model)
    times, wrenches = flask.trajectory(n_points)
    problem = compile_problem(flask.grasp, formulation="polar_lp", J=J, K=K)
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


def plot_fig3(frame: pd.DataFrame, title: str = "") -> Figure:
    """Four panels (``f_n, f_o, f_t, f_s`` vs ``t``), one line per contact, like Fig. 3."""
    fig = Figure(figsize=(9.0, 6.5), layout="constrained")
    axes = fig.subplots(2, 2, sharex=True)
    for ax, (column, label) in zip(axes.flat, _PANELS):
        for contact, rows in frame.groupby("contact"):
            ax.plot(rows["t"], rows[column], label=f"finger {contact}")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("time $t$ (s)")
    axes[0, 0].legend()
    if title:
        fig.suptitle(title)
    return fig


def reproduce_fig3(
    out_dir: str | Path,
    model: Literal["linear", "elliptical"] = "linear",
    J: int = 10,
    K: int = 1,
    n_points: int = 300,
) -> dict[str, Path]:
    """Solve the whirling flask over one period and write Fig. 3 as a CSV and a PNG.

    Parameters
    ----------
    out_dir : str or Path
        Directory for the files (created if missing).
    model : {"linear", "elliptical"}
        Soft-finger friction model.
    J, K : int
        Linearization resolution of the polar LP.
    n_points : int
        Number of times over one period (3 s).

    Returns
    -------
    dict
        ``{"csv": path, "png": path}``; the CSV holds the table of :func:`solve_flask`.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    frame = solve_flask(model=model, J=J, K=K, n_points=n_points)
    stem = f"flask_fig3_{model}"
    paths = {"csv": out / f"{stem}.csv", "png": out / f"{stem}.png"}
    frame.to_csv(paths["csv"], index=False)
    title = f"Whirling flask, soft-finger {model} model, polar LP (J={J}, K={K})"
    plot_fig3(frame, title).savefig(paths["png"], dpi=150)
    return paths
