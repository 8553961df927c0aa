"""Markdown helpers shared by the report and the speed study (no extra dependency)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

__all__ = ["dash_exact", "markdown_table", "title"]


def _fmt(value: Any, floatfmt: str) -> str:
    if value is None:
        return ""
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        if np.isnan(value):
            return ""
        return format(float(value), floatfmt)
    return str(value).replace("|", "\\|")


def markdown_table(frame: pd.DataFrame, floatfmt: str = ".4g", index: bool = False) -> str:
    """Render a DataFrame as a GitHub Markdown table."""
    if index:
        frame = frame.reset_index()
    cols = [str(c) for c in frame.columns]
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    for row in frame.itertuples(index=False):
        lines.append("| " + " | ".join(_fmt(v, floatfmt) for v in row) + " |")
    return "\n".join(lines)


def title(text: str) -> str:
    """Return the one-line bold title that stands above every table."""
    return f"**{text}**\n\n"


def dash_exact(frame: pd.DataFrame) -> pd.DataFrame:
    """``J`` and ``K`` shown as "-" on rows of exact methods (stored as 0: no J, K)."""
    out = frame.copy()
    for col in ("J", "K"):
        if col in out.columns:
            out[col] = [("-" if int(v) == 0 else str(int(v))) if pd.notna(v) else "-"
                        for v in out[col]]
    return out
