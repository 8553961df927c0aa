"""Output locations checked before any work starts: a folder or a file gripbench can write.

A command that computes for minutes and only then finds that ``--out`` cannot be written
loses its work; the commands call these first.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from .errors import InputError

__all__ = ["check_writable_file", "check_writable_folder"]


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
