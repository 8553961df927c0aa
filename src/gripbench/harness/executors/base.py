"""The executor interface shared by the serial, process and Dask executors.

See :mod:`.registry` for the kinds, the failure rules and
:func:`~.registry.make_executor`.
"""

from __future__ import annotations

import os
import signal
import threading
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from types import TracebackType
from typing import TypeVar

from gripbench.errors import GripbenchError, InputError

__all__ = [
    "DEFAULT_WORKER_FAILURES",
    "Executor",
    "WorkerLostError",
    "check_count",
    "give_up",
    "sigint_ignored_by_children",
]

T = TypeVar("T")
R = TypeVar("R")

#: Default number of times a task may lose its worker before it is reported failed
#: (the same default as Dask's ``distributed.scheduler.allowed-failures``).
DEFAULT_WORKER_FAILURES = 3


class WorkerLostError(GripbenchError):
    """The worker running a task died, on every attempt the executor allowed.

    The executor's own exception (``BrokenProcessPool``, Dask's ``KilledWorker``) is chained
    as ``__cause__``.
    """


class Executor(ABC):
    """Runs a function over items and yields the results as the tasks complete.

    Use it as a context manager (or call :meth:`close`) so that worker processes and clusters
    are shut down.

    Parameters
    ----------
    max_in_flight : int, optional
        Most tasks submitted and not yet yielded at any time; by default a small multiple of
        :attr:`n_workers`.
    retries : int
        How many times a task whose function raised is run again before it fails.
    worker_failures : int
        How many times a task may lose its worker before it fails with
        :class:`WorkerLostError`.
    """

    #: Kind of executor, one of :data:`EXECUTOR_KINDS`.
    name: str = ""
    #: True when tasks run in the calling process, one at a time (timings are only valid so).
    in_process: bool = False

    def __init__(
        self,
        *,
        max_in_flight: int | None = None,
        retries: int = 0,
        worker_failures: int = DEFAULT_WORKER_FAILURES,
    ) -> None:
        if max_in_flight is not None:
            check_count(max_in_flight, "max_in_flight", minimum=1)
        check_count(retries, "retries", minimum=0)
        check_count(worker_failures, "worker_failures", minimum=0)
        self._max_in_flight = max_in_flight
        self.retries = retries
        self.worker_failures = worker_failures

    @property
    @abstractmethod
    def n_workers(self) -> int:
        """Number of tasks that can run at the same time."""

    @abstractmethod
    def map_unordered(
        self,
        fn: Callable[[T], R],
        items: Iterable[T],
        *,
        on_error: Callable[[T, BaseException], R] | None = None,
    ) -> Iterator[R]:
        """Yield ``fn(item)`` for every item, in the order the tasks complete.

        Items are drawn from ``items`` lazily, at most ``max_in_flight`` ahead of the results
        yielded. Closing the iterator early (``break``, an exception, Ctrl-C in the consumer)
        cancels the tasks not yet started.

        Parameters
        ----------
        fn : callable
            A picklable, module-level function of one item.
        items : iterable
            Picklable items.
        on_error : callable, optional
            ``on_error(item, exception)`` is called for a task that failed (after its retries,
            or with :class:`WorkerLostError`) and its return value is yielded in place of the
            result. Without it the exception is raised in the caller.

        Yields
        ------
        object
            One result (or ``on_error`` value) per item.
        """

    def close(self) -> None:  # noqa: B027 - executors without resources need nothing here
        """Release workers and clusters; idempotent."""

    def _limit(self, default: int) -> int:
        return self._max_in_flight if self._max_in_flight is not None else max(1, default)

    def __enter__(self) -> Executor:
        """Return the executor itself, for ``with``."""
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        """Close the executor when the ``with`` block ends."""
        self.close()

    def __repr__(self) -> str:
        """Show the executor's class, name and number of workers."""
        n = self.n_workers
        return f"<{type(self).__name__} {self.name} ({n} worker{'s' if n != 1 else ''})>"


@contextmanager
def sigint_ignored_by_children() -> Iterator[None]:
    """Start worker processes inside this block: they ignore SIGINT from their first moment.

    A terminal sends Ctrl-C to the whole process group; only the driver acts on it (it
    stops its workers). A process keeps an ignored SIGINT across ``exec`` and Python then
    installs no ``KeyboardInterrupt`` handler, so a worker started here prints no traceback
    even when the signal comes while it starts up. The driver ignores SIGINT too for the
    block, so keep it to the start of processes (milliseconds). Main thread, POSIX only;
    elsewhere a no-op.
    """
    if os.name != "posix" or threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def give_up(
    item: T, exc: BaseException, on_error: Callable[[T, BaseException], R] | None
) -> R:
    """Hand a failed task to ``on_error``, or raise its exception.

    Returns
    -------
    object
        What ``on_error`` returned.
    """
    if on_error is None:
        raise exc
    return on_error(item, exc)


def check_count(value: object, name: str, *, minimum: int) -> None:
    """Raise :class:`InputError` unless ``value`` is an integer (not a bool) ``>= minimum``."""
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise InputError(f"{name} must be an integer >= {minimum}, got {value!r}")
