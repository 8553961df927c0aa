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
    :class:`ProcessExecutor`: a :class:`concurrent.futures.ProcessPoolExecutor` of ``workers``
    processes started with the ``spawn`` method (no state forked from the driver; the same
    behaviour on Linux, macOS and Windows).
``dask``
    :class:`DaskExecutor`: an embedded :class:`distributed.LocalCluster` of ``workers``
    single-threaded worker processes, or an existing scheduler at ``scheduler``
    (``tcp://host:port``). Dask is an optional extra: ``pip install gripbench[dask]``.

Failures
--------
An exception raised by ``fn`` is never dropped. Each executor runs the task again up to
``retries`` times (default 0: a deterministic failure would only fail again), then either
passes ``(item, exception)`` to the ``on_error`` callback of :meth:`Executor.map_unordered`,
whose return value is yielded in place of the result, or, without ``on_error``, raises the
exception in the caller. A task whose worker process died (killed, out of memory, a crash in
a solver) is resubmitted to a fresh worker; after ``worker_failures`` such losses it fails
with :class:`WorkerLostError`, handled like any exception. Only an :class:`Exception` is a
task's failure: a ``KeyboardInterrupt`` in a worker (Ctrl-C reaches the whole process group)
stops the map in the caller. The sweep driver passes
``gripbench.harness.tasks.run_task_safe`` as ``fn``, which already turns an exception inside
a task into failed rows, and ``failed_rows`` as ``on_error``, which then only sees lost
workers.

Functions and items must be picklable, and importable by the workers: module-level functions
of an installed package (for ``dask`` on a remote scheduler, installed on every worker).
"""

from __future__ import annotations

import concurrent.futures as cf
import logging
import multiprocessing
import os
import threading
import time
from abc import ABC, abstractmethod
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures.process import BrokenProcessPool
from types import TracebackType
from typing import Any, TypeVar

from ..errors import GripbenchError, InputError, UnknownNameError

__all__ = [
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

#: Default number of times a task may lose its worker before it is reported failed
#: (the same default as Dask's ``distributed.scheduler.allowed-failures``).
DEFAULT_WORKER_FAILURES = 3

_DASK_HINT = "pip install gripbench[dask]"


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
            _check_count(max_in_flight, "max_in_flight", minimum=1)
        _check_count(retries, "retries", minimum=0)
        _check_count(worker_failures, "worker_failures", minimum=0)
        self._max_in_flight = max_in_flight
        self.retries = retries
        self.worker_failures = worker_failures

    @property
    @abstractmethod
    def n_workers(self) -> int:
        """Number of tasks that can run at the same time."""

    def describe(self) -> str:
        """One line saying where the tasks run, for logs and report headers."""
        return f"{self.name} ({self.n_workers} worker{'s' if self.n_workers != 1 else ''})"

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
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.describe()}>"


class SerialExecutor(Executor):
    """Runs every task in the calling process, one after another (the default executor)."""

    name = "serial"
    in_process = True

    @property
    def n_workers(self) -> int:
        """Always 1."""
        return 1

    def describe(self) -> str:
        """``"serial (in process)"``."""
        return "serial (in process)"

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
                    result = _give_up(item, exc, on_error)
                break
            yield result


class ProcessExecutor(Executor):
    """Runs the tasks in a pool of local worker processes.

    Parameters
    ----------
    workers : int, optional
        Number of worker processes; by default ``os.cpu_count()``.
    start_method : str
        :mod:`multiprocessing` start method of the workers; ``"spawn"`` by default, which does
        not inherit the driver's threads or open solver handles.
    **options
        ``max_in_flight`` (default ``2 * workers``), ``retries``, ``worker_failures``; see
        :class:`Executor`.

    Notes
    -----
    When a worker process dies, :mod:`concurrent.futures` breaks the whole pool and fails
    every task in flight. The executor then starts a new pool and reruns those tasks *one at
    a time* before going on, so that a task that kills its worker again is known to be the
    culprit: only losses while a task ran alone count towards ``worker_failures``, and the
    tasks that merely shared the pool with it are not charged. Workers exit by themselves
    when the driver process dies (even by SIGKILL).
    """

    name = "processes"

    def __init__(
        self,
        workers: int | None = None,
        *,
        start_method: str = "spawn",
        **options: Any,
    ) -> None:
        super().__init__(**options)
        if workers is not None:
            _check_count(workers, "workers", minimum=1)
        if start_method not in multiprocessing.get_all_start_methods():
            raise InputError(
                f"start method {start_method!r} is not available here; "
                f"known: {', '.join(multiprocessing.get_all_start_methods())}"
            )
        self._workers = workers if workers is not None else (os.cpu_count() or 1)
        self._context = multiprocessing.get_context(start_method)
        self._pool: cf.ProcessPoolExecutor | None = None
        self._started: Any = None  # event of the current pool, see _start_worker

    @property
    def n_workers(self) -> int:
        """Number of worker processes."""
        return self._workers

    def _new_pool(self) -> cf.ProcessPoolExecutor:
        self._started = self._context.Event()  # set by the first worker that starts
        return cf.ProcessPoolExecutor(
            max_workers=self._workers,
            mp_context=self._context,
            initializer=_start_worker,
            initargs=(os.getpid(), self._started),
        )

    def _restart_pool(self) -> cf.ProcessPoolExecutor:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
        self._pool = self._new_pool()
        return self._pool

    def map_unordered(
        self,
        fn: Callable[[T], R],
        items: Iterable[T],
        *,
        on_error: Callable[[T, BaseException], R] | None = None,
    ) -> Iterator[R]:
        """Yield ``fn(item)`` for every item as tasks complete (see ``Executor.map_unordered``)."""
        if self._pool is None:
            self._pool = self._new_pool()
        limit = self._limit(2 * self._workers)
        source = iter(items)
        generation = 0  # which pool a future belongs to; a new pool after each break
        # future -> (item, failures of fn, losses while running alone, ran alone, generation)
        pending: dict[cf.Future[R], tuple[T, int, int, bool, int]] = {}
        retry: deque[tuple[T, int, int]] = deque()  # tasks whose fn raised, to run again
        suspects: deque[tuple[T, int, int]] = deque()  # in flight when a worker died

        def submit(entry: tuple[T, int, int], alone: bool) -> None:
            assert self._pool is not None
            item, failures, losses = entry
            future = self._pool.submit(fn, item)
            pending[future] = (item, failures, losses, alone, generation)

        def fill() -> None:
            if suspects:  # rerun suspects one at a time, once the pool has drained
                if not pending:
                    submit(suspects.popleft(), alone=True)
                return
            while len(pending) < limit:
                if retry:
                    submit(retry.popleft(), alone=False)
                    continue
                try:
                    item = next(source)
                except StopIteration:
                    return
                submit((item, 0, 0), alone=False)

        completed = False
        try:
            fill()
            while pending:
                done, _ = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
                results: list[R] = []
                for future in done:
                    item, failures, losses, alone, gen = pending.pop(future)
                    exc = future.exception()
                    if exc is None:
                        results.append(future.result())
                    elif isinstance(exc, BrokenProcessPool):
                        if gen == generation:  # the current pool died: start a new one
                            if not self._started.is_set():
                                raise GripbenchError(
                                    "the worker processes died while starting, before any "
                                    "task ran (a script using the processes executor must "
                                    "keep its work under `if __name__ == '__main__':`)"
                                ) from exc
                            self._restart_pool()
                            generation += 1
                        losses += int(alone)
                        if losses <= self.worker_failures:
                            suspects.append((item, failures, losses))
                        else:
                            lost = WorkerLostError(
                                f"the worker process died running this task alone {losses} "
                                f"times (worker_failures={self.worker_failures})"
                            )
                            lost.__cause__ = exc
                            results.append(_give_up(item, lost, on_error))
                    elif not isinstance(exc, Exception):
                        raise exc  # KeyboardInterrupt in a worker (Ctrl-C): stop the map
                    elif failures < self.retries:
                        retry.append((item, failures + 1, losses))
                    else:
                        results.append(_give_up(item, exc, on_error))
                fill()
                yield from results
            completed = True
        finally:
            if not completed:
                self._abandon(pending)

    def _abandon(self, pending: dict[cf.Future[Any], Any]) -> None:
        """Cancel queued tasks and stop the workers running the others."""
        for future in pending:
            future.cancel()
        if self._pool is not None and any(not f.done() for f in pending):
            _terminate_workers(self._pool)
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def close(self) -> None:
        """Shut the worker processes down."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


class DaskExecutor(Executor):
    """Runs the tasks on Dask: an embedded LocalCluster or an existing scheduler.

    Parameters
    ----------
    workers : int, optional
        Start an embedded :class:`distributed.LocalCluster` with this many single-threaded
        worker processes (by default ``os.cpu_count()``). Not allowed with ``scheduler``.
    scheduler : str, optional
        Address of a running scheduler (``tcp://host:port``) to connect to instead. Its
        workers need gripbench installed, at the same version as the driver.
    connect_timeout : float, optional
        Seconds to wait for the scheduler; Dask's ``distributed.comm.timeouts.connect``
        (30 s) by default.
    **options
        ``max_in_flight`` (default ``4`` times the number of worker threads when the map
        starts), ``retries`` (passed to ``Client.submit``), ``worker_failures`` (the embedded
        scheduler's ``distributed.scheduler.allowed-failures``; an existing scheduler keeps its
        own setting); see :class:`Executor`.

    Raises
    ------
    InputError
        If dask.distributed is not installed, both ``workers`` and ``scheduler`` are given, or
        the scheduler cannot be reached.
    """

    name = "dask"

    def __init__(
        self,
        workers: int | None = None,
        scheduler: str | None = None,
        *,
        connect_timeout: float | None = None,
        **options: Any,
    ) -> None:
        super().__init__(**options)
        if workers is not None and scheduler is not None:
            raise InputError(
                "give either workers (an embedded LocalCluster) or scheduler "
                "(an existing cluster), not both"
            )
        if workers is not None:
            _check_count(workers, "workers", minimum=1)
        distributed = _import_distributed()
        import dask  # after distributed: it comes with it

        self._scheduler = scheduler
        self._cluster: Any = None
        if scheduler is None:
            n = workers if workers is not None else (os.cpu_count() or 1)
            config = {
                "distributed.scheduler.allowed-failures": self.worker_failures,
                # one task per single-threaded worker at a time, none queued behind it: a
                # worker that dies then takes only the task it was running down with it
                "distributed.scheduler.worker-saturation": 1.0,
            }
            with dask.config.set(config):
                try:
                    self._cluster = distributed.LocalCluster(
                        n_workers=n,
                        threads_per_worker=1,
                        processes=True,
                        dashboard_address=None,
                        silence_logs=logging.ERROR,
                    )
                except RuntimeError as exc:  # "Nanny failed to start."
                    raise GripbenchError(
                        f"could not start a Dask LocalCluster of {n} workers: {exc} (a script "
                        "using the dask executor must keep its work under "
                        "`if __name__ == '__main__':`)"
                    ) from exc
            try:
                self._client = distributed.Client(self._cluster, set_as_default=False)
            except BaseException:
                self._cluster.close()
                raise
        else:
            try:
                timeout = {} if connect_timeout is None else {"timeout": connect_timeout}
                self._client = distributed.Client(scheduler, set_as_default=False, **timeout)
            except (OSError, TimeoutError, ValueError) as exc:
                raise InputError(
                    f"cannot connect to the Dask scheduler {scheduler!r}: {exc}"
                ) from exc
        self._distributed = distributed

    @property
    def client(self) -> Any:
        """The :class:`distributed.Client` the tasks are submitted through."""
        return self._client

    @property
    def n_workers(self) -> int:
        """Worker threads currently known to the scheduler (at least 1)."""
        return max(1, sum(self._client.nthreads().values()))

    def describe(self) -> str:
        """Where the tasks run: embedded LocalCluster or the scheduler's address."""
        n = self.n_workers
        where = "LocalCluster" if self._scheduler is None else self._scheduler
        return f"dask ({where}, {n} worker thread{'s' if n != 1 else ''})"

    def map_unordered(
        self,
        fn: Callable[[T], R],
        items: Iterable[T],
        *,
        on_error: Callable[[T, BaseException], R] | None = None,
    ) -> Iterator[R]:
        """Yield ``fn(item)`` for every item as tasks complete (see ``Executor.map_unordered``)."""
        distributed = self._distributed
        limit = self._limit(4 * self.n_workers)
        source = iter(items)
        pending: dict[Any, T] = {}  # future -> item
        completions = distributed.as_completed(loop=self._client.loop)

        def fill() -> None:
            while len(pending) < limit:
                try:
                    item = next(source)
                except StopIteration:
                    return
                future = self._client.submit(fn, item, pure=False, retries=self.retries)
                pending[future] = item
                completions.add(future)

        completed = False
        try:
            fill()
            for future in completions:
                item = pending.pop(future)
                # Read the outcome from the future itself, not from the moment it completed:
                # a result lost with its worker since then is recomputed, and result() waits.
                # A KeyboardInterrupt raised in a worker propagates (not an Exception).
                failure: Exception | None = None
                try:
                    outcome = future.result()
                except distributed.CancelledError as exc:
                    raise GripbenchError(
                        "Dask cancelled a task of the sweep (was the scheduler lost?)"
                    ) from exc
                except Exception as exc:
                    failure = exc
                future.release()
                fill()  # keep the workers busy while the consumer handles this result
                if failure is None:
                    yield outcome
                    continue
                if isinstance(failure, distributed.KilledWorker):
                    lost = WorkerLostError(f"Dask gave the task up: {failure}")
                    lost.__cause__ = failure
                    failure = lost
                yield _give_up(item, failure, on_error)
            completed = True
        finally:
            if not completed and pending:
                self._client.cancel(list(pending))

    def close(self) -> None:
        """Close the client, and the embedded cluster if there is one."""
        if self._client is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None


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


def _give_up(
    item: T, exc: BaseException, on_error: Callable[[T, BaseException], R] | None
) -> R:
    """Hand a failed task to ``on_error``, or raise its exception."""
    if on_error is None:
        raise exc
    return on_error(item, exc)


def _check_count(value: object, name: str, *, minimum: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise InputError(f"{name} must be an integer >= {minimum}, got {value!r}")


def _import_distributed() -> Any:
    try:
        import distributed
    except ImportError as exc:
        raise InputError(
            f"the dask executor needs dask.distributed, which is not installed: {_DASK_HINT}"
        ) from exc
    return distributed


def _start_worker(parent_pid: int, started: Any, interval: float = 0.5) -> None:
    """Initializer of a pool's workers: say it started, and exit when the driver is gone.

    ``started`` (an event) tells the driver that a broken pool broke while running tasks, not
    on start-up. A pool's workers wait for work on a queue whose write end they hold
    themselves, so they would outlive a driver killed with SIGKILL: a daemon thread checks
    every ``interval`` seconds whether the worker has been re-parented (POSIX) and then exits
    the process at once.
    """
    started.set()
    if os.name != "posix":
        return

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(interval)
        os._exit(1)

    threading.Thread(target=watch, name="gripbench-exit-with-parent", daemon=True).start()


def _terminate_workers(pool: cf.ProcessPoolExecutor) -> None:
    """Terminate a pool's worker processes (used when a map is abandoned mid-way).

    ``shutdown`` alone waits for the tasks already running, which would keep a Ctrl-C waiting
    for whole tasks; the pool keeps its processes in the private ``_processes`` mapping.
    """
    processes = getattr(pool, "_processes", None) or {}
    for process in list(processes.values()):
        if process.is_alive():
            process.terminate()
