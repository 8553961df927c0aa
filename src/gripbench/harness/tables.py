"""Stored tables: each written as CSV (Parquet when large) with a LaTeX table beside it.

The studies of :mod:`gripbench.report` and the speed study's command line write their
tables with :func:`write_table`; the renderer reads them back with :func:`read_table`.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pandas as pd

from gripbench.errors import GripbenchError
from gripbench.harness.latex import latex_table

__all__ = ["PARQUET_ROWS", "read_table", "write_table"]

PARQUET_ROWS = 200_000
"""Tables with more rows than this are written as Parquet (when pyarrow is installed)."""


def write_table(folder: str | Path, name: str, frame: pd.DataFrame) -> list[Path]:
    """Write ``frame`` as ``<name>.csv`` (``.parquet`` when large) and ``<name>.tex``.

    The LaTeX file (:func:`.latex.latex_table`: a booktabs float with
    caption and label, escaped, readable column names with units, only the columns a
    paper would print) holds at most 2000 rows; the CSV keeps every column.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    if len(frame) > PARQUET_ROWS and importlib.util.find_spec("pyarrow") is not None:
        path = folder / f"{name}.parquet"
        frame.to_parquet(path, index=False)
    else:
        path = folder / f"{name}.csv"
        frame.to_csv(path, index=False)
    paths.append(path)
    if len(frame) <= 2000:
        tex = folder / f"{name}.tex"
        tex.write_text(latex_table(frame, name))
        paths.append(tex)
    return paths


def read_table(folder: str | Path, name: str) -> pd.DataFrame:
    """Read a table written by :func:`write_table` (CSV or Parquet)."""
    folder = Path(folder)
    if (folder / f"{name}.parquet").exists():
        return pd.read_parquet(folder / f"{name}.parquet")
    path = folder / f"{name}.csv"
    if not path.exists():
        raise GripbenchError(f"table {name!r} is missing from {folder}")
    return pd.read_csv(path, keep_default_na=True)
