"""Progress output of the studies: a labelled bar per study on a terminal, else one line each.

:func:`set_progress` is called once by the command line (``--no-progress``); studies ask
:func:`progress_enabled` (what the sweep's own bar takes) and open :func:`bar` for their
steps; :func:`announce` prints the line of a finished study (above a running bar).
"""

from __future__ import annotations

import sys
from typing import Any

__all__ = ["announce", "bar", "progress_enabled", "set_progress"]

_ENABLED: bool | None = None


def set_progress(enabled: bool | None) -> None:
    """Turn bars on (True), off (False) or on when stderr is a terminal (None)."""
    global _ENABLED
    _ENABLED = enabled


def progress_enabled() -> bool:
    """Whether bars are drawn now."""
    return sys.stderr.isatty() if _ENABLED is None else bool(_ENABLED)


def bar(total: int, label: str, unit: str = "step") -> Any:
    """Make a tqdm bar labelled ``label`` (disabled when bars are off).

    A disabled bar is the console one: ``tqdm.auto`` probes for Jupyter's widgets and, in a
    notebook without them, writes a warning into the cell's output.
    """
    enabled = progress_enabled()
    if enabled:
        from tqdm.auto import tqdm
    else:
        from tqdm import tqdm
    return tqdm(total=total, desc=label, unit=unit, disable=not enabled, dynamic_ncols=True,
                leave=False)


def announce(line: str) -> None:
    """One line on stdout, written above a running bar when there is one."""
    from tqdm import tqdm  # the console class's write (no notebook probe, no warning)

    tqdm.write(line, file=sys.stdout)
    sys.stdout.flush()
