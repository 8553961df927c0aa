"""The Fig. 3 section: the flask's contact forces over one period, from ``fig3_forces``.

:func:`plot_fig3` draws the LP's forces with the exact ones dashed on top from the table
alone (no solver import); :func:`render_fig3` is the report's section.
"""

from __future__ import annotations

import pandas as pd
from matplotlib.figure import Figure

from gripbench.harness.plots import figure, legend_below
from gripbench.report.markdown import dash_exact, markdown_table, title
from gripbench.report.study import RenderContext

__all__ = ["fig3_title", "plot_fig3", "render_fig3"]

_PANELS = (
    ("f_n", "normal force $f_n$ (N)"),
    ("f_o", "tangential force $f_o$ (N)"),
    ("f_t", "tangential force $f_t$ (N)"),
    ("f_s", "spin moment $f_s$ (N mm)"),
)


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


def render_fig3(tables: dict[str, pd.DataFrame], ctx: RenderContext) -> str:
    """Fig. 3 with the exact SOCP dashed, per model, and the smoothness of each formulation."""
    forces, smooth = tables["fig3_forces"], tables["fig3_smoothness"]
    parts = ["## The flask's contact forces over one period (the paper's Fig. 3)", "",
             "Solid: the paper's polar LP; dashed: the exact SOCP of the same model. Data: "
             "[fig3_forces.csv](fig3_forces.csv).", ""]
    for model, part in forces.groupby("model", sort=False):
        lp = part[part["formulation"] == "polar_lp"]
        J, K, n = int(lp["J"].iloc[0]), int(lp["K"].iloc[0]), int(lp["t"].nunique())
        img = ctx.save(plot_fig3(part, fig3_title(model, J, K, n)), f"flask_fig3_{model}.png")
        parts += [img or "", ""]
    parts += [title("Smoothness of the force trajectories over the period: largest step "
                    "between consecutive points and total variation, per formulation"),
              markdown_table(dash_exact(smooth), ".4g"), "",
              "What Fig. 3 does not show: the LP's forces move from vertex to vertex of the "
              "polyhedral cone, so they jump where the exact forces glide."]
    return "\n".join(parts)
