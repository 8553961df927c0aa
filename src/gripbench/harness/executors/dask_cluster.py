"""The Dask executor: an embedded LocalCluster of worker processes, or a running scheduler."""

from __future__ import annotations

import logging
import os
import socket
from collections.abc import Callable, Iterable, Iterator
from typing import Any, TypeVar

from gripbench.errors import GripbenchError, InputError
from gripbench.harness.executors.base import Executor, WorkerLostError, check_count, give_up

__all__ = ["DaskExecutor", "check_scheduler"]

T = TypeVar("T")
R = TypeVar("R")

_DASK_HINT = "pip install gripbench[dask]"
_WORKER_SETUP = "gripbench.harness.executors.dask_worker_setup"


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
            check_count(workers, "workers", minimum=1)
        distributed = _import_distributed()
        import dask  # after distributed: it comes with it

        self._scheduler = scheduler
        self._cluster: Any = None
        self._client: Any = None
        if scheduler is None:
            n = workers if workers is not None else (os.cpu_count() or 1)
            config = {
                "distributed.scheduler.allowed-failures": self.worker_failures,
                # one task per single-threaded worker at a time, none queued behind it: a
                # worker that dies then takes only the task it was running down with it
                "distributed.scheduler.worker-saturation": 1.0,
            }
            try:
                with dask.config.set(config):
                    self._cluster = _local_cluster(distributed, n)
                    self._client = distributed.Client(self._cluster, set_as_default=False)
            except BaseException:  # also a Ctrl-C delivered as the block ends
                self.close()
                raise
        else:
            # before Client(): a Client that failed to connect hangs the interpreter's exit
            # for a minute (its __del__ waits for a close that cannot happen)
            check_scheduler(scheduler, connect_timeout)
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

    def __repr__(self) -> str:
        """Show the executor and where its scheduler runs (a LocalCluster or an address)."""
        where = "LocalCluster" if self._scheduler is None else self._scheduler
        return f"<DaskExecutor dask ({where})>"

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
                yield give_up(item, failure, on_error)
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


def _local_cluster(distributed: Any, n: int) -> Any:
    """Start an embedded LocalCluster of ``n`` single-threaded worker processes."""
    try:
        return distributed.LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            # no dashboard, but the scheduler's HTTP routes on a free port, not on 8787
            # with a warning when another cluster holds it
            scheduler_kwargs={"dashboard_address": ":0"},
            # CRITICAL: a worker's heartbeat racing the scheduler's shutdown (a Ctrl-C) logs
            # an ERROR with a traceback; a task's own failure comes back as its exception
            silence_logs=logging.CRITICAL,
            # every worker (a restarted one too) ignores Ctrl-C: the driver handles it and
            # closes the cluster, with no KeyboardInterrupt traceback from each worker
            preload=[_WORKER_SETUP],
        )
    except RuntimeError as exc:  # "Nanny failed to start."
        raise GripbenchError(
            f"could not start a Dask LocalCluster of {n} workers: {exc} (a script using the "
            "dask executor must keep its work under `if __name__ == '__main__':`)"
        ) from exc


def check_scheduler(address: str, timeout: float | None = None) -> None:
    """Raise :class:`InputError` unless ``address`` names a TCP/TLS server that answers.

    Other Dask transports (``inproc``, ``ucx``, ...) are only parsed.
    """
    _import_distributed()  # a clear error when Dask is not installed
    from distributed.comm.addressing import parse_address, parse_host_port

    try:
        scheme, location = parse_address(address)
        if scheme not in ("tcp", "tls"):
            return
        host, port = parse_host_port(location)
    except (TypeError, ValueError) as exc:
        raise InputError(
            f"not a Dask scheduler address: {address!r} ({exc}); expected tcp://host:port, "
            "e.g. tcp://127.0.0.1:8786"
        ) from None
    try:
        socket.create_connection((host, port), timeout=10 if timeout is None else timeout).close()
    except OSError as exc:
        raise InputError(
            f"cannot connect to the Dask scheduler {address!r}: nothing answers at "
            f"{host}:{port} ({exc}); is the scheduler running?"
        ) from None


def _import_distributed() -> Any:
    try:
        import distributed
    except ImportError as exc:
        raise InputError(
            f"the dask executor needs dask.distributed, which is not installed: {_DASK_HINT}"
        ) from exc
    return distributed
