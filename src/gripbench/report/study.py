"""Studies write tables; the report renders them. The pattern every study follows.

A :class:`Study` has a ``name``, a ``config(quick) -> dict`` (JSON-able settings), a
``run(config, out) -> dict[str, DataFrame]`` that does the experiments and returns its
tables, and a ``render(tables, ctx) -> str | None`` that turns the stored tables into a
Markdown section (None: nothing to show). ``run`` is given as ``"module:function"`` and
imported only when the study runs, so rendering never imports a solver package.

:func:`run_studies` runs each registered study into an output folder (:func:`run_study`
one of them, with a configuration of its own: what the commands that run one study use),
writes each table with :func:`write_table` (CSV, LaTeX beside it, Parquet for large
tables) and records the study's configuration, wall time and tables in ``manifest.json``.
A study whose configuration matches the manifest is kept (resumed); one whose
configuration differs is refused with a clear message, never overwritten silently
(``fresh=True`` replaces it).

Adding a study::

    from gripbench.report.study import Study, register_study

    register_study(Study(
        name="quality",
        title="Grasp quality",
        config=lambda quick: {"J": [4, 8] if quick else [4, 8, 16]},
        run="gripbench.studies.quality:run",          # run(config, out) -> {"quality": df}
        render=render_quality,                      # render(tables, ctx) -> Markdown
    ))

See ``docs/report.md``.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import importlib.util
import json
import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from gripbench.errors import GripbenchError
from gripbench.harness.environment import PACKAGES, environment
from gripbench.harness.tables import read_table, write_table
from gripbench.report.headings import anchor

__all__ = [
    "MANIFEST",
    "PACKAGES",
    "RenderContext",
    "Study",
    "StudyConflictError",
    "environment",
    "read_manifest",
    "read_tables",
    "register_study",
    "run_studies",
    "run_study",
    "studies",
    "write_table",
]

MANIFEST = "manifest.json"
"""The output folder's manifest: environment, and per study its config, wall time, tables."""


class StudyConflictError(GripbenchError):
    """An output folder holds a study run with another configuration."""


@dataclass
class RenderContext:
    """What a section's ``render`` gets besides its tables.

    Attributes
    ----------
    out : Path
        Where the report and its plots are written.
    source : Path
        The folder the tables were read from.
    manifest : dict
        The source folder's manifest.
    figures : list of Path
        Plots written so far (:meth:`save` appends).
    appendix : list of (str, str)
        Long tables kept for the report's appendix, as (heading, Markdown)
        (:meth:`to_appendix` appends).
    formats : tuple of str
        File formats of every plot (:meth:`save`): ``png`` (shown in the report) and
        any of ``pdf``, ``svg`` beside it.
    """

    out: Path
    source: Path
    manifest: dict[str, Any]
    figures: list[Path] = field(default_factory=list)
    appendix: list[tuple[str, str]] = field(default_factory=list)
    formats: tuple[str, ...] = ("png",)

    def save(self, fig: Any, name: str) -> str | None:
        """Save a matplotlib figure as ``<out>/<name>``; return its Markdown image line."""
        if fig is None:
            return None
        from gripbench.harness.plots import save_figure

        paths = save_figure(fig, self.out / name, self.formats)
        self.figures += paths
        return f"![{name}]({name})"

    def to_appendix(self, heading: str, text: str) -> str:
        """Keep a long table (Markdown) for the appendix; return the line that links to it."""
        self.appendix.append((heading, text))
        return f"Full table in the appendix: [{heading}]({anchor(heading)})."

    def table(self, frame: pd.DataFrame, name: str) -> str:
        """Write a derived table beside the report (CSV + LaTeX); return a Markdown link."""
        write_table(self.out, name, frame)
        return f"[{name}.csv]({name}.csv)"


@dataclass(frozen=True)
class Study:
    """A study: what it runs, with which settings, and how its section renders.

    Attributes
    ----------
    name : str
        Key in the manifest (and prefix of nothing: tables carry their own names).
    title : str
        Shown in the progress output.
    config : callable
        ``config(quick: bool) -> dict`` of JSON-able settings; equal configs resume.
    run : str
        ``"module:function"``; ``function(config, out) -> dict[str, DataFrame]``.
    render : callable
        ``render(tables, ctx) -> str | None`` from the stored tables alone (no solver).
    order : int
        Position of the section in the report (smaller first).
    in_report : bool
        Whether a whole report runs it (False: only when named, ``report --only NAME`` or
        its own command).
    """

    name: str
    title: str
    config: Callable[[bool], dict[str, Any]]
    run: str
    render: Callable[[dict[str, pd.DataFrame], RenderContext], str | None]
    order: int = 100
    in_report: bool = True

    def runner(self) -> Callable[[dict[str, Any], Path], Mapping[str, pd.DataFrame]]:
        """Import the run function now and return it."""
        module, _, func = self.run.partition(":")
        return getattr(importlib.import_module(module), func)


_STUDIES: dict[str, Study] = {}


def register_study(study: Study, replace: bool = False) -> Study:
    """Add a study to the report (``replace=True`` to redefine a registered name)."""
    if study.name in _STUDIES and not replace:
        raise GripbenchError(f"a study named {study.name!r} is already registered")
    _STUDIES[study.name] = study
    return study


def studies() -> list[Study]:
    """Return the registered studies, in report order."""
    return sorted(_STUDIES.values(), key=lambda s: (s.order, s.name))


# -- manifest ------------------------------------------------------------------------------
def read_manifest(folder: str | Path) -> dict[str, Any]:
    """Read the folder's manifest (an empty one when there is none)."""
    path = Path(folder) / MANIFEST
    if not path.exists():
        return {"studies": {}}
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise GripbenchError(f"{path} is not valid JSON: {exc}") from exc
    data.setdefault("studies", {})
    return data


def _write_manifest(folder: Path, data: dict[str, Any]) -> None:
    tmp = folder / (MANIFEST + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, sort_keys=True, default=str) + "\n")
    tmp.replace(folder / MANIFEST)


# -- tables --------------------------------------------------------------------------------
def read_tables(folder: str | Path, study: str, manifest: dict[str, Any] | None = None
                ) -> dict[str, pd.DataFrame] | None:
    """Read the stored tables of one study, or None when the study was not run there."""
    manifest = read_manifest(folder) if manifest is None else manifest
    entry = manifest["studies"].get(study)
    if entry is None:
        return None
    return {name: read_table(folder, name) for name in entry.get("tables", [])}


# -- running -------------------------------------------------------------------------------
def _same(a: Any, b: Any) -> bool:
    return json.dumps(a, sort_keys=True, default=str) == json.dumps(b, sort_keys=True,
                                                                   default=str)


def _check(folder: Path, study: Study, config: dict[str, Any], entry: dict[str, Any] | None,
           fresh: bool) -> bool:
    """Tell whether the stored study can be kept as it is."""
    if fresh:
        return False
    if entry is None:
        if not (folder / MANIFEST).exists() and any(folder.glob("*.csv")):
            raise StudyConflictError(
                f"{folder} holds tables that no gripbench report wrote (no {MANIFEST}); "
                "gripbench does not overwrite stored results: choose another --out folder, "
                "render them with --from, or pass --fresh to replace them."
            )
        return False
    if not _same(entry.get("config"), config):
        raise StudyConflictError(
            f"{folder} holds the study {study.name!r} run with another configuration "
            f"({json.dumps(entry.get('config'), sort_keys=True)}), not "
            f"({json.dumps(config, sort_keys=True)}); gripbench does not overwrite stored "
            "results: choose another --out folder, or pass --fresh to replace them."
        )
    return entry.get("complete", False) and all(
        (folder / f"{t}.csv").exists() or (folder / f"{t}.parquet").exists()
        for t in entry.get("tables", []))


def _run_one(folder: Path, study: Study, config: dict[str, Any], manifest: dict[str, Any],
             progress: Callable[[str], None] | None) -> dict[str, pd.DataFrame | None]:
    """Run one study into ``folder``: its tables written, its manifest entry recorded."""
    manifest["studies"][study.name] = {"config": config, "complete": False, "tables": []}
    _write_manifest(folder, manifest)
    start, cpu = time.perf_counter(), time.process_time()
    tables = dict(study.runner()(config, folder))
    for name, frame in tables.items():
        if frame is not None:  # None: a table the study stored itself (results.csv)
            write_table(folder, name, frame)
    seconds = time.perf_counter() - start
    manifest["studies"][study.name] = {
        "title": study.title, "config": config, "complete": True,
        "tables": sorted(tables), "wall_time_s": round(seconds, 3),
        "cpu_time_s": round(time.process_time() - cpu, 3),
    }
    _write_manifest(folder, manifest)
    if progress:
        progress(f"{study.name}: {len(tables)} tables in {seconds:.1f} s "
                 f"({manifest['studies'][study.name]['cpu_time_s']:.1f} s CPU)")
    return tables


def _study(name: str) -> Study:
    known = {s.name: s for s in studies()}
    if name not in known:
        raise GripbenchError(f"no study named {name!r}; the studies: {', '.join(known)}")
    return known[name]


def run_study(
    name: str,
    out: str | Path,
    config: dict[str, Any],
    *,
    fresh: bool = False,
    progress: Callable[[str], None] | None = None,
) -> dict[str, pd.DataFrame]:
    """Run one registered study with ``config`` into ``out``, as the report runs it.

    The one way a command stores a study's tables (``gripbench speed --out``,
    ``gripbench matrix``, ``gripbench flask``, ``gripbench batch-speed --out``): each table
    by :func:`write_table` (CSV, LaTeX beside it, Parquet for large tables), the study's
    configuration, times and tables in ``manifest.json``, so that ``gripbench report --from
    out`` renders it and ``gripbench compare`` reads it. A study stored there with the same
    configuration is kept and its tables read back; with another configuration it is
    refused (:class:`StudyConflictError`) unless ``fresh``.

    Returns
    -------
    dict of str to DataFrame
        The study's tables (read back from ``out`` when kept).
    """
    study = _study(name)
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    manifest = read_manifest(folder)
    if _check(folder, study, config, manifest["studies"].get(name), fresh):
        if progress:
            progress(f"{name}: kept (same configuration in {folder})")
        return read_tables(folder, name, manifest) or {}
    manifest["environment"] = environment()
    manifest.setdefault("quick", False)
    tables = _run_one(folder, study, config, manifest, progress)
    sys.stdout.flush()
    return {k: v if v is not None else read_table(folder, k) for k, v in tables.items()}


def run_studies(
    out: str | Path,
    *,
    quick: bool = False,
    fresh: bool = False,
    only: list[str] | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Run every registered study (or ``only`` those) into ``out``; return the manifest.

    A study stored with the same configuration is kept; with another configuration it is
    refused (:class:`StudyConflictError`) unless ``fresh``. ``progress(line)`` is called
    with one line per finished study.
    """
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    manifest = read_manifest(folder)
    chosen = [s for s in studies() if (s.in_report if only is None else s.name in only)]
    configs = {s.name: s.config(quick) for s in chosen}
    kept = {s.name: _check(folder, s, configs[s.name], manifest["studies"].get(s.name),
                           fresh) for s in chosen}  # refuse before running anything
    manifest["environment"] = environment()
    manifest["quick"] = quick
    for study in chosen:
        if kept[study.name]:
            if progress:
                progress(f"{study.name}: kept (same configuration in {folder})")
            continue
        _run_one(folder, study, configs[study.name], manifest, progress)
    _write_manifest(folder, manifest)
    sys.stdout.flush()
    return manifest
