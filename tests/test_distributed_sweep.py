"""Distributed sweeps: same table on every executor, resumable after a kill, failures kept.

One LocalCluster of two single-threaded workers serves the whole module (the sweeps connect to
it with ``--scheduler``); the signal tests run the real ``gripbench bench`` command in a
subprocess, kill it mid-way and run the same command again.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pandas as pd
import psutil
import pytest

import _sweep_funcs
from gripbench.cli import main
from gripbench.errors import InputError
from gripbench.harness.executors.registry import DaskExecutor, make_executor
from gripbench.harness.store import ResultStore
from gripbench.harness.sweep import ScenarioSpec, SweepConfig, run_sweep
from gripbench.harness.tasks import Method

# one accuracy sweep: 12 tasks (2 grasps x m in (3, 6, 10) x 2 models), 2 methods, J x K grid
SWEEP = [
    "bench", "--scenario", "random", "--m", "3", "6", "10", "--n-grasps", "2",
    "--n-wrenches", "6", "--models", "linear", "elliptical", "--J", "4", "8", "--K", "1", "2",
    "--methods", "primal_lp", "socp/clarabel", "--no-timing", "--no-progress", "--seed", "3",
]
N_TASKS = 3 * 2 * 2
ROW_KEY = ["task_key", "method", "J", "K", "wrench"]
NOT_COMPARED = ["build_time", "solve_time", "task_run"]  # timings, and which attempt wrote a row


def comparable(frame: pd.DataFrame) -> pd.DataFrame:
    """Return a result table without timing columns, in row-key order."""
    return frame.drop(columns=NOT_COMPARED).sort_values(ROW_KEY).reset_index(drop=True)


@pytest.fixture(scope="module")
def cluster() -> Iterator[DaskExecutor]:
    executor = make_executor("dask", workers=2, worker_failures=1)
    assert isinstance(executor, DaskExecutor)
    with executor:
        yield executor


@pytest.fixture(scope="module")
def scheduler(cluster: DaskExecutor) -> str:
    return cluster.client.scheduler.address


@pytest.fixture(scope="module")
def serial_table(tmp_path_factory: pytest.TempPathFactory) -> pd.DataFrame:
    out = tmp_path_factory.mktemp("serial") / "results.csv"
    assert main([*SWEEP, "--out", str(out)]) == 0
    frame = ResultStore(out).read()
    assert frame["task_key"].nunique() == N_TASKS
    assert (frame["status"] != "error").all()
    return frame


def _sweep_command(out: Path, *executor: str) -> list[str]:
    return [sys.executable, "-m", "gripbench.cli", *SWEEP, "--out", str(out), *executor]


# The interrupted command restores Python's Ctrl-C handler first: a test runner started in the
# background of a non-interactive shell (``make test &``, nohup) ignores SIGINT, a child
# inherits an ignored SIGINT across ``exec``, and the command would never see the signal and
# run to its end (exit 0). (Not ``preexec_fn``: unsafe in this process, which has threads.)
_WITH_CTRL_C = ("import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
                "from gripbench.cli import main; sys.exit(main())")


def _interruptible(command: list[str]) -> list[str]:
    """``command`` (``python -m gripbench.cli ...``) with SIGINT's handler restored first."""
    assert command[1:3] == ["-m", "gripbench.cli"]
    return [command[0], "-c", _WITH_CTRL_C, *command[3:]]


def _interrupt_mid_way(
    command: list[str], out: Path, sig: int
) -> tuple[set[str], int, str]:
    """Start ``command`` in a process group of its own and signal the group mid-way.

    ``sig`` goes to the whole group (as Ctrl-C at a terminal does) once some but not all
    tasks are stored.

    Returns the keys stored before the signal, the exit code and the command's stderr;
    checks that no worker process outlives the command.
    """
    proc = subprocess.Popen(
        _interruptible(command), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
        start_new_session=True, text=True,
    )
    try:
        store = ResultStore(out)
        deadline = time.monotonic() + 120
        done: set[str] = set()
        while not done:
            if proc.poll() is not None:
                pytest.fail(f"the sweep ended before it was stored: {proc.stderr.read()!r}")
            if time.monotonic() > deadline:
                pytest.fail("no task was stored within two minutes")
            time.sleep(0.01)
            if out.exists():
                done = store.done_keys()
        assert len(done) < N_TASKS, "the sweep finished before it could be interrupted"
        workers = psutil.Process(proc.pid).children(recursive=True)
        assert workers, "the sweep runs its tasks in worker processes"
        os.killpg(proc.pid, sig)
        _, err = proc.communicate(timeout=60)
        _, alive = psutil.wait_procs(workers, timeout=30)
        assert alive == []
        return done, proc.returncode, err
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        assert proc.stderr is not None
        proc.stderr.close()


@pytest.mark.slow
@pytest.mark.parametrize("executor", ["dask", "processes"])
def test_serial_and_parallel_sweeps_give_the_same_table(
    executor: str, scheduler: str, serial_table: pd.DataFrame, tmp_path: Path
) -> None:
    out = tmp_path / "results.csv"
    where = ["--scheduler", scheduler] if executor == "dask" else ["--workers", "2"]
    assert main([*SWEEP, "--out", str(out), "--executor", executor, *where]) == 0
    table = ResultStore(out).read()
    pd.testing.assert_frame_equal(comparable(table), comparable(serial_table), check_exact=True)


@pytest.mark.slow
def test_a_timing_sweep_is_refused_on_dask(scheduler: str) -> None:
    config = SweepConfig((ScenarioSpec.make("random", m=[3], n_grasps=1, n_wrenches=1),))
    assert config.timing
    with pytest.raises(InputError, match="timing"):
        run_sweep(config, executor="dask", scheduler=scheduler, progress=False)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("sig", "executor"),
    [
        (signal.SIGKILL, ["--executor", "dask", "--workers", "2"]),
        (signal.SIGINT, ["--executor", "dask", "--workers", "2"]),
        (signal.SIGKILL, ["--executor", "processes", "--workers", "2"]),
        (signal.SIGINT, ["--executor", "processes", "--workers", "2"]),
    ],
    ids=["sigkill-dask", "ctrl-c-dask", "sigkill-processes", "ctrl-c-processes"],
)
def test_interrupted_sweep_resumes_to_the_same_table(
    sig: int, executor: list[str], scheduler: str, serial_table: pd.DataFrame, tmp_path: Path
) -> None:
    out = tmp_path / "results.csv"
    done, code, err = _interrupt_mid_way(_sweep_command(out, *executor), out, sig)
    # killed, or interrupted: the CLI turns KeyboardInterrupt into the shell's 128 + SIGINT
    assert code == (128 + signal.SIGINT if sig == signal.SIGINT else -sig), err
    if sig == signal.SIGINT:  # one line from the driver; no worker died of it, none spoke
        assert err.strip().splitlines() == [
            "gripbench: interrupted; finished rows are kept; run the same command again to "
            "resume"
        ]
    stored = ResultStore(out).read()
    assert (stored["status"] != "error").all()  # nothing false: no row of a stopped task
    runs = stored.groupby("task_key")["task_run"].first()
    assert done <= set(runs.index)
    assert len(runs) < N_TASKS
    # the same command again (on the module's cluster: results do not depend on where)
    resumed = subprocess.run(
        _sweep_command(out, "--executor", "dask", "--scheduler", scheduler),
        capture_output=True, text=True, timeout=300,
    )
    assert resumed.returncode == 0, resumed.stderr
    table = ResultStore(out).read()
    pd.testing.assert_frame_equal(comparable(table), comparable(serial_table), check_exact=True)
    assert not table.duplicated(ROW_KEY).any()
    # nothing finished before the interruption was computed again
    after = table.groupby("task_key")["task_run"].first()
    assert (after[runs.index] == runs).all()


@pytest.mark.slow
def test_failing_and_worker_killing_grasps_are_recorded_and_the_sweep_goes_on(
    scheduler: str, tmp_path: Path
) -> None:
    methods = (Method("primal_lp", "highs"), Method("socp", "clarabel"))

    def config(poison: bool) -> SweepConfig:
        spec = ScenarioSpec.make(_sweep_funcs.POISON_SCENARIO, poison=poison)
        return SweepConfig((spec,), models=("hard",), J=(4, 8), K=(1,), methods=methods,
                           timing=False)

    clean = run_sweep(config(False), progress=False)
    out = tmp_path / "results.csv"
    table = run_sweep(config(True), out, executor="dask", scheduler=scheduler, progress=False)
    failed = table[table["status"] == "error"].set_index("case")
    assert sorted(failed.index) == ["kills", "raises"]
    assert "RuntimeError: injected failure" in failed.loc["raises", "message"]
    assert "WorkerLostError" in failed.loc["kills", "message"]
    assert not failed["found"].any()
    # every other task ran as it does without the poisoned grasps
    rest = table[table["status"] != "error"]
    pd.testing.assert_frame_equal(comparable(rest), comparable(clean), check_exact=True)
    # the failed rows are in the store, and a resumed sweep tries those tasks again
    stored = ResultStore(out)
    assert len(stored.read()) == len(table)
    assert stored.done_keys() == set(rest["task_key"])
