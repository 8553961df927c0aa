"""Crash-safe storage of sweep rows: a CSV file or a Parquet directory, one task at a time.

A sweep appends each finished task's rows at once, so an interrupted sweep keeps every
task it finished, and running the same command again skips them (:meth:`done_keys`).

CSV (``results.csv``). A task's rows are encoded in memory and written with *one*
``os.write`` on a file descriptor opened with ``O_APPEND``, then ``fsync``-ed. Every row
carries ``task_key``, ``task_rows`` (how many rows the task wrote) and ``task_run`` (which
attempt wrote it), so a task cut short by a crash (a torn last line, or fewer rows than
``task_rows``) is recognised, ignored when reading, and recomputed on resume. A torn last
line is cut off before the next append. Text fields are kept on one line.

Parquet (``results.parquet``, a directory). Each task becomes one part file, written
under a temporary name and ``os.replace``-d into place, so a part is either whole or
absent.

Either way :meth:`read` returns one tidy :class:`pandas.DataFrame` holding, for each task,
its last complete attempt.
"""

from __future__ import annotations

import csv
import io
import json
import os
import re
from collections.abc import Iterable, Iterator, Mapping, Sequence
from contextlib import AbstractContextManager, contextmanager, nullcontext
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from gripbench.errors import InputError
from gripbench.harness.columns import COLUMNS
from gripbench.harness.output_paths import check_writable_file, check_writable_folder
from gripbench.harness.store_lock import StoreLock

__all__ = ["ResultStore", "typed_frame", "writing"]

_DTYPES = {"int": "int64", "float": "float64", "bool": "bool", "str": "object"}


def typed_frame(rows: Sequence[Mapping[str, Any]], columns: Mapping[str, str]) -> pd.DataFrame:
    """Return rows as a DataFrame with the declared column types, built once.

    ``columns`` maps each column's name, in the frame's order, to its type (``"int"``,
    ``"float"``, ``"bool"`` or ``"str"``, as in :data:`gripbench.harness.columns.COLUMNS`);
    a float cell that is None or "" becomes ``nan``.
    """
    data = {}
    for name, kind in columns.items():
        values = [row.get(name) for row in rows]
        if kind == "float":
            data[name] = np.array(
                [np.nan if v is None or v == "" else float(v) for v in values], dtype=float
            )
        elif kind == "int":
            data[name] = np.array([int(v) for v in values], dtype=np.int64)  # type: ignore[arg-type]
        elif kind == "bool":
            data[name] = np.array([_as_bool(v) for v in values], dtype=bool)
        else:
            data[name] = np.array([_cell(v) for v in values], dtype=object)
    return pd.DataFrame(data, columns=list(columns))


def _as_bool(value: Any) -> bool:
    if isinstance(value, str):
        return value.strip().lower() in ("true", "1", "yes")
    return bool(value)


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, (bool, np.bool_)):
        return "True" if value else "False"
    if isinstance(value, (float, np.floating)):
        return repr(float(value))  # shortest repr that round-trips exactly
    return " ".join(str(value).split())  # one physical line per row


def _write_json(path: Path, data: Any) -> None:
    """Write ``data`` as JSON to ``path`` atomically (a temporary file, then a rename)."""
    tmp = path.with_name(path.name + f".tmp-{os.getpid()}")
    tmp.parent.mkdir(parents=True, exist_ok=True)
    tmp.write_text(json.dumps(data, indent=1) + "\n")
    os.replace(tmp, path)


class ResultStore:
    """Rows of a sweep in ``path``: a ``.csv`` file or a ``.parquet`` directory.

    Parameters
    ----------
    path : str or Path
        Ends in ``.csv`` or ``.parquet``.
    columns : mapping, optional
        Column names and types (``int``, ``float``, ``bool``, ``str``); the sweep's
        :data:`~.tasks.COLUMNS` by default. Must include ``task_key``,
        ``task_rows``, ``task_run`` and ``status``.
    """

    def __init__(self, path: str | Path, columns: Mapping[str, str] | None = None) -> None:
        self.path = Path(path)
        self.columns = dict(columns or COLUMNS)
        for need in ("task_key", "task_rows", "task_run", "status"):
            if need not in self.columns:
                raise InputError(f"a result store needs a {need!r} column")
        suffix = self.path.suffix.lower()
        if suffix not in (".csv", ".parquet"):
            raise InputError(f"results path must end in .csv or .parquet, got {self.path}")
        self.format = suffix[1:]

    def __repr__(self) -> str:
        """Show the store's path."""
        return f"ResultStore({str(self.path)!r})"

    # -- writing -----------------------------------------------------------------------
    def check_writable(self) -> None:
        """Raise :class:`InputError` unless rows can be appended here (before any work)."""
        if self.format == "csv":
            check_writable_file(self.path, "results file")
        else:
            check_writable_folder(self.path, "results folder")

    @property
    def sweeps_path(self) -> Path:
        """The file naming the sweeps whose rows are here, next to it (``<name>.sweeps.json``).

        Outside a Parquet folder, which ``pandas.read_parquet`` reads whole.
        """
        return self.path.with_name(self.path.name + ".sweeps.json")

    @property
    def lock_path(self) -> Path:
        """The lock file of the store's one writer (``<name>.lock``, next to it)."""
        return self.path.with_name(self.path.name + ".lock")

    @property
    def environment_path(self) -> Path:
        """The environment of the last run of each sweep (``<name>.environment.json``)."""
        return self.path.with_name(self.path.name + ".environment.json")

    @contextmanager
    def writer(self, label: str, description: Mapping[str, Any],
               environment: Mapping[str, Any] | None = None) -> Iterator[ResultStore]:
        """Hold the store's lock, claim it for the sweep ``label``, and yield the store.

        The check of :meth:`claim` and every append of the sweep happen under one lock
        (:class:`~.store_lock.StoreLock`), so two sweeps run into one store at the same time
        cannot both pass it: the second gets a :class:`~.store_lock.StoreBusyError` naming
        the first.
        """
        with StoreLock(self.lock_path, str(self.path)):
            self.claim(label, description)
            if environment is not None:
                self._record_environment(label, environment)
            yield self

    def _record_environment(self, label: str, environment: Mapping[str, Any]) -> None:
        envs = self.environments()
        envs[label] = json.loads(json.dumps(environment, default=str))
        _write_json(self.environment_path, envs)

    def environments(self) -> dict[str, Any]:
        """Return the environment (date, CPU, versions) of each sweep's last run here, by label."""
        try:
            data = json.loads(self.environment_path.read_text())
        except (OSError, ValueError):
            return {}
        return data if isinstance(data, dict) else {}

    def sweeps(self) -> dict[str, Any]:
        """Return the configurations of the sweeps stored here, by label (empty when unknown)."""
        try:
            data = json.loads(self.sweeps_path.read_text())
        except (OSError, ValueError):
            return {}
        return data if isinstance(data, dict) else {}

    def claim(self, label: str, description: Mapping[str, Any]) -> None:
        """Record that the sweep ``label`` (``description``) writes here, before its first task.

        Rows of different configurations never mix silently: if the store already holds
        rows and names a sweep ``label`` described differently, nothing is written and an
        error names the differences. Sweeps of other labels may share the store (the
        report's several sweeps do). A store without rows starts afresh; one written before
        this record existed is adopted.

        Raises
        ------
        InputError
            If the store holds rows of a sweep of this label with another configuration.
        """
        described = json.loads(json.dumps(description))
        sweeps: dict[str, Any] = {}
        if self._has_rows() and self.sweeps_path.exists():
            try:
                sweeps = json.loads(self.sweeps_path.read_text())
            except (OSError, ValueError) as exc:
                raise InputError(f"{self.sweeps_path} is not readable: {exc}") from None
        before = sweeps.get(label)
        if before == described:
            return
        if before is not None:
            changed = [
                f"{key} {before.get(key)!r} there, {described.get(key)!r} now"
                for key in dict.fromkeys([*before, *described])
                if before.get(key) != described.get(key)
            ]
            raise InputError(
                f"{self.path} holds rows of the sweep {label!r} with another configuration ("
                + "; ".join(changed)
                + f"); write this sweep to another --out, or delete {self.path} and "
                f"{self.sweeps_path} to start it afresh"
            )
        sweeps[label] = described
        _write_json(self.sweeps_path, sweeps)

    def _has_rows(self) -> bool:
        """Whether any row has been written (a CSV past its header, or a Parquet part)."""
        if self.format == "parquet":
            return self.path.is_dir() and any(self.path.glob("part-*.parquet"))
        if not self.path.is_file():
            return False
        with open(self.path, "rb") as fh:
            fh.readline()
            return bool(fh.readline())

    def append(self, rows: Iterable[Mapping[str, Any]]) -> None:
        """Append one task's rows atomically (all rows share one ``task_key``)."""
        rows = list(rows)
        if not rows:
            return
        keys = {row["task_key"] for row in rows}
        if len(keys) != 1:
            raise InputError(f"append one task at a time, got task keys {sorted(keys)}")
        if self.format == "csv":
            self._append_csv(rows)
        else:
            self._append_parquet(rows)

    def _append_csv(self, rows: list[Mapping[str, Any]]) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._repair_csv()
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        fresh = not self.path.exists() or self.path.stat().st_size == 0
        if fresh:
            writer.writerow(self.columns)
        for row in rows:
            writer.writerow([_cell(row.get(name)) for name in self.columns])
        data = buf.getvalue().encode()
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            written = os.write(fd, data)
            while written < len(data):  # a regular file takes it whole; be safe anyway
                written += os.write(fd, data[written:])
            os.fsync(fd)
        finally:
            os.close(fd)

    def _repair_csv(self) -> None:
        """Cut a torn last line (a crash mid-write) so the next append starts clean."""
        if not self.path.exists():
            return
        size = self.path.stat().st_size
        if size == 0:
            return
        with open(self.path, "rb+") as fh:
            fh.seek(size - 1)
            if fh.read(1) == b"\n":
                return
            block = 1 << 16
            pos = size
            while pos > 0:
                start = max(0, pos - block)
                fh.seek(start)
                chunk = fh.read(pos - start)
                cut = chunk.rfind(b"\n")
                if cut >= 0:
                    fh.truncate(start + cut + 1)
                    break
                pos = start
            else:
                fh.truncate(0)
            fh.flush()
            os.fsync(fh.fileno())

    def _append_parquet(self, rows: list[Mapping[str, Any]]) -> None:
        self.path.mkdir(parents=True, exist_ok=True)
        frame = typed_frame(rows, self.columns)
        stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", str(rows[0]["task_key"]))
        run = re.sub(r"[^A-Za-z0-9]+", "", str(rows[0]["task_run"]))
        final = self.path / f"part-{stem}-{run}.parquet"
        tmp = self.path / f".tmp-{stem}-{run}-{os.getpid()}.parquet"
        frame.to_parquet(tmp, index=False)
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, final)

    # -- reading -----------------------------------------------------------------------
    def _raw(self) -> pd.DataFrame:
        if self.format == "csv":
            return self._raw_csv()
        parts = sorted(self.path.glob("part-*.parquet")) if self.path.exists() else []
        if not parts:
            return typed_frame([], self.columns)
        return pd.concat([self._read_part(p) for p in parts], ignore_index=True)

    def _read_part(self, part: Path) -> pd.DataFrame:
        """One part file; a corrupt or foreign one is an error naming it."""
        try:
            frame = pd.read_parquet(part)
        except Exception as exc:  # pyarrow raises its own types for truncated files
            raise InputError(
                f"{part} is not a readable Parquet part ({type(exc).__name__}: {exc}); "
                "move it away (its task is then recomputed on resume)"
            ) from exc
        if list(frame.columns) != list(self.columns):
            raise InputError(
                f"{part} is not a part of this result store (other columns than this version "
                "of gripbench writes); move it out of the folder"
            )
        return frame

    def _raw_csv(self) -> pd.DataFrame:
        if not self.path.exists() or self.path.stat().st_size == 0:
            return typed_frame([], self.columns)
        text = self.path.read_bytes().decode(errors="replace")
        complete = text[: text.rfind("\n") + 1]  # a torn last line is dropped
        reader = csv.reader(io.StringIO(complete))
        header = next(reader, None)
        if header is None:  # torn inside the header: no task was stored; resumable
            return typed_frame([], self.columns)
        if header != list(self.columns):
            raise InputError(
                f"{self.path} has other columns than this version of gripbench writes; "
                "write the sweep to a new file"
            )
        width = len(header)
        numeric = [n for n, kind in self.columns.items() if kind in ("int", "float")]
        good = []
        for rec in reader:
            if len(rec) != width:
                continue
            row = dict(zip(header, rec))
            try:
                int(row["task_rows"])
            except ValueError:
                continue
            for name in numeric:
                value = row[name]
                if value == "" and self.columns[name] == "float":
                    continue
                try:
                    int(value) if self.columns[name] == "int" else float(value)
                except ValueError:
                    raise InputError(
                        f"{self.path} line {reader.line_num}: column {name!r} holds "
                        f"{value!r}, not a number (task {row['task_key']!r}); fix or delete "
                        "that task's lines and run again to recompute it"
                    ) from None
            good.append(row)
        return typed_frame(good, self.columns)

    def _complete(self, raw: pd.DataFrame) -> pd.DataFrame:
        """Rows of the last complete attempt of each task."""
        if raw.empty:
            return raw
        counts = raw.groupby(["task_key", "task_run"], sort=False)["task_rows"].agg(
            ["size", "first"]
        )
        whole = counts[counts["size"] == counts["first"]].reset_index()
        # the last complete attempt of each task in file order
        last = whole.drop_duplicates("task_key", keep="last")[["task_key", "task_run"]]
        return raw.merge(last, on=["task_key", "task_run"], how="inner")

    def read(self) -> pd.DataFrame:
        """All complete tasks' rows (the last complete attempt of each task)."""
        return self._complete(self._raw()).reset_index(drop=True)

    def why_empty(self) -> str:
        """Say why :meth:`read` holds no rows: nothing stored, or tasks cut short (which)."""
        raw = self._raw()
        torn = self.format == "csv" and self._torn_tail()
        if raw.empty and not torn:
            return "holds no result rows"
        counts = raw.groupby("task_key", sort=False).agg(rows=("task_rows", "size"),
                                                         expected=("task_rows", "max"))
        parts = [f"task {key!r} was cut short after {row.rows} of its {row.expected} rows"
                 for key, row in counts.iterrows()]
        if torn:
            parts.append("the last line is torn (a write stopped mid-line)")
        return ("holds no complete task: " + "; ".join(parts) + ". A sweep stopped "
                "mid-write? Run the same sweep into it again to recompute the task")

    def _torn_tail(self) -> bool:
        """Whether the CSV's last line lacks its newline (a write stopped mid-line)."""
        if not self.path.is_file() or self.path.stat().st_size == 0:
            return False
        with open(self.path, "rb") as fh:
            fh.seek(-1, os.SEEK_END)
            return fh.read(1) != b"\n"

    def done_keys(self, include_failed: bool = False) -> set[str]:
        """Keys of the tasks stored whole.

        Those that failed (status ``error``) only with ``include_failed``, so that a
        resumed sweep tries them again.
        """
        rows = self._complete(self._raw())
        if rows.empty:
            return set()
        if include_failed:
            return set(rows["task_key"])
        failed = rows.loc[rows["status"] == "error", "task_key"]
        return set(rows["task_key"]) - set(failed)


def writing(store: ResultStore | None, label: str,
            description: Mapping[str, Any]) -> AbstractContextManager[Any]:
    """Hold ``store``'s writer lock and claim it for a sweep (nothing without a store).

    The environment (:func:`~.environment.environment`) is recorded beside the rows.
    """
    if store is None:
        return nullcontext()
    from gripbench.harness.environment import environment

    return store.writer(label, description, environment())
