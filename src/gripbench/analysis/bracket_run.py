"""Running a quality bracket: its options checked, its bounds, its progress bar.

:func:`gripbench.grasp_quality` brackets the exact epsilons (and the linearized
``epsilon_linf``) by a branch and bound whose cost is hard to foresee: a few dozen LPs for
most grasps, tens of thousands for a degenerate one (four coplanar soft-elliptical fingers
ran 17 minutes on ``epsilon_linf``, exact, without a word). So a bracket runs under two
bounds, ``max_boxes`` (LPs) and ``time_limit`` (seconds); one that stops at either is still
valid (``lower <= metric <= upper``) and says so (``Quality.stop``, a
:class:`~gripbench.GripbenchWarning`), and a progress bar (tqdm) shows the bracket closing
on a terminal. docs/quality.md gives measured costs.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np

from gripbench.errors import InputError

__all__ = ["DEFAULT_TIME_LIMIT", "bracket_progress", "check_bracket_options"]

DEFAULT_TIME_LIMIT = 120.0
"""Seconds a quality bracket runs at most unless told otherwise (``time_limit=None``: no
limit)."""


def check_bracket_options(
    tol: Any, max_boxes: Any, time_limit: Any, progress: Any
) -> tuple[float, int, float | None, bool | None]:
    """Check the bracket's options; return them as ``(tol, max_boxes, time_limit, progress)``.

    Raises
    ------
    InputError
        ``tol`` not a number in ``(0, 1)``; ``max_boxes`` not an integer ``>= 1`` (a bool,
        a float or a string are not); ``time_limit`` not None or a positive number;
        ``progress`` not None, True or False.
    """
    if isinstance(tol, bool) or not isinstance(tol, (int, float, np.integer, np.floating)):
        raise InputError(f"tol must be a number in (0, 1), got {tol!r}")
    tol = float(tol)
    if not 0.0 < tol < 1.0:  # also nan
        raise InputError(f"tol must be a relative width in (0, 1), got {tol!r}")
    if isinstance(max_boxes, (bool, np.bool_)) or not isinstance(max_boxes, (int, np.integer)):
        raise InputError(f"max_boxes must be an integer >= 1, got {max_boxes!r}")
    if max_boxes < 1:
        raise InputError(f"max_boxes must be an integer >= 1, got {max_boxes!r}")
    if time_limit is not None:
        if isinstance(time_limit, bool) or not isinstance(
            time_limit, (int, float, np.integer, np.floating)
        ) or not float(time_limit) > 0 or not np.isfinite(float(time_limit)):
            raise InputError(
                f"time_limit must be None or a positive number of seconds, got {time_limit!r}"
            )
        time_limit = float(time_limit)
    if progress is not None and not isinstance(progress, (bool, np.bool_)):
        raise InputError(f"progress must be None, True or False, got {progress!r}")
    return tol, int(max_boxes), time_limit, None if progress is None else bool(progress)


@contextmanager
def bracket_progress(enabled: bool | None, max_boxes: int, label: str) -> Iterator[Any]:
    """Yield a ``progress(n_lps, lower, upper)`` callback drawing a tqdm bar, or None.

    ``enabled``: True draws the bar, False draws none, None draws it when stderr is a
    terminal. The bar counts LPs up to ``max_boxes`` and shows the bracket and its gap.
    """
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        yield None
        return
    from tqdm.auto import tqdm

    bar = tqdm(total=max_boxes, desc=label, unit="LP", dynamic_ncols=True, leave=False)
    state = {"shown": 0}

    def progress(n_lps: int, lower: float, upper: float) -> None:
        bar.update(max(n_lps - state["shown"], 0))
        state["shown"] = n_lps
        gap = (upper - lower) / upper if upper > 0 and np.isfinite(upper) else float("nan")
        bar.set_postfix_str(f"[{lower:.6g}, {upper:.6g}] gap {gap:.2g}", refresh=False)

    try:
        yield progress
    finally:
        bar.close()
