"""Executors that run a sweep's tasks: in-process, in local worker processes, or on Dask.

An executor maps a module-level function over an iterable of picklable items and yields the
results *as the tasks complete* (not in input order), so that the sweep driver can append each
finished result to its store at once and a progress bar advances with the work. Only a bounded
number of tasks is in flight at any time (``max_in_flight``, by default a small multiple of the
number of workers), so a sweep of 10^5 tasks never materializes 10^5 futures.

Three kinds, chosen with :func:`make_executor`:

``serial``
    :class:`SerialExecutor`, the default: one task after another in the calling process. The
    only executor whose :attr:`Executor.in_process` is true, so the only one on which timings
    are measured.
``processes``
    :class:`~.process.ProcessExecutor`: ``workers`` processes of
    its own, started with the ``spawn`` method (no state forked from the driver; the same
    behaviour on Linux, macOS and Windows), one task each at a time.
``dask``
    :class:`~.dask_cluster.DaskExecutor`: an embedded
    :class:`distributed.LocalCluster` of ``workers`` single-threaded worker processes, or an
    existing scheduler at ``scheduler`` (``tcp://host:port``). Dask is an optional extra:
    ``pip install gripbench[dask]``.

Failures
--------
An exception raised by ``fn`` is never dropped. Each executor runs the task again up to
``retries`` times (default 0: a deterministic failure would only fail again), then either
passes ``(item, exception)`` to the ``on_error`` callback of :meth:`Executor.map_unordered`,
whose return value is yielded in place of the result, or, without ``on_error``, raises the
exception in the caller. A task whose worker process died (killed, out of memory, a crash in
a solver) is resubmitted to a fresh worker; after ``worker_failures`` such losses it fails
with :class:`WorkerLostError`, handled like any exception. Only an :class:`Exception` is a
task's failure: Ctrl-C (a ``KeyboardInterrupt`` in the caller) stops the map. The sweep
driver passes ``gripbench.harness.tasks.run_task_safe`` as ``fn``, which already turns an
exception inside a task into failed rows, and ``failed_rows`` as ``on_error``, which then
only sees lost workers.

Functions and items must be picklable, and importable by the workers: module-level functions
of an installed package (for ``dask`` on a remote scheduler, installed on every worker).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from typing import Any, TypeVar

from gripbench.errors import InputError, UnknownNameError
from gripbench.harness.executors.base import (
    DEFAULT_WORKER_FAILURES,
    Executor,
    WorkerLostError,
    give_up,
)
from gripbench.harness.executors.dask_cluster import DaskExecutor
from gripbench.harness.executors.process import ProcessExecutor

__all__ = [
    "DEFAULT_WORKER_FAILURES",
    "EXECUTOR_KINDS",
    "DaskExecutor",
    "Executor",
    "ProcessExecutor",
    "SerialExecutor",
    "WorkerLostError",
    "make_executor",
]

T = TypeVar("T")
R = TypeVar("R")

#: The executor kinds :func:`make_executor` knows, in the order of the CLI's choices.
EXECUTOR_KINDS = ("serial", "processes", "dask")


class SerialExecutor(Executor):
    """Runs every task in the calling process, one after another (the default executor)."""

    name = "serial"
    in_process = True

    @property
    def n_workers(self) -> int:
        """Always 1."""
        return 1

    def map_unordered(
        self,
        fn: Callable[[T], R],
        items: Iterable[T],
        *,
        on_error: Callable[[T, BaseException], R] | None = None,
    ) -> Iterator[R]:
        """Yield ``fn(item)`` for every item, in input order; see :meth:`Executor.map_unordered`."""
        for item in items:
            failures = 0
            while True:
                try:
                    result = fn(item)
                except Exception as exc:
                    if failures < self.retries:
                        failures += 1
                        continue
                    result = give_up(item, exc, on_error)
                break
            yield result


def make_executor(
    kind: str = "serial",
    workers: int | None = None,
    scheduler: str | None = None,
    **options: Any,
) -> Executor:
    """Build the executor a sweep runs on.

    Parameters
    ----------
    kind : {"serial", "processes", "dask"}
        Where tasks run: in process one after another, in local worker processes, or on Dask.
    workers : int, optional
        Number of worker processes (``processes``; ``dask`` with an embedded LocalCluster);
        by default ``os.cpu_count()``. ``serial`` accepts only 1.
    scheduler : str, optional
        Address of an existing Dask scheduler (``dask`` only; excludes ``workers``).
    **options
        ``max_in_flight``, ``retries``, ``worker_failures``; see :class:`Executor`.

    Returns
    -------
    Executor
        Use it as a context manager.

    Raises
    ------
    UnknownNameError
        If ``kind`` is not one of :data:`EXECUTOR_KINDS`.
    InputError
        If the options do not fit the kind, or ``dask`` is asked for and not installed.
    """
    if kind not in EXECUTOR_KINDS:
        raise UnknownNameError(f"unknown executor {kind!r}; known: {', '.join(EXECUTOR_KINDS)}")
    if scheduler is not None and kind != "dask":
        raise InputError(f"a scheduler address only applies to the dask executor, not {kind!r}")
    if kind == "serial":
        if workers not in (None, 1):
            raise InputError(
                f"the serial executor runs one task at a time (workers={workers!r}); "
                "use the processes or dask executor for more workers"
            )
        return SerialExecutor(**options)
    if kind == "processes":
        return ProcessExecutor(workers, **options)
    return DaskExecutor(workers, scheduler, **options)
