"""The process executor: a few worker processes of its own, one task each at a time.

Each worker is a :mod:`multiprocessing` process (``spawn`` by default) with a pipe of its
own, so the driver always knows which task a worker runs: when a worker dies, that task
is the one it lost, and only that task is charged. It is run again on a fresh worker, up
to ``worker_failures`` times, then fails with :class:`WorkerLostError`. The driver owns
its processes, so it can stop them (an abandoned map, Ctrl-C) without a pool's internals.

Workers ignore SIGINT from their start: Ctrl-C at a terminal reaches the whole process
group, and only the driver acts on it (it stops the workers and re-raises). A worker exits
by itself when the driver process is gone, even killed with SIGKILL.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from multiprocessing.connection import Connection, wait
from typing import Any, TypeVar

from gripbench.errors import GripbenchError, InputError
from gripbench.harness.executors.base import (
    Executor,
    WorkerLostError,
    check_count,
    give_up,
    sigint_ignored_by_children,
)

__all__ = ["ProcessExecutor"]

T = TypeVar("T")
R = TypeVar("R")

_READY, _OK, _ERROR = "ready", "ok", "error"


class _Worker:
    """One worker process, its end of the pipe, and the task it runs (if any)."""

    def __init__(self, context: Any) -> None:
        self.conn, child = context.Pipe()
        self.process = context.Process(
            target=_worker_main, args=(child, os.getpid()), name="gripbench-worker", daemon=True
        )
        with sigint_ignored_by_children():  # Ctrl-C is the driver's, also while it starts
            self.process.start()
        child.close()
        self.ready = False
        self.task: tuple[Any, int, int] | None = None  # (item, failures, losses)

    def stop(self) -> None:
        """Terminate the process (if alive) and close the pipe."""
        if self.process.is_alive():
            self.process.terminate()
        self.process.join()
        self.conn.close()


class ProcessExecutor(Executor):
    """Runs the tasks in local worker processes of its own.

    Parameters
    ----------
    workers : int, optional
        Number of worker processes; by default ``os.cpu_count()``.
    start_method : str
        :mod:`multiprocessing` start method of the workers; ``"spawn"`` by default, which does
        not inherit the driver's threads or open solver handles.
    **options
        ``max_in_flight`` (at most ``workers`` tasks run at a time; fewer with a smaller
        value), ``retries``, ``worker_failures``; see :class:`Executor`.

    Notes
    -----
    The workers start on the first map and are kept for the next ones; :meth:`close` stops
    them. A worker that dies is replaced by a new process.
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
            check_count(workers, "workers", minimum=1)
        if start_method not in multiprocessing.get_all_start_methods():
            raise InputError(
                f"start method {start_method!r} is not available here; "
                f"known: {', '.join(multiprocessing.get_all_start_methods())}"
            )
        self._workers = workers if workers is not None else (os.cpu_count() or 1)
        self._context = multiprocessing.get_context(start_method)
        self._pool: list[_Worker] = []
        self._started = False  # some worker has started (so a failed start is a lost worker)

    @property
    def n_workers(self) -> int:
        """Number of worker processes."""
        return self._workers

    def map_unordered(
        self,
        fn: Callable[[T], R],
        items: Iterable[T],
        *,
        on_error: Callable[[T, BaseException], R] | None = None,
    ) -> Iterator[R]:
        """Yield ``fn(item)`` for every item as tasks complete (see ``Executor.map_unordered``)."""
        size = min(self._workers, self._limit(self._workers))
        while len(self._pool) < size:
            self._pool.append(_Worker(self._context))
        workers = self._pool[:size]
        source = iter(items)
        again: deque[tuple[Any, int, int]] = deque()  # tasks to run again, first
        exhausted = False
        completed = False
        try:
            while True:
                for worker in workers:  # hand a task to every idle worker
                    if worker.task is not None:
                        continue
                    if not again and not exhausted:
                        try:
                            again.append((next(source), 0, 0))
                        except StopIteration:
                            exhausted = True
                    if again:
                        worker.task = again.popleft()
                        try:
                            worker.conn.send((fn, worker.task[0]))
                        except OSError:  # it died idle: the wait below sees its sentinel
                            pass
                busy = [w for w in workers if w.task is not None]
                if not busy:
                    break
                ready = wait([w.conn for w in busy] + [w.process.sentinel for w in busy])
                results: list[R] = []
                for worker in busy:
                    if worker.conn in ready or worker.process.sentinel in ready:
                        results.extend(self._collect(worker, workers, again, on_error))
                yield from results
            completed = True
        finally:
            if not completed:  # abandoned (break, an exception, Ctrl-C): stop running tasks
                for worker in workers:
                    if worker.task is not None:
                        self._replace(worker, workers, start=False)

    def _collect(
        self,
        worker: _Worker,
        workers: list[_Worker],
        again: deque[tuple[Any, int, int]],
        on_error: Callable[[Any, BaseException], Any] | None,
    ) -> list[Any]:
        """Read what ``worker`` sent (or learn that it died); the results to yield."""
        assert worker.task is not None
        item, failures, losses = worker.task
        try:
            while True:  # the "ready" message may precede the result
                kind, value = worker.conn.recv()
                if kind != _READY:
                    break
                worker.ready = self._started = True
                if not worker.conn.poll():
                    return []  # started; the task still runs
        except (EOFError, OSError):  # the worker died
            worker.process.join()
            if not worker.ready and not self._started:  # no worker ever started
                raise GripbenchError(
                    f"the worker processes died while starting (exit code "
                    f"{worker.process.exitcode}), before any task ran (a script using the "
                    "processes executor must keep its work under "
                    "`if __name__ == '__main__':`)"
                ) from None
            # one that died while it started, after others had started (killed, out of
            # memory), is lost like one that died running its task
            cause = ChildProcessError(
                f"worker process {worker.process.pid} exited with code "
                f"{worker.process.exitcode} while "
                + ("running a task" if worker.ready else "starting, the task sent to it")
            )
            self._replace(worker, workers)
            if losses < self.worker_failures:
                again.appendleft((item, failures, losses + 1))
                return []
            lost = WorkerLostError(
                f"the worker process died running this task {losses + 1} times "
                f"(worker_failures={self.worker_failures})"
            )
            lost.__cause__ = cause
            return [give_up(item, lost, on_error)]
        worker.task = None
        if kind == _OK:
            return [value]
        if failures < self.retries:
            again.append((item, failures + 1, losses))
            return []
        return [give_up(item, value, on_error)]

    def _replace(self, worker: _Worker, workers: list[_Worker], start: bool = True) -> None:
        """Stop ``worker`` and put a new one (now, or on the next map) in its place."""
        worker.stop()
        index = workers.index(worker)
        self._pool.remove(worker)
        if start:
            fresh = _Worker(self._context)
            workers[index] = fresh
            self._pool.append(fresh)

    def close(self) -> None:
        """Stop the worker processes."""
        for worker in self._pool:
            if worker.task is None and worker.process.is_alive():
                try:
                    worker.conn.send(None)  # ask it to exit
                except OSError:
                    pass
        for worker in self._pool:
            worker.process.join(timeout=5)
            worker.stop()
        self._pool = []


def _worker_main(conn: Connection, parent_pid: int, interval: float = 0.5) -> None:
    """Body of a worker process: run ``(fn, item)`` tasks from the pipe until told to stop.

    Sends ``("ready", pid)`` once, then ``("ok", result)`` or ``("error", exception)`` per
    task. A daemon thread exits the process when the driver is gone (re-parented, POSIX).
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the driver's to handle
    if os.name == "posix":

        def watch() -> None:
            while os.getppid() == parent_pid:
                time.sleep(interval)
            os._exit(1)

        threading.Thread(target=watch, name="gripbench-exit-with-parent", daemon=True).start()
    conn.send((_READY, os.getpid()))
    while True:
        try:
            task = conn.recv()
        except EOFError:  # the driver closed the pipe
            return
        if task is None:
            return
        fn, item = task
        try:
            message: tuple[str, Any] = (_OK, fn(item))
        except Exception as exc:
            message = (_ERROR, exc)
        try:
            conn.send(message)
        except Exception as exc:  # the result or the exception does not pickle
            conn.send((_ERROR, GripbenchError(f"cannot send the task's outcome back: {exc!r}")))
