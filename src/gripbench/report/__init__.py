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

import time
from pathlib import Path

import pandas as pd

from gripbench.errors import GripbenchError
from gripbench.harness.plots import parse_formats
from gripbench.harness.progress import announce, set_progress
from gripbench.report import builtin as _builtin  # noqa: F401 (registers the built-in studies)
from gripbench.report.findings import findings, findings_markdown, findings_table
from gripbench.report.front import appendix, assumptions, environment_section, opening
from gripbench.report.publish import publish, staging
from gripbench.report.sections.sweep import (
    section_disagreements,
    section_errors,
    section_status,
    section_timing,
)
from gripbench.report.self_contained import owns, record_source, rendered_from
from gripbench.report.sources import (
    checked,
    is_results_table,
    load_manifest,
    load_tables,
    read_results,
    study_table_files,
)
from gripbench.report.study import (
    MANIFEST,
    RenderContext,
    Study,
    StudyConflictError,
    register_study,
    run_studies,
    studies,
    write_table,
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


def _render_folder(source: Path, ctx: RenderContext) -> list[str]:
    """Render a report folder's studies: Findings, assumptions, environment, sections."""
    manifest = ctx.manifest
    if not manifest["studies"]:
        raise GripbenchError(f"{source} has no {MANIFEST} with studies: run "
                             "`gripbench report --out DIR` first, or give --from a results "
                             "table")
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
    write_table(ctx.out, "findings", findings_table(found))
    if skipped:
        body.append("Not rendered (no study of that name is registered, or it did not "
                    f"finish): {', '.join(skipped)}.")
    for f in found:
        announce(f"finding: {f.claim} {f.measured}".replace("**", ""))
    return [findings_markdown(found), assumptions(manifest), environment_section(manifest),
            *body]


def _render_results(source: Path, ctx: RenderContext) -> list[str]:
    """Render the sections of one results table (any ``gripbench bench``)."""
    rows = read_results(source)
    parts: list[str | None] = [f"## The sweep in {source.name}", "",
             f"{len(rows)} rows: scenarios {', '.join(sorted(rows['scenario'].unique()))}; "
             f"methods {', '.join(sorted(rows['method'].unique()))}; modes "
             f"{', '.join(sorted(rows['mode'].astype(str).unique()))}."]
    for scenario in sorted(rows["scenario"].unique()):
        parts.append(section_errors(rows, ctx, scenario, f"Linearization error: {scenario}"))
    parts += [section_disagreements(rows, ctx), section_timing(rows, ctx),
              section_status(rows, ctx)]
    head = "\n".join(p for p in parts[:3] if p is not None)
    return [head, *(p for p in parts[3:] if p)]


def render_report(source: str | Path, out: str | Path | None = None,
                  formats: str | tuple[str, ...] | None = None, *,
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
    formats : str or tuple of str, optional
        Plot formats, e.g. ``"png,pdf"`` (:func:`gripbench.harness.plots.parse_formats`):
        PNG only at screen resolution by default, every listed format at 300 dpi otherwise.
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
    try:
        plot_formats = parse_formats(formats) if not isinstance(formats, tuple) else formats
    except ValueError as exc:
        raise GripbenchError(str(exc)) from exc
    table = is_results_table(source)
    out = Path(out) if out is not None else (source.parent if table else source)
    import matplotlib

    with staging(out) as stage:
        if table:
            ctx = RenderContext(stage, source.parent, {
                "studies": {"bench": {"config": {"results": str(source.name)}}}},
                formats=plot_formats)
        else:
            ctx = RenderContext(stage, source, load_manifest(source), formats=plot_formats)
        # titles at a fixed height: matplotlib then skips measuring every axis for them
        with matplotlib.rc_context({"axes.titley": 1.0}):
            parts = _render_results(source, ctx) if table else _render_folder(source, ctx)
        manifest, inputs = record_source(source, out, stage, ctx.manifest, table)
        if table:  # the sweep's own environment, as the bench that wrote it recorded it
            parts.insert(1, environment_section(manifest))
        seconds = time.perf_counter() - start
        head = opening(manifest, seconds, source.name, ctx.figures, bool(ctx.appendix),
                       has_findings=not table)
        text = "\n\n".join([head, *parts, appendix(ctx.appendix)]).rstrip()
        (stage / "report.md").write_text(text + "\n")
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
    formats: str | tuple[str, ...] | None = None,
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
    formats : str or tuple of str, optional
        Plot formats (see :func:`render_report`).

    Returns
    -------
    Path
        The report file.
    """
    try:
        plot_formats = parse_formats(formats) if not isinstance(formats, tuple) else formats
    except ValueError as exc:  # before any study runs
        raise GripbenchError(str(exc)) from exc
    set_progress(progress)
    if fresh and (only is None or "sweeps" in only):
        results = Path(out) / "results.csv"
        if results.exists():
            results.unlink()  # asked for explicitly: the sweeps start again
    run_studies(out, quick=quick, fresh=fresh, only=only, progress=announce)
    return render_report(out, out, plot_formats)
