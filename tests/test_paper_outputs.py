"""Paper-ready outputs: LaTeX tables that compile, plots at print resolution in print formats."""

from __future__ import annotations

import re
import shutil
import subprocess

import numpy as np
import pandas as pd
import pytest

import gripbench as gb
from gripbench.harness.latex import (
    PAPER_COLUMNS,
    column_title,
    escape_latex,
    latex_table,
)
from gripbench.harness.plots import PRINT_DPI, parse_formats
from gripbench.report import render_report, write_report

UNESCAPED = re.compile(r"(?<!\\)[_%&#$]")


def _cells(tex: str) -> list[str]:
    """Return the cells and column titles of a tabular (the text between the ``&`` separators)."""
    body = tex.split(r"\toprule", 1)[1].split(r"\bottomrule", 1)[0]
    cells = []
    for line in body.splitlines():
        line = line.strip()
        if not line or line.startswith("\\midrule"):
            continue
        assert line.endswith(r"\\"), line
        cells += [c.strip() for c in line[:-2].split(" & ")]
    return cells


def _math_free(cell: str) -> str:
    return re.sub(r"(?<!\\)\$[^$]*(?<!\\)\$", "", cell)  # $\mu$s is meant as math


def assert_escaped(tex: str) -> None:
    """No unescaped ``_``, ``%``, ``&``, ``#`` in any cell or column title, nor the caption."""
    for cell in _cells(tex):
        assert not UNESCAPED.search(_math_free(cell)), cell
    caption = re.search(r"\\caption\{(.*)\}", tex).group(1)
    assert not UNESCAPED.search(caption), caption
    label = re.search(r"\\label\{(.*)\}", tex).group(1)
    assert re.fullmatch(r"tab:[A-Za-z0-9-]+", label), label


def test_escape_latex_escapes_every_special():
    assert escape_latex("polar_lp/fast 5% & #1 $x$ {a} ~^\\") == (
        r"polar\_lp/fast 5\% \& \#1 \$x\$ \{a\} \textasciitilde{}\textasciicircum{}"
        r"\textbackslash{}")


def test_column_titles_are_readable_with_units():
    assert column_title("median_us") == r"median ($\mu$s)"
    assert column_title("build_ms") == "build (ms)"
    assert column_title("largest_step_N") == "largest step (N)"
    assert column_title("spin_variation_Nmm") == "spin variation (N mm)"
    assert column_title("exact_over_path") == "exact/path"
    assert column_title("n_found") == "n found"


def test_a_table_with_specials_everywhere_is_escaped_with_caption_and_label():
    frame = pd.DataFrame({"path": ["polar_lp/fast", "a & b", "100%"], "median_us": [1.5, 2, 3],
                          "task_key": ["x_1", "y", "z"], "note": ["#", "_", "&"]})
    tex = latex_table(frame, "my_table", caption="Times of polar_lp & co (50%)")
    assert_escaped(tex)
    assert r"\caption{Times of polar\_lp \& co (50\%)}" in tex
    assert r"\label{tab:my-table}" in tex and r"\begin{table}[htbp]" in tex
    assert "task" not in tex and "note" not in tex  # bookkeeping stays in the CSV only
    assert r"polar\_lp/fast & 1.5 \\" in tex and r"a \& b" in tex


def test_a_known_table_prints_the_paper_columns_only():
    cols = ["model", "J", "K", "n_points", "rounds", "single_every", "n_faces", "path",
            "mode", "vectorized", "median_us", "q25_us", "q75_us", "n_samples", "all_found",
            "max_rel_diff", "build_ms", "route", "exact_over_path"]
    frame = pd.DataFrame([["linear", 10, 1, 30, 1, 1, 886, "polar_lp/fast", "single", True,
                           4.5, 4.0, 5.0, 30, True, 1e-14, 30.0, "facets", 30.0]], columns=cols)
    tex = latex_table(frame, "speed_flask")
    head = _cells(tex)[: len(PAPER_COLUMNS["speed_flask"])]
    assert head == [column_title(c) for c in PAPER_COLUMNS["speed_flask"]]
    assert len(_cells(tex)) == 2 * len(PAPER_COLUMNS["speed_flask"])


def _engine() -> list[str] | None:
    for name, args in (("pdflatex", ["-interaction=nonstopmode", "-halt-on-error"]),
                       ("lualatex", ["-interaction=nonstopmode", "-halt-on-error"]),
                       ("tectonic", [])):
        if shutil.which(name):
            return [name, *args]
    return None


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    write_report(out, quick=True, only=["flask", "degenerate", "geometry", "fig3"],
                 progress=False, formats="png,pdf")
    return out


@pytest.mark.slow
def test_every_stored_latex_table_is_escaped(folder):
    texs = sorted(folder.glob("*.tex"))
    assert len(texs) >= 6
    for tex in texs:
        assert_escaped(tex.read_text())


@pytest.mark.skipif(_engine() is None, reason="no LaTeX engine installed")
def test_every_stored_latex_table_compiles(folder, tmp_path):
    inputs = "\n".join(rf"\input{{{t.resolve()}}}" for t in sorted(folder.glob("*.tex")))
    doc = tmp_path / "tables.tex"
    doc.write_text("\\documentclass{article}\n\\usepackage{booktabs}\n\\begin{document}\n"
                   f"{inputs}\n\\end{{document}}\n")
    done = subprocess.run([*_engine(), doc.name], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stdout[-2000:]


@pytest.mark.slow
def test_plots_come_in_every_format_asked_at_print_resolution(folder):
    from PIL import Image

    for model in ("linear", "elliptical"):
        png, pdf = folder / f"flask_fig3_{model}.png", folder / f"flask_fig3_{model}.pdf"
        assert pdf.read_bytes().startswith(b"%PDF")
        with Image.open(png) as image:
            dpi = image.info["dpi"]
        assert round(dpi[0]) == PRINT_DPI
    text = (folder / "report.md").read_text()
    assert "(flask_fig3_linear.png)" in text and ".pdf)" not in text  # the report shows PNG


def test_an_unknown_plot_format_is_refused_before_any_work(folder, tmp_path):
    with pytest.raises(ValueError, match="png, pdf, svg"):
        parse_formats("png,gif")
    with pytest.raises(gb.GripbenchError, match="gif"):
        write_report(tmp_path / "never", quick=True, only=["geometry"], progress=False,
                     formats="gif")
    assert not (tmp_path / "never").exists()
    with pytest.raises(gb.GripbenchError, match="gif"):
        render_report(folder, tmp_path / "r", formats="gif")


def test_legends_stand_below_the_axes_and_cover_no_data():
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from gripbench.report.sections.fig3 import plot_fig3

    t = np.linspace(0, 3, 20)
    frame = pd.DataFrame([{"formulation": f, "contact": c, "t": ti, "f_n": 1.0, "f_o": 0.1,
                           "f_t": 0.2, "f_s": 0.01}
                          for f in ("polar_lp", "socp") for c in (1, 2, 3) for ti in t])
    fig = plot_fig3(frame, "title")
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    (legend,) = fig.legends
    box = legend.get_window_extent(renderer)
    for ax in fig.axes:
        assert not ax.get_legend()  # no legend inside any panel
        assert not box.overlaps(ax.get_window_extent(renderer))
    assert len(legend.get_texts()) == 6  # three fingers, LP and exact
