"""Where a rendered report lands: staged first, then moved in only if nothing is lost.

:func:`render_report <gripbench.report.render_report>` writes ``report.md``, its plots and
derived tables into a hidden staging folder inside ``--out``; :func:`publish` then moves
them into place, but

* never over a file the report reads (its results table, its manifest, a stored table):
  no command writes over its input, ``--force`` or not;
* over files of another report (another source's ``report.md``, manifest and tables) only
  with ``force``: the error lists what would be replaced.

A folder's own report (rendered in place, or from the same source as last time, which the
manifest's ``rendered_from`` records) is replaced freely.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

from gripbench.errors import InputError
from gripbench.harness.output_paths import writes_over

__all__ = ["publish", "staging"]


@contextmanager
def staging(out: Path) -> Iterator[Path]:
    """Yield a fresh hidden folder inside ``out`` (created), removed afterwards."""
    out.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=".gripbench-render-", dir=out))
    try:
        yield stage
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def _files(stage: Path) -> list[Path]:
    return sorted(p.relative_to(stage) for p in stage.rglob("*") if p.is_file())


def publish(stage: Path, out: Path, *, inputs: Iterable[Path], own: bool, force: bool,
            source: Path, previous: str | None) -> None:
    """Move the staged files into ``out``, refusing to overwrite what must not be.

    Parameters
    ----------
    stage, out : Path
        The staging folder (from :func:`staging`) and the report folder.
    inputs : paths
        Files and folders the report read: never overwritten.
    own : bool
        ``out`` holds this source's own report (replaced freely).
    force : bool
        Replace another report's files.
    source : Path
        What the report was rendered from (for the messages).
    previous : str or None
        What ``out``'s report was rendered from, when known (for the messages).

    Raises
    ------
    InputError
        If a staged file would overwrite an input, or, without ``force``, another report.
    """
    inputs = list(inputs)
    names = _files(stage)
    for rel in names:
        hit = writes_over(out / rel, inputs)
        if hit is not None:
            raise InputError(
                f"rendering {source} into {out} would write {rel} over {hit}, which the report "
                "reads; choose another --out"
            )
    replaced = [str(rel) for rel in names if (out / rel).exists()]
    if replaced and not own and not force:
        shown = ", ".join(replaced[:8]) + (f" and {len(replaced) - 8} more"
                                           if len(replaced) > 8 else "")
        whose = f"a report rendered from {previous}" if previous else "files of another run"
        raise InputError(
            f"{out} holds {whose}; rendering {source} there would replace {shown}. Choose "
            "another --out (an empty or new folder), or pass --force to replace them"
        )
    for rel in names:
        target = out / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        if target.is_dir() and not target.is_symlink():
            shutil.rmtree(target)
        os.replace(stage / rel, target)
