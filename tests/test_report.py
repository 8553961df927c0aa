"""The quick report: Markdown with titled tables, PNG plots and the headline on stdout."""

from __future__ import annotations

import re

import pandas as pd
import pytest

from gripbench.markdown import markdown_table
from gripbench.report import SECTIONS, ReportContext, write_report


@pytest.mark.slow
def test_quick_report_writes_markdown_plots_and_headline(tmp_path, capsys):
    report = write_report(tmp_path, quick=True, progress=False)
    text = report.read_text()
    out = capsys.readouterr().out
    assert "flask: 36 primitive wrenches" in out
    assert "force closure yes" in out
    assert re.search(r"total normal force \d+\.\d+ \.\. \d+\.\d+ N", out)
    for heading in ("# gripbench benchmark report", "## Foundation facts",
                    "## Linearization error on the flask", "## Geometry", "## Timing"):
        assert heading in text
    assert "| CPU |" in text and "| numpy |" in text
    # every table has a one-line bold title above it
    lines = text.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("|---"):
            above = [ln for ln in lines[: i - 1] if ln.strip()][-1]
            assert above.startswith("**") and above.endswith("**"), above
    for png in ("flask_error_vs_J.png", "flask_time_vs_edges_elliptical.png",
                "random_time_vs_fingers.png", "flask_fig3_linear.png"):
        path = tmp_path / png
        assert path.stat().st_size > 1000
        assert f"({png})" in text
    w = pd.read_csv(tmp_path / "flask_primitive_wrenches.csv", index_col=0)
    assert w.shape == (6, 36)
    results = pd.read_csv(tmp_path / "results.csv")
    assert {"flask", "random", "random-exact"} == set(results["scenario"])


def test_sections_are_composable(tmp_path):
    def extra(ctx: ReportContext) -> str:
        return "## Extra\n\n" + markdown_table(pd.DataFrame({"a": [1], "b": [0.5]}))

    report = write_report(tmp_path, quick=True, progress=False, sections=[extra])
    text = report.read_text()
    assert "## Extra" in text and "| 1 | 0.5 |" in text
    assert "## Timing" not in text
    assert SECTIONS[0].__name__ == "section_foundation"
