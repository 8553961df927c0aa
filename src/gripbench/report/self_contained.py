"""A rendered report folder stands alone: its manifest, its tables, where it came from.

``report --from DIR --out DIR2`` copies DIR's manifest, every stored table of its studies
and the sweeps' results table (with its configuration and environment files) beside the
report, so that every link of the report resolves and DIR2 can be rendered again or
compared (``gripbench compare DIR DIR2``). ``report --from results.csv`` writes a manifest
holding the sweep's configuration and the environment it ran in (recorded by ``bench``).
Either way the manifest's ``rendered_from`` names the source, which is how a later render
tells its own report (replaced freely) from another's (:mod:`.publish`).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

from gripbench.harness.store import ResultStore
from gripbench.report.sources import RESULTS_TABLE, load_manifest, study_table_files
from gripbench.report.study import MANIFEST

__all__ = ["owns", "record_source", "rendered_from"]


def _sidecars(table: Path) -> list[Path]:
    store = ResultStore(table)
    return [p for p in (store.sweeps_path, store.environment_path) if p.exists()]


def rendered_from(out: Path) -> str | None:
    """Return what the report in ``out`` was rendered from (None when unknown)."""
    path = out / MANIFEST
    if not path.exists():
        return None
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict):
        return None
    if isinstance(data.get("rendered_from"), str):
        return data["rendered_from"]
    return f"the studies stored in {out}" if data.get("studies") else None


def owns(out: Path, source: Path) -> bool:
    """Whether ``out`` holds ``source``'s own report (rendered in place or from it before)."""
    if out.resolve() == source.resolve():
        return True
    return rendered_from(out) == str(source.resolve())


def _copy(path: Path, stage: Path) -> None:
    if path.is_dir():
        shutil.copytree(path, stage / path.name)
    else:
        shutil.copy2(path, stage / path.name)


def record_source(source: Path, out: Path, stage: Path, manifest: dict[str, Any],
                  table: bool) -> tuple[dict[str, Any], list[Path]]:
    """Stage the manifest (and a folder's tables) beside the report; return it and the inputs.

    Returns
    -------
    manifest : dict
        What the report's header shows (environment, studies).
    inputs : list of Path
        Every file or folder the report read, never to be overwritten.
    """
    if table:
        store = ResultStore(source)
        envs = store.environments()
        latest: dict[str, Any] = max(envs.values(), key=lambda e: str(e.get("date", "")),
                                     default={})
        recorded = {"rendered_from": str(source.resolve()), "results": str(source.resolve()),
                    "environment": latest, "environments": envs, "sweeps": store.sweeps(),
                    "studies": {}}
        (stage / MANIFEST).write_text(json.dumps(recorded, indent=2, default=str) + "\n")
        return recorded, [source, *_sidecars(source)]
    manifest = load_manifest(source)
    names = [t for entry in manifest["studies"].values() for t in entry.get("tables", [])]
    tables = [p for p in study_table_files(source, names)
              if p.stem != RESULTS_TABLE or p.suffix == ".tex"]
    results = [p for p in (source / f"{RESULTS_TABLE}.csv", source / f"{RESULTS_TABLE}.parquet")
               if p.exists()]
    inputs = [source / MANIFEST, *tables, *results,
              *(s for r in results for s in _sidecars(r))]
    if out.resolve() != source.resolve():
        copied = {**manifest, "rendered_from": str(source.resolve())}
        (stage / MANIFEST).write_text(json.dumps(copied, indent=2, sort_keys=True,
                                                 default=str) + "\n")
        for path in inputs[1:]:
            _copy(path, stage)
    return manifest, inputs
