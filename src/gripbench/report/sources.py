"""What a report or a comparison reads: report folders and results tables, checked.

``gripbench report --from`` and ``gripbench compare`` read folders and tables that other
runs wrote, possibly damaged, cut short or not gripbench's at all. Everything here turns
what is wrong into a :class:`~gripbench.errors.InputError` naming the file and the fault
(a manifest that is not an object, a table that is empty, binary or lacks its columns, a
results table whose only task was cut short), never a raw ``KeyError``.

A *results table* is what ``gripbench bench`` writes: a ``.csv`` file or a ``.parquet``
folder. A *report folder* is what ``gripbench report`` writes: ``manifest.json``, the
studies' tables and the sweeps' ``results.csv``.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import pandas as pd

from gripbench.errors import GripbenchError, InputError
from gripbench.harness.store import ResultStore
from gripbench.report.study import MANIFEST

__all__ = [
    "RESULTS_TABLE",
    "checked",
    "is_results_table",
    "load_manifest",
    "load_tables",
    "read_results",
    "results_path",
    "study_table_files",
]

T = TypeVar("T")

RESULTS_TABLE = "results"
"""The sweeps' table in a report folder (a result store: ``results.csv`` or ``.parquet``)."""


def is_results_table(path: str | Path) -> bool:
    """Whether ``path`` names a results table (a ``.csv`` file or a ``.parquet`` file/folder)."""
    path = Path(path)
    suffix = path.suffix.lower()
    return suffix == ".parquet" or (suffix == ".csv" and not path.is_dir())


def results_path(source: str | Path) -> Path:
    """Return the results table of a report folder, or ``source`` when it is a table.

    Raises
    ------
    InputError
        If there is no such table.
    """
    path = Path(source)
    if not path.exists():
        raise InputError(f"{path} does not exist")
    if not is_results_table(path):
        if not path.is_dir():
            raise InputError(f"{path} is neither a report folder nor a results table "
                             "(.csv, .parquet)")
        candidates = [path / f"{RESULTS_TABLE}.csv", path / f"{RESULTS_TABLE}.parquet"]
        found = next((p for p in candidates if p.exists()), None)
        if found is None:
            raise InputError(f"{path} holds no results table ({RESULTS_TABLE}.csv or "
                             f"{RESULTS_TABLE}.parquet): is it a report folder?")
        path = found
    return path


def read_results(path: str | Path, *, allow_empty: bool = False) -> pd.DataFrame:
    """Read a results table's complete rows; a damaged or empty one is an error naming it."""
    store = ResultStore(path)
    try:
        rows = store.read()
    except (OSError, ValueError, KeyError) as exc:  # InputError is a ValueError: kept
        if isinstance(exc, InputError):
            raise
        raise InputError(f"{path} is not a readable results table ({type(exc).__name__}: "
                         f"{exc})") from None
    if rows.empty and not allow_empty:
        raise InputError(f"{path} {store.why_empty()}")
    return rows


def load_manifest(folder: str | Path) -> dict[str, Any]:
    """Read and check a report folder's manifest; every fault names the file.

    A missing manifest reads as one without studies.
    """
    path = Path(folder) / MANIFEST
    if not path.exists():
        return {"studies": {}}
    try:
        data = json.loads(path.read_text())
    except UnicodeDecodeError:
        raise InputError(f"{path} is not a text file (a manifest is JSON)") from None
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror or exc}") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"{path} is not valid JSON: {exc}") from None
    if not isinstance(data, dict):
        raise InputError(f"{path} must hold a JSON object, got a {type(data).__name__}")
    studies = data.setdefault("studies", {})
    if not isinstance(studies, dict):
        raise InputError(f"{path}: 'studies' must be an object (study name -> entry), got "
                         f"a {type(studies).__name__}")
    for name, entry in studies.items():
        _check_entry(path, name, entry)
    env = data.get("environment", {})
    if not isinstance(env, dict):
        raise InputError(f"{path}: 'environment' must be an object, got a "
                         f"{type(env).__name__}")
    return data


def _check_entry(path: Path, name: str, entry: Any) -> None:
    where = f"{path}: study {name!r}"
    if not isinstance(entry, dict):
        raise InputError(f"{where} must be an object (config, tables, complete), got "
                         f"{entry!r}")
    tables = entry.get("tables", [])
    if not isinstance(tables, list) or not all(isinstance(t, str) for t in tables):
        raise InputError(f"{where}: 'tables' must be a list of table names, got {tables!r}")
    if not isinstance(entry.get("complete", False), bool):
        raise InputError(f"{where}: 'complete' must be true or false, got "
                         f"{entry.get('complete')!r}")


def study_table_files(folder: Path, names: list[str]) -> list[Path]:
    """Return the files of these tables in ``folder`` (CSV or Parquet, and LaTeX)."""
    files = []
    for name in names:
        for suffix in (".csv", ".parquet", ".tex"):
            if (folder / f"{name}{suffix}").exists():
                files.append(folder / f"{name}{suffix}")
    return files


def load_tables(folder: str | Path, study: str, entry: dict[str, Any]) -> dict[str, pd.DataFrame]:
    """Read one study's stored tables; a missing, empty or unreadable one is an error."""
    folder = Path(folder)
    return {name: _read_table(folder, study, name) for name in entry.get("tables", [])}


def _read_table(folder: Path, study: str, name: str) -> pd.DataFrame:
    parquet, csv = folder / f"{name}.parquet", folder / f"{name}.csv"
    if name == RESULTS_TABLE and study == "sweeps":
        path = parquet if parquet.exists() else csv
        if not path.exists():
            raise InputError(f"the sweeps' results table is missing from {folder} "
                             f"(the manifest names it)")
        return read_results(path)
    path = parquet if parquet.exists() else csv
    if not path.exists():
        raise InputError(f"table {name!r} of the study {study!r} is missing from {folder} "
                         f"(no {name}.csv or {name}.parquet)")
    try:
        if path.suffix == ".parquet":
            return pd.read_parquet(path)
        return pd.read_csv(path, keep_default_na=True)
    except pd.errors.EmptyDataError:
        raise InputError(f"{path} (a table of the study {study!r}) is empty") from None
    except UnicodeDecodeError:
        raise InputError(f"{path} (a table of the study {study!r}) is not a text CSV "
                         "(binary content)") from None
    except (pd.errors.ParserError, ValueError, OSError) as exc:
        raise InputError(f"{path} (a table of the study {study!r}) cannot be read: "
                         f"{exc}") from None


def checked(what: str, files: list[Path], tables: dict[str, pd.DataFrame],
            render: Callable[[], T]) -> T:
    """Call ``render()`` (a section or the findings, from stored tables); a fault is an error.

    A renderer is a pure function of its tables, so a ``KeyError`` (a column missing), an
    ``IndexError`` (an empty table) or a type error means a damaged table: the error names
    the files and, for a missing column, the tables that lack it.
    """
    try:
        return render()
    except GripbenchError:
        raise
    except (KeyError, IndexError, TypeError, ValueError, AttributeError) as exc:
        shown = ", ".join(str(f) for f in files) or "its stored tables"
        detail = f"{type(exc).__name__}: {exc}"
        if isinstance(exc, KeyError) and exc.args and isinstance(exc.args[0], str):
            lacking = [n for n, t in tables.items() if exc.args[0] not in t.columns]
            if lacking:
                detail = (f"column {exc.args[0]!r} is missing from "
                          f"{', '.join(lacking)}")
        raise InputError(f"{what} cannot be rendered from {shown}: {detail} (a damaged or "
                         "foreign table?)") from exc
