"""One timing method for every timed figure of gripbench.

The sweep's timing tasks, the speed and scaling study, the side-by-side comparison and the
benchmarks' reference runs all time their paths here, in the same way:

* a **path** is a compiled problem (or a recipe to compile one) fed in one **mode**:
  ``single`` (one ``solve`` call per wrench, each call timed with
  :func:`time.perf_counter`) or ``batch`` (one ``solve_many`` call over the ``n`` wrenches
  of a block; each wrench is charged the wall time over ``n``);
* after an untimed **warm-up** (imports, caches, first-call costs; a batch path warms up
  on at least one whole timed block, so that branches on the batch's size are warmed
  too), the paths take turns in a **rotating order**: round ``r`` (and block ``b`` of a
  round cut into blocks of ``chunk`` wrenches) starts with path ``(r + b) mod P``, so
  that slow drifts of a shared machine fall on every path alike;
* as in :mod:`timeit`, the garbage collector runs **before** and is **paused during** each
  timed block, so that no path is charged for collecting another's garbage.

:func:`measure` runs the whole protocol and returns :class:`Block` records; callers turn
them into rows that carry the mode (times are seconds here; tables show microseconds).
"""

from __future__ import annotations

import gc
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "MODES",
    "Block",
    "TimedPath",
    "gc_paused",
    "iter_path_blocks",
    "measure",
    "time_batch",
    "time_single",
]

MODES = ("single", "batch")
"""``single``: one ``solve`` call per wrench; ``batch``: ``solve_many`` wall time over n."""


@dataclass(frozen=True)
class TimedPath:
    """One timed path: a name, its mode and how to get its compiled problem.

    Attributes
    ----------
    name : str
        Label of the path (rows and tables show it).
    mode : {"single", "batch"}
    make : callable
        ``make() -> problem`` with ``solve`` / ``solve_many`` (normally a
        :func:`gripbench.compile` call). Called once, or once per round with
        ``fresh=True`` in :func:`measure`; never inside a timed block.
    """

    name: str
    mode: str
    make: Callable[[], Any]

    def __post_init__(self) -> None:
        """Reject a mode that is not one of ``MODES`` (ValueError)."""
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {self.mode!r}")


@dataclass
class Block:
    """One timed block: a path solving a run of consecutive wrenches.

    Attributes
    ----------
    path : TimedPath
    round : int
        Timed round (0-based).
    start : int
        Index of the block's first wrench in the trajectory.
    times : ndarray
        Per-wrench seconds (``batch``: the block's wall time over its length, repeated).
    solutions : list
        What the problem returned, one per wrench.
    build_time : float
        Seconds to compile the problem this block used (NaN when not measured).
    problem : object
        The compiled problem.
    """

    path: TimedPath
    round: int
    start: int
    times: np.ndarray
    solutions: list
    build_time: float
    problem: Any


class gc_paused:  # a context manager named like a function, as contextlib's are
    """Context manager: ``gc.collect()`` on entry, collector disabled until exit."""

    def __enter__(self) -> gc_paused:
        """Collect garbage, then disable the collector."""
        self._was_enabled = gc.isenabled()
        gc.collect()
        gc.disable()
        return self

    def __exit__(self, *exc: object) -> None:
        """Enable the collector again if it was enabled on entry."""
        if self._was_enabled:
            gc.enable()


def time_single(problem: Any, wrenches: np.ndarray) -> tuple[np.ndarray, list]:
    """One ``solve`` call per wrench, each timed by :func:`time.perf_counter`."""
    clock = time.perf_counter
    times = np.empty(len(wrenches))
    sols = []
    for i, w in enumerate(wrenches):
        t0 = clock()
        sols.append(problem.solve(w))
        times[i] = clock() - t0
    return times, sols


def time_batch(problem: Any, wrenches: np.ndarray) -> tuple[np.ndarray, list]:
    """One ``solve_many`` call; every wrench is charged the wall time over ``n``."""
    t0 = time.perf_counter()
    sols = list(problem.solve_many(wrenches))
    wall = time.perf_counter() - t0
    return np.full(len(wrenches), wall / max(len(wrenches), 1)), sols


_TIMERS = {"single": time_single, "batch": time_batch}


def _compile(path: TimedPath) -> tuple[Any, float]:
    t0 = time.perf_counter()
    problem = path.make()
    elapsed = time.perf_counter() - t0
    built = getattr(problem, "build_time", None)
    return problem, float(built) if built is not None else elapsed


def _rotated(items: Sequence[Any], shift: int) -> list[Any]:
    if not items:
        return []
    shift %= len(items)
    return list(items[shift:]) + list(items[:shift])


def measure(
    paths: Sequence[TimedPath],
    wrenches: np.ndarray,
    *,
    rounds: int = 1,
    warmup: int | None = None,
    chunk: int | None = None,
    fresh: bool = False,
) -> list[Block]:
    """Time every path on the same wrenches with the protocol of this module.

    Parameters
    ----------
    paths : sequence of TimedPath
    wrenches : ndarray, shape (n, 6)
    rounds : int
        Timed rounds over all wrenches.
    warmup : int, optional
        Wrenches of the untimed warm-up pass of every path (its first ``warmup``
        wrenches); None: the whole trajectory, 0: no warm-up.
    chunk : int, optional
        Cut each round into blocks of this many wrenches, the paths taking turns block by
        block (rotating order); None: one block per round.
    fresh : bool
        Compile every path afresh for each round (and for the warm-up), so that stateful
        backends (kept solvers, learnt bases) start from scratch each round; otherwise
        each path is compiled once.

    Returns
    -------
    list of Block
        Timed blocks in the order they ran.
    """
    wrenches = np.asarray(wrenches, dtype=float)
    n = len(wrenches)
    step = n if not chunk else max(1, int(chunk))
    problems: dict[int, tuple[Any, float]] = {}  # emptied at each round when fresh

    def problem_of(i: int) -> tuple[Any, float]:
        if i not in problems:
            problems[i] = _compile(paths[i])
        return problems[i]

    index = list(range(len(paths)))
    blocks: list[Block] = []
    frozen = _freeze()
    try:
        if warmup is None or warmup > 0:
            for i in index:
                problem, _ = problem_of(i)
                head = _warmup_wrenches(paths[i].mode, wrenches, warmup, step)
                if len(head):
                    _TIMERS[paths[i].mode](problem, head)
        for r in range(int(rounds)):
            if fresh:
                problems.clear()
            for b, start in enumerate(range(0, n, step)):
                part = wrenches[start:start + step]
                for i in _rotated(index, r + b):
                    problem, build = problem_of(i)
                    with gc_paused():
                        times, sols = _TIMERS[paths[i].mode](problem, part)
                    blocks.append(Block(paths[i], r, start, times, sols, build, problem))
    finally:
        if frozen:
            gc.unfreeze()
    return blocks


def _warmup_wrenches(mode: str, wrenches: np.ndarray, warmup: int | None,
                     step: int) -> np.ndarray:
    """Return the wrenches of a path's untimed warm-up pass.

    ``single``: the first ``warmup`` wrenches (all when None). ``batch``: at least one
    whole timed block (``step`` wrenches), because a batch path may branch on the batch's
    size (the fast backend's route probe runs on batches of 64 wrenches or more and loads
    the second route's kernels): a warm-up batch smaller than a timed block would leave
    that one-off cost in the first timed round.
    """
    if warmup is None:
        return wrenches
    size = int(warmup)
    if mode == "batch":
        size = max(size, step)
    return wrenches[:size]


def _freeze() -> bool:
    """Move the objects alive now out of the collector's sight (``gc.freeze``).

    The collection before each block then costs microseconds instead of a walk over the
    whole heap (numpy, pandas and the solvers' modules), and still clears what the timed
    paths themselves leave behind.
    """
    if not hasattr(gc, "freeze"):
        return False
    gc.collect()
    gc.freeze()
    return True


def iter_path_blocks(blocks: Sequence[Block], name: str) -> Iterator[Block]:
    """Yield the blocks of one path, in wrench order within each round."""
    yield from sorted((b for b in blocks if b.path.name == name),
                      key=lambda b: (b.round, b.start))
