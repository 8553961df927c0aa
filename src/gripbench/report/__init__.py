"""The benchmark report: studies write tables, the report renders them.

* :func:`write_report` (``gripbench report --out DIR``, ``make report``) runs every
  registered study into ``DIR`` (:func:`~.study.run_studies`: tables as CSV + LaTeX,
  ``manifest.json``) and then renders ``DIR/report.md`` from those tables.
* :func:`render_report` (``gripbench report --from DIR --out DIR2``) renders
  ``report.md`` and every plot from a folder's stored tables alone, in seconds and without
  importing any solver package; given a results table (``--from results.csv``, the
  output of any ``gripbench bench``) it renders a report of that sweep.

A study is a :class:`~.study.Study` (name, ``config(quick)``, ``run(config, out) ->
tables``, ``render(tables, ctx) -> Markdown``) added with :func:`~.study.register_study`;
the built-in ones are in :mod:`.builtin`. See ``docs/report.md``.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import pandas as pd

from ..errors import GripbenchError
from ..markdown import markdown_table, title
from . import builtin as _builtin  # noqa: F401 (registers the built-in studies)
from .findings import findings, findings_markdown, findings_table
from .progress import announce, set_progress
from .publish import publish, staging
from .self_contained import owns, record_source, rendered_from
from .sources import (
    checked,
    is_results_table,
    load_manifest,
    load_tables,
    read_results,
    study_table_files,
)
from .study import (
    MANIFEST,
    RenderContext,
    Study,
    StudyConflictError,
    register_study,
    run_studies,
    studies,
    write_table,
)
from .sweep_sections import (
    section_disagreements,
    section_errors,
    section_status,
    section_timing,
)

__all__ = [
    "MANIFEST",
    "RenderContext",
    "Study",
    "StudyConflictError",
    "register_study",
    "render_report",
    "run_studies",
    "studies",
    "write_report",
    "write_table",
]


def _compact(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(", ", ": "))


def _what_ran(name: str, config: Any) -> list[str]:
    """One line per study (one per sweep for the sweeps) saying what it ran."""
    if name == "sweeps" and isinstance(config, dict) and "sweeps" in config:
        lines = []
        for sw in config["sweeps"]:
            scen = "; ".join(f"{s.get('name')} " + _compact(
                {k: v for k, v in s.items() if k != "name"}) for s in sw.get("scenarios", []))
            lines.append(f"- `sweeps` / `{sw.get('label')}`: {scen}; models "
                         f"{sw.get('models') or 'all'}; J {sw.get('J')}; K {sw.get('K')}; "
                         f"methods {', '.join(sw.get('methods', []))}; modes "
                         f"{', '.join(sw.get('modes', []))}"
                         + ("" if sw.get("timing", True) else " (accuracy only, not timed)"))
        return lines
    return [f"- `{name}`: {_compact(config)}"]


def _header(manifest: dict[str, Any], seconds: float, source: str) -> str:
    env = manifest.get("environment", {})
    info = {k: env.get(k) for k in ("date", "cpu", "platform", "python", "git_commit")}
    info.update(env.get("versions", {}))
    head = pd.DataFrame({"": list(info), "value": ["not recorded" if v is None else str(v)
                                                   for v in info.values()]})
    runs, ran = [], []
    for name, entry in manifest.get("studies", {}).items():
        runs.append({"study": name, "wall_time_s": entry.get("wall_time_s"),
                     "cpu_time_s": entry.get("cpu_time_s")})
        ran += _what_ran(name, entry.get("config"))
    parts = ["# gripbench benchmark report" + (" (quick)" if manifest.get("quick") else ""),
             "", f"Rendered in {seconds:.1f} s from the stored tables of {source} "
             f"([{MANIFEST}]({MANIFEST}) holds the full configuration).", "",
             title("Environment"), markdown_table(head)]
    if runs:
        total = pd.DataFrame(runs)
        parts += ["", title("Studies: wall time and CPU time (s) of each run"),
                  markdown_table(total, ".1f"), "", "What each study ran (its configuration):",
                  "", *ran]
    return "\n".join(parts)


def _render_folder(source: Path, out: Path) -> tuple[str, RenderContext]:
    manifest = load_manifest(source)
    if not manifest["studies"]:
        raise GripbenchError(f"{source} has no {MANIFEST} with studies: run "
                             "`gripbench report --out DIR` first, or give --from a results "
                             "table")
    ctx = RenderContext(out, source, manifest)
    known = {s.name: s for s in studies()}
    all_tables: dict[str, dict[str, pd.DataFrame]] = {}
    body, skipped = [], []
    for name, entry in manifest["studies"].items():
        if not entry.get("complete"):
            skipped.append(f"{name} (incomplete)")
            continue
        all_tables[name] = load_tables(source, name, entry)
    for study in studies():
        if study.name in all_tables:
            tables = all_tables[study.name]
            files = study_table_files(source, list(tables))
            text = checked(f"the study {study.name!r}", files, tables,
                           lambda s=study, t=tables: s.render(t, ctx))  # type: ignore[misc]
            if text:
                body.append(text)
    skipped += [n for n in all_tables if n not in known]
    found = checked("the findings", [source / MANIFEST], {}, lambda: findings(all_tables))
    write_table(out, "findings", findings_table(found))
    text = findings_markdown(found) + "\n\n" + "\n\n".join(body)
    if skipped:
        text += "\n\nNot rendered (no study of that name is registered, or it did not " \
                f"finish): {', '.join(skipped)}."
    for f in found:
        announce(f"finding: {f.claim} {f.measured}".replace("**", ""))
    return text, ctx


def _render_results(source: Path, out: Path) -> tuple[str, RenderContext]:
    rows = read_results(source)
    manifest = {"studies": {"bench": {"config": {"results": str(source.name)}}}}
    ctx = RenderContext(out, source.parent, manifest)
    parts: list[str | None] = [f"## The sweep in {source.name}", "",
             f"{len(rows)} rows: scenarios {', '.join(sorted(rows['scenario'].unique()))}; "
             f"methods {', '.join(sorted(rows['method'].unique()))}; modes "
             f"{', '.join(sorted(rows['mode'].astype(str).unique()))}."]
    for scenario in sorted(rows["scenario"].unique()):
        parts.append(section_errors(rows, ctx, scenario, f"Linearization error: {scenario}"))
    parts += [section_disagreements(rows, ctx), section_timing(rows, ctx),
              section_status(rows, ctx)]
    return "\n\n".join(p for p in parts if p), ctx


def render_report(source: str | Path, out: str | Path | None = None, *,
                  force: bool = False) -> Path:
    """Render ``report.md`` and its plots from stored tables (no solver is imported).

    Parameters
    ----------
    source : path
        A folder written by :func:`write_report` (with ``manifest.json``), or a results
        table (``.csv`` / ``.parquet``) of any ``gripbench bench``.
    out : path, optional
        Output folder (default: the source folder, or the table's folder). Rendered from a
        folder into another, it receives the source's manifest and tables too, so that it
        stands alone (``gripbench compare`` and ``report --from`` read it).
    force : bool
        Replace the files of another report in ``out`` (by default that is refused, with
        the list of what would be replaced). An input of the report is never overwritten.

    Returns
    -------
    Path
        The report file.
    """
    start = time.perf_counter()
    source = Path(source)
    if not source.exists():
        raise GripbenchError(f"{source} does not exist")
    table = is_results_table(source)
    out = Path(out) if out is not None else (source.parent if table else source)
    import matplotlib

    with staging(out) as stage:
        # titles at a fixed height: matplotlib then skips measuring every axis for them
        with matplotlib.rc_context({"axes.titley": 1.0}):
            if table:
                body, ctx = _render_results(source, stage)
            else:
                body, ctx = _render_folder(source, stage)
        manifest, inputs = record_source(source, out, stage, ctx.manifest, table)
        seconds = time.perf_counter() - start
        (stage / "report.md").write_text(_header(manifest, seconds, source.name) + "\n\n"
                                         + body + "\n")
        publish(stage, out, inputs=inputs, own=owns(out, source), force=force, source=source,
                previous=rendered_from(out))
    report = out / "report.md"
    announce(f"report: {report} ({len(ctx.figures)} plots, rendered in {seconds:.1f} s)")
    return report


def write_report(
    out: str | Path = "reports",
    *,
    quick: bool = False,
    fresh: bool = False,
    progress: bool | None = None,
    only: list[str] | None = None,
) -> Path:
    """Run the registered studies into ``out`` and render ``out/report.md`` from them.

    Parameters
    ----------
    out : path
        Output folder (created). Studies stored there with the same configuration are
        kept (resume); with another configuration they are refused unless ``fresh``.
    quick : bool
        Small settings (seconds), for tests and CI.
    fresh : bool
        Replace the studies stored in ``out``.
    progress : bool, optional
        Progress bars (by default when stderr is a terminal); one line per finished study
        is printed either way.
    only : list of str, optional
        Run only these studies (the report renders whatever ``out`` holds).

    Returns
    -------
    Path
        The report file.
    """
    set_progress(progress)
    if fresh and (only is None or "sweeps" in only):
        results = Path(out) / "results.csv"
        if results.exists():
            results.unlink()  # asked for explicitly: the sweeps start again
    run_studies(out, quick=quick, fresh=fresh, only=only, progress=announce)
    return render_report(out, out)
