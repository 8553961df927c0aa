"""Executors: same results as a plain loop, streaming, bounded, failures surfaced, lost workers.

The process pool and the Dask LocalCluster each start once per module (two workers, like
CI's machine); the toy task functions live in ``_executor_funcs`` so that worker processes
can import them.
"""

from __future__ import annotations

import itertools
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

import _executor_funcs as funcs
from gripbench.errors import GripbenchError, InputError, UnknownNameError
from gripbench.harness.executors.registry import (
    DaskExecutor,
    Executor,
    ProcessExecutor,
    SerialExecutor,
    WorkerLostError,
    make_executor,
)

#: the worker pools' start and their tasks' round trips are the slow part of the module
PROCESSES = pytest.param("processes", marks=pytest.mark.slow)
DASK = pytest.param("dask", marks=pytest.mark.slow)
KINDS = ["serial", PROCESSES, DASK]
PARALLEL = [PROCESSES, DASK]


@pytest.fixture(scope="module")
def process_executor() -> Iterator[ProcessExecutor]:
    with ProcessExecutor(2) as executor:
        yield executor


@pytest.fixture(scope="module")
def dask_cluster() -> Iterator[DaskExecutor]:
    # worker_failures=1: a task may lose one worker and is rerun; a second loss fails it
    executor = make_executor("dask", workers=2, worker_failures=1)
    assert isinstance(executor, DaskExecutor)
    with executor:
        yield executor


@pytest.fixture
def dask_executor(dask_cluster: DaskExecutor) -> DaskExecutor:
    # a test that killed workers leaves the nannies restarting them: start with both up
    dask_cluster.client.wait_for_workers(2, timeout=60)
    return dask_cluster


@pytest.fixture
def executor(request: pytest.FixtureRequest) -> Executor:
    kind = request.param
    if kind == "serial":
        return SerialExecutor()
    return request.getfixturevalue(f"{'process' if kind == 'processes' else 'dask'}_executor")


def _failed(item: object, exc: BaseException) -> tuple[str, object, str]:
    return ("failed", item, type(exc).__name__)


@pytest.mark.parametrize("executor", KINDS, indirect=True)
def test_results_are_those_of_a_plain_loop(executor: Executor) -> None:
    results = list(executor.map_unordered(funcs.square, range(100)))
    assert sorted(results) == [x * x for x in range(100)]


@pytest.mark.parametrize("executor", KINDS, indirect=True)
def test_empty_input_gives_no_results(executor: Executor) -> None:
    assert list(executor.map_unordered(funcs.square, [])) == []


@pytest.mark.parametrize("executor", PARALLEL, indirect=True)
def test_results_stream_as_tasks_complete(executor: Executor, tmp_path: Path) -> None:
    # task 0 waits until the consumer has received another result: an executor that held
    # results back would leave task 0 waiting until it raises TimeoutError
    gate = tmp_path / "gate"
    items = [(0, str(gate), True), (1, str(gate), False), (2, str(gate), False)]
    received = []
    for result in executor.map_unordered(funcs.square_when_released, items):
        received.append(result)
        gate.touch()
    assert received[0] != 0  # the gated task finished only after another result arrived
    assert sorted(received) == [0, 1, 4]


@pytest.mark.parametrize("executor", PARALLEL, indirect=True)
def test_tasks_run_in_other_processes(executor: Executor) -> None:
    import os

    results = list(executor.map_unordered(funcs.square_with_pid, range(20)))
    assert sorted(r for r, _ in results) == [x * x for x in range(20)]
    assert os.getpid() not in {pid for _, pid in results}


@pytest.mark.slow
@pytest.mark.parametrize("kind", KINDS)
def test_items_are_drawn_lazily_and_in_bounded_number(
    kind: str, dask_executor: DaskExecutor
) -> None:
    limit = 3
    if kind == "dask":
        address = dask_executor.client.scheduler.address
        executor = make_executor("dask", scheduler=address, max_in_flight=limit)
    else:
        executor = make_executor(kind, workers=1, max_in_flight=limit)
    drawn = 0

    def endless() -> Iterator[int]:
        nonlocal drawn
        for x in itertools.count():
            drawn += 1
            yield x

    with executor:
        results = executor.map_unordered(funcs.square, endless())
        taken = list(itertools.islice(results, 20))
        results.close()  # cancels what is still in flight
    assert len(set(taken)) == 20
    # at most `limit` tasks in flight, plus results of a finished batch not yet yielded
    assert drawn <= 20 + 2 * limit


@pytest.mark.parametrize("executor", KINDS, indirect=True)
def test_exception_in_a_task_is_raised_without_on_error(executor: Executor) -> None:
    with pytest.raises(ValueError, match="negative input -2"):
        list(executor.map_unordered(funcs.square_or_raise, [1, -2, 3]))


@pytest.mark.parametrize("executor", KINDS, indirect=True)
def test_on_error_gets_the_item_and_its_exception(executor: Executor) -> None:
    results = list(executor.map_unordered(funcs.square_or_raise, [1, -2, 3, -4], on_error=_failed))
    assert sorted(results, key=repr) == sorted(
        [1, 9, ("failed", -2, "ValueError"), ("failed", -4, "ValueError")], key=repr
    )


@pytest.mark.slow
@pytest.mark.parametrize("kind", KINDS)
def test_retries_rerun_a_task_that_raised(
    kind: str, tmp_path: Path, dask_executor: DaskExecutor
) -> None:
    items = [(x, str(tmp_path)) for x in range(6)]
    if kind == "dask":  # a second client on the module's cluster, with its own retries
        address = dask_executor.client.scheduler.address
        executor: Executor = make_executor("dask", scheduler=address, retries=1)
    else:
        executor = make_executor(kind, workers=None if kind == "serial" else 2, retries=1)
    with executor:
        results = list(executor.map_unordered(funcs.raise_once, items))
    assert sorted(results) == [x * x for x in range(6)]


@pytest.mark.parametrize("executor", PARALLEL, indirect=True)
def test_a_task_whose_worker_died_is_rerun(executor: Executor, tmp_path: Path) -> None:
    items = [(x, str(tmp_path)) for x in range(10, 18)]
    results = list(executor.map_unordered(funcs.die_once, items))
    assert (tmp_path / "died-13").exists()  # the worker did die once
    assert sorted(results) == [x * x for x in range(10, 18)]


@pytest.mark.slow
@pytest.mark.parametrize("kind", PARALLEL)
def test_a_task_that_always_kills_its_worker_fails_alone(
    kind: str, dask_executor: DaskExecutor
) -> None:
    if kind == "processes":
        executor: Executor = ProcessExecutor(2, worker_failures=0)
    else:
        executor = dask_executor  # its embedded scheduler allows one failure
    errors: list[BaseException] = []

    def record(item: int, exc: BaseException) -> tuple[str, int, str]:
        errors.append(exc)
        return _failed(item, exc)

    try:
        results = list(executor.map_unordered(funcs.square_or_die, range(10, 18), on_error=record))
    finally:
        if kind == "processes":
            executor.close()
    expected = [x * x for x in range(10, 18) if x != 13] + [("failed", 13, "WorkerLostError")]
    assert sorted(results, key=repr) == sorted(expected, key=repr)
    (error,) = errors
    assert isinstance(error, WorkerLostError)
    assert error.__cause__ is not None


@pytest.mark.slow
def test_an_abandoned_map_leaves_the_process_executor_usable(
    process_executor: ProcessExecutor,
) -> None:
    results = process_executor.map_unordered(funcs.square_after, [(x, 0.2) for x in range(20)])
    assert next(results) in {x * x for x in range(20)}
    results.close()  # running tasks are stopped, queued ones cancelled
    assert sorted(process_executor.map_unordered(funcs.square, range(5))) == [0, 1, 4, 9, 16]


@pytest.mark.slow
def test_existing_scheduler_is_used_and_left_running(dask_executor: DaskExecutor) -> None:
    address = dask_executor.client.scheduler.address
    with make_executor("dask", scheduler=address) as executor:
        assert address in repr(executor)
        assert executor.n_workers == 2
        assert sorted(executor.map_unordered(funcs.square, range(10))) == [
            x * x for x in range(10)
        ]
    # closing a client of an existing scheduler leaves the cluster up
    assert sorted(dask_executor.map_unordered(funcs.square, range(3))) == [0, 1, 4]


def test_unreachable_scheduler_is_an_input_error() -> None:
    with pytest.raises(InputError, match="cannot connect"):
        make_executor("dask", scheduler="tcp://127.0.0.1:9", connect_timeout=0.5)


def test_missing_dask_gives_the_install_hint(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    with pytest.raises(InputError, match=r"pip install gripbench\[dask\]"):
        make_executor("dask", workers=1)


@pytest.mark.parametrize(
    ("kind", "options", "error"),
    [
        ("threads", {}, UnknownNameError),
        ("serial", {"workers": 2}, InputError),
        ("serial", {"scheduler": "tcp://127.0.0.1:8786"}, InputError),
        ("processes", {"scheduler": "tcp://127.0.0.1:8786"}, InputError),
        ("processes", {"workers": 0}, InputError),
        ("processes", {"workers": True}, InputError),
        ("processes", {"retries": -1}, InputError),
        ("processes", {"max_in_flight": 0}, InputError),
        ("dask", {"workers": 2, "scheduler": "tcp://127.0.0.1:8786"}, InputError),
    ],
)
def test_bad_executor_options_are_refused(kind: str, options: dict, error: type) -> None:
    with pytest.raises(error):
        make_executor(kind, **options)


@pytest.mark.slow
def test_only_the_serial_executor_runs_in_process(process_executor: ProcessExecutor) -> None:
    with make_executor() as executor:
        assert isinstance(executor, SerialExecutor)
        assert executor.in_process
        assert executor.name == "serial"
    assert not process_executor.in_process
    assert process_executor.name == "processes"
    assert process_executor.n_workers == 2
    assert not DaskExecutor.in_process


@pytest.mark.slow
@pytest.mark.parametrize("kind", PARALLEL)
def test_a_script_without_main_guard_fails_fast_with_a_hint(kind: str, tmp_path: Path) -> None:
    # spawned workers re-import the script, which starts workers again: they die on start-up
    script = tmp_path / "unguarded.py"
    script.write_text(
        "from gripbench.harness.executors.registry import make_executor\n"
        f"executor = make_executor({kind!r}, workers=2)\n"
        "print(list(executor.map_unordered(abs, [-1, -2], on_error=lambda i, e: None)))\n"
    )
    done = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=120
    )
    assert done.returncode != 0
    assert "GripbenchError" in done.stderr
    assert "if __name__ == '__main__':" in done.stderr


# -- a bad scheduler address (run in a subprocess: ``--executor dask --scheduler garbage``
# printed an error, then hung for a minute in the interpreter's exit, the half-built Dask
# client's finalizer waiting for a close that could not happen); workers lost at a restart
BENCH = ["bench", "--scenario", "flask", "--n-points", "2", "--J", "4", "--K", "1",
         "--methods", "polar_lp", "--no-timing", "--no-progress", "--executor", "dask"]


@pytest.mark.slow
@pytest.mark.parametrize(("address", "words"), [
    ("garbage", "not a Dask scheduler address: 'garbage'"),
    ("tcp://127.0.0.1:1", "nothing answers at 127.0.0.1:1"),
])
def test_a_bad_scheduler_address_is_an_error_without_a_hang(address, words, tmp_path):
    pytest.importorskip("distributed")
    out = tmp_path / "r.csv"
    # the timeout is below the minute the exit used to hang: without the fix this fails
    done = subprocess.run(
        [sys.executable, "-m", "gripbench.cli", *BENCH, "--scheduler", address, "--out",
         str(out)], capture_output=True, text=True, timeout=45,
    )
    assert done.returncode == 2
    assert words in done.stderr
    assert "Traceback" not in done.stderr and "Exception ignored" not in done.stderr
    assert not out.exists()  # no work started


@pytest.mark.slow
def test_a_worker_that_dies_while_the_pool_restarts_is_a_lost_worker(monkeypatch):
    """Not the "died while starting ... __main__" diagnosis once the pool has started."""
    from _executor_funcs import square_or_die
    from gripbench.harness.executors import process as process_executor

    created: list = []
    start = process_executor._Worker.__init__

    def start_and_maybe_kill(self, context):
        start(self, context)
        created.append(self)
        if len(created) == 2:  # the replacement of the worker task 13 killed: dies starting
            self.process.kill()

    monkeypatch.setattr(process_executor._Worker, "__init__", start_and_maybe_kill)
    with process_executor.ProcessExecutor(1, worker_failures=1) as ex:
        out = list(ex.map_unordered(square_or_die, [2, 13, 3],
                                    on_error=lambda item, exc: (item, exc)))
    assert out[0] == 4 and out[2] == 9
    item, exc = out[1]
    assert item == 13 and isinstance(exc, WorkerLostError)
    assert "exited with code -9 while starting" in str(exc.__cause__)
    assert len(created) == 3  # the killed replacement was replaced again


@pytest.mark.slow
def test_workers_that_never_start_still_get_the_main_guard_diagnosis(monkeypatch):
    from _executor_funcs import square
    from gripbench.harness.executors import process as process_executor

    start = process_executor._Worker.__init__

    def start_and_kill(self, context):
        start(self, context)
        self.process.kill()

    monkeypatch.setattr(process_executor._Worker, "__init__", start_and_kill)
    with process_executor.ProcessExecutor(1) as ex, pytest.raises(
        GripbenchError, match=r"died while starting .*__name__ == '__main__'"
    ):
        list(ex.map_unordered(square, [1]))
