"""Toy task functions for the executor tests.

They live in a module of their own, not in a test file, because worker processes unpickle a
function by importing its module: pytest puts ``tests/`` on ``sys.path``, and the ``spawn``
start method (used by the process pool and by Dask's LocalCluster) hands the parent's
``sys.path`` to every child, so the workers can import this module by name.
"""

from __future__ import annotations

import os
import time
from pathlib import Path


def square(x: int) -> int:
    """``x * x``."""
    return x * x


def square_after(item: tuple[int, float]) -> int:
    """``x * x`` after sleeping ``delay`` seconds; ``item`` is ``(x, delay)``."""
    x, delay = item
    time.sleep(delay)
    return x * x


def square_or_raise(x: int) -> int:
    """``x * x``, or ``ValueError`` for a negative ``x``."""
    if x < 0:
        raise ValueError(f"negative input {x}")
    return x * x


def square_with_pid(x: int) -> tuple[int, int]:
    """``(x * x, pid of the process that ran it)``."""
    return x * x, os.getpid()


def square_or_die(x: int) -> int:
    """``x * x``, but the worker process dies at once for ``x == 13``."""
    if x == 13:
        os._exit(3)
    return x * x


def die_once(item: tuple[int, str]) -> int:
    """Kill the worker the first time it sees ``x == 13``; ``item`` is ``(x, marker_dir)``.

    The first attempt leaves a marker file in ``marker_dir``, so a rerun succeeds.
    """
    x, marker_dir = item
    marker = Path(marker_dir) / f"died-{x}"
    if x == 13 and not marker.exists():
        marker.touch()
        os._exit(3)
    return x * x


def raise_once(item: tuple[int, str]) -> int:
    """Raise the first time for every ``x``; ``item`` is ``(x, marker_dir)``."""
    x, marker_dir = item
    marker = Path(marker_dir) / f"raised-{x}"
    if not marker.exists():
        marker.touch()
        raise RuntimeError(f"first attempt at {x}")
    return x * x


def square_when_released(item: tuple[int, str, bool]) -> int:
    """``x * x``; with ``wait`` set, only once the file ``gate`` exists.

    ``item`` is ``(x, gate, wait)``. Waits at most 60 s, then raises ``TimeoutError``: the
    consumer creates the gate when it receives a first result, so an executor that held
    results back until all tasks were done would end in that error instead of a deadlock.
    """
    x, gate, wait = item
    deadline = time.monotonic() + 60.0
    while wait and not Path(gate).exists():
        if time.monotonic() > deadline:
            raise TimeoutError(f"gate {gate} never opened")
        time.sleep(0.01)
    return x * x
