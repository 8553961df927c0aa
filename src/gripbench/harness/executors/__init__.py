"""Executors that run a sweep's tasks: in-process, in local worker processes, or on Dask."""

from gripbench.harness.executors.registry import (
    DEFAULT_WORKER_FAILURES,
    EXECUTOR_KINDS,
    DaskExecutor,
    Executor,
    ProcessExecutor,
    SerialExecutor,
    WorkerLostError,
    make_executor,
)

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
