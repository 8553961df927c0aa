"""One writer at a time per result store: the configuration refusal holds under a race."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest

from gripbench.harness.store import ResultStore
from gripbench.harness.store_lock import StoreBusyError, StoreLock

ENV = {**os.environ, "PYTHONPATH": os.pathsep.join(
    [os.path.join(os.path.dirname(__file__), "..", "src"), os.environ.get("PYTHONPATH", "")])}


def _bench(out, J: list[str]) -> list[str]:
    return [sys.executable, "-m", "gripbench.cli", "bench", "--scenario", "flask",
            "--n-points", "4", "--J", *J, "--K", "1", "--methods", "primal_lp/highs",
            "polar_lp/highs", "--reference", "socp/clarabel", "--no-progress",
            "--out", str(out)]


@pytest.mark.slow
def test_two_benches_of_other_configurations_at_once_do_not_mix(tmp_path):
    out = tmp_path / "r.csv"
    procs = [subprocess.Popen(_bench(out, J), env=ENV, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True)
             for J in (["4"], ["8", "16"])]
    done = [(p.wait(timeout=600), p.stderr.read()) for p in procs]
    codes = sorted(code for code, _ in done)
    assert codes == [0, 2], done
    refused = next(err for code, err in done if code == 2)
    assert ("being written by another gripbench run" in refused
            or "with another configuration" in refused), refused
    rows = ResultStore(out).read()
    assert rows["J"].nunique() >= 1
    first = set(rows["J"])
    assert first in ({4}, {8, 16}), first  # one configuration's rows only
    sweeps = json.loads(ResultStore(out).sweeps_path.read_text())
    assert sweeps["sweep"]["J"] == sorted(first)


def test_a_held_store_refuses_a_second_writer_and_names_the_first(tmp_path):
    store = ResultStore(tmp_path / "r.csv")
    with store.writer("a", {"J": [4]}):
        with pytest.raises(StoreBusyError, match=f"pid {os.getpid()}"):
            with ResultStore(tmp_path / "r.csv").writer("a", {"J": [8]}):
                pass
    with ResultStore(tmp_path / "r.csv").writer("b", {"J": [8]}):  # released: free again
        pass


@pytest.mark.slow
def test_a_lock_of_a_killed_process_is_not_stale(tmp_path):
    lock = tmp_path / "r.csv.lock"
    holder = subprocess.Popen(
        [sys.executable, "-c",
         "import sys, time; from gripbench.harness.store_lock import StoreLock\n"
         f"l = StoreLock({str(lock)!r}, 'r.csv'); l.acquire(); print('held', flush=True); "
         "time.sleep(600)"],
        env=ENV, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(StoreBusyError, match=f"pid {holder.pid}"):
            StoreLock(lock, "r.csv").acquire()
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait(timeout=60)
    deadline = time.monotonic() + 30
    while True:  # the kernel drops the dead process's lock: taken at once
        try:
            with StoreLock(lock, "r.csv") as taken:
                assert taken.held
            break
        except StoreBusyError:
            assert time.monotonic() < deadline
            time.sleep(0.1)


@pytest.mark.slow
def test_the_environment_is_recorded_beside_the_rows(tmp_path):
    out = tmp_path / "r.csv"
    done = subprocess.run(_bench(out, ["4"]), env=ENV, capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr
    envs = ResultStore(out).environments()
    assert set(envs) == {"sweep"}
    assert envs["sweep"]["versions"]["numba"] != "not installed"
    assert len(pd.read_csv(out)) == 2 * 4 * 2  # two models, four points, two methods
