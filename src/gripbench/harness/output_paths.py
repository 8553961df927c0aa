"""Output locations checked before any work starts: a folder or a file gripbench can write.

A command that computes for minutes and only then finds that ``--out`` cannot be written
loses its work; the commands call these first.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from gripbench.errors import InputError

__all__ = [
    "check_not_an_input",
    "check_writable_file",
    "check_writable_folder",
    "sweep_inputs",
    "writes_over",
]


def check_writable_folder(path: str | Path, what: str = "output folder") -> Path:
    """Create ``path`` (with its parents) if needed and check that files can be made in it.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    InputError
        If ``path`` is a file, cannot be created, or a file cannot be created in it.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise InputError(f"the {what} {path} is a file, not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as exc:
        raise InputError(f"cannot write to the {what} {path}: {exc.strerror or exc}") from None
    return path


def check_writable_file(path: str | Path, what: str = "output file") -> Path:
    """Check that ``path`` can be appended to (its folder is created if needed).

    An existing file is opened for appending (and left as it is); a missing one is not
    created.

    Raises
    ------
    InputError
        If the file's folder cannot be written, or the file cannot be appended to.
    """
    path = Path(path)
    if path.is_dir():
        raise InputError(f"the {what} {path} is a folder")
    check_writable_folder(path.parent, f"folder of the {what}")
    if path.exists():
        try:
            os.close(os.open(path, os.O_WRONLY | os.O_APPEND))
        except OSError as exc:
            raise InputError(f"cannot write to the {what} {path}: {exc.strerror}") from None
    return path


def writes_over(target: str | Path, inputs: Iterable[str | Path]) -> Path | None:
    """Return the input that writing ``target`` would overwrite (a file, or one in a folder)."""
    real = Path(target).resolve()
    for path in inputs:
        src = Path(path).resolve()
        if real == src or src in real.parents:
            return Path(path)
    return None


def check_not_an_input(out: str | Path, inputs: Iterable[str | Path], what: str) -> None:
    """Raise :class:`InputError` when writing ``out`` would overwrite one of ``inputs``.

    No gripbench command writes over a file it reads.
    """
    hit = writes_over(out, inputs)
    if hit is not None:
        raise InputError(f"--out {out} is {hit}, which {what} reads; write to another file")


def sweep_inputs(config: Any) -> list[Path]:
    """Return the files a sweep reads: its plugin files, its scenarios' grasps and wrenches."""
    inputs = [Path(p) for p in config.plugins if str(p).endswith(".py")]
    for spec in config.scenarios:
        inputs += [Path(v) for v in spec.kwargs().values()
                   if isinstance(v, (str, Path)) and Path(v).is_file()]
    return inputs
