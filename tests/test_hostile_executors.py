"""Group 8 of the hostile-input review, executors: a bad scheduler address fails at once.

``--executor dask --scheduler garbage`` printed an error and then hung for a minute at exit
(the half-built Dask client's finalizer waiting for a close that could not happen). The
command runs in a subprocess: the hang was in the interpreter's exit.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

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
