"""Group 8 of the hostile-input review, executors: bad addresses, workers lost at a restart.

``--executor dask --scheduler garbage`` printed an error and then hung for a minute at exit
(the half-built Dask client's finalizer waiting for a close that could not happen). The
command runs in a subprocess: the hang was in the interpreter's exit.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

from gripbench.errors import GripbenchError
from gripbench.harness.executors.registry import WorkerLostError

BENCH = ["bench", "--scenario", "flask", "--n-points", "2", "--J", "4", "--K", "1",
         "--methods", "polar_lp", "--no-timing", "--no-progress", "--executor", "dask"]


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
