"""Reproduce the paper's Fig. 3: fingertip forces of the whirling flask over one period.

:func:`fig3_tables` solves the flask with the paper's polar LP and with the exact SOCP
(the study of the report and ``gripbench flask`` both use it); :func:`plot_fig3` draws the
LP's forces with the exact ones dashed on top from that table alone (no solver import);
:func:`smoothness` measures how much each formulation's forces jump along the period.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Literal

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from gripbench.errors import GripbenchWarning
from gripbench.harness.plots import figure, legend_below, save_png

__all__ = ["FORCE_COLUMNS", "fig3_tables", "fig3_title", "plot_fig3", "reproduce_fig3",
           "smoothness",
           "solve_flask"]

FORCE_COLUMNS = ("f_n", "f_o", "f_t", "f_s")
"""Force components per contact, in N except ``f_s`` in N mm."""

_PANELS = (
    ("f_n", "normal force $f_n$ (N)"),
    ("f_o", "tangential force $f_o$ (N)"),
    ("f_t", "tangential force $f_t$ (N)"),
    ("f_s", "spin moment $f_s$ (N mm)"),
)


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
            exact = formulation == "socp"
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


def plot_fig3(frame: pd.DataFrame, title: str = "") -> Figure:
    """Four panels (``f_n, f_o, f_t, f_s`` vs ``t``), one colour per contact, like Fig. 3.

    With a ``formulation`` column, the polar LP's forces are solid lines and the exact
    SOCP's dashed lines of the same colour on top.
    """
    fig = figure(9.0, 6.9, top=0.5, bottom=0.95, wspace=0.25, hspace=0.12)
    axes = fig.subplots(2, 2, sharex=True)
    parts = ([("polar_lp", "-", "LP"), ("socp", "--", "exact SOCP")]
             if "formulation" in frame.columns else [(None, "-", "")])
    colors = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple")
    for ax, (column, label) in zip(axes.flat, _PANELS):
        for formulation, style, name in parts:
            rows = frame if formulation is None else frame[frame["formulation"] == formulation]
            for k, (contact, c) in enumerate(rows.groupby("contact")):
                ax.plot(c["t"], c[column], style, color=colors[k % len(colors)],
                        linewidth=1.6 if style == "-" else 1.1,
                        label=f"finger {contact}" + (f", {name}" if name else ""))
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("time $t$ (s)")
    legend_below(fig, axes[0, 0], ncol=3)  # below the panels: it covers no force
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def fig3_title(model: str, J: int, K: int, n_points: int) -> str:
    """Return the one title of the figure, in the report and from ``gripbench flask``."""
    return (f"Whirling flask, soft-finger {model} model: polar LP (J={J}, K={K}, solid) "
            f"and exact SOCP (dashed), {n_points} points")


def reproduce_fig3(
    out_dir: str | Path,
    model: Literal["linear", "elliptical"] = "linear",
    J: int = 10,
    K: int = 1,
    n_points: int = 300,
) -> dict[str, Path]:
    """Solve the whirling flask over one period and write Fig. 3 as a CSV and a PNG.

    The figure is the report's: the polar LP's forces with the exact SOCP's dashed.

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
        ``{"csv": path, "png": path}``; the CSV holds the table of :func:`fig3_tables`.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    frame, _ = fig3_tables((model,), J=J, K=K, n_points=n_points)
    stem = f"flask_fig3_{model}"
    paths = {"csv": out / f"{stem}.csv", "png": out / f"{stem}.png"}
    frame.to_csv(paths["csv"], index=False)
    save_png(plot_fig3(frame, fig3_title(model, J, K, n_points)), paths["png"])
    return paths
