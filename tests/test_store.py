"""Result store: atomic per-task appends, torn and partial tasks, and resume after SIGKILL."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pandas as pd
import pytest

import gripbench as gb
from gripbench.harness.store import ResultStore
from gripbench.harness.sweep import ScenarioSpec, SweepConfig, run_sweep
from gripbench.harness.tasks import COLUMNS, Method

ACCURACY = ["scenario", "case", "model", "wrench", "J", "K", "method", "found", "status",
            "optimum", "exact_optimum", "rel_error", "fc_linearized"]


def _rows(key: str, n: int, run: str = "r1", status: str = "optimal") -> list[dict]:
    rows = []
    for i in range(n):
        row = {name: (0.5 if kind == "float" else 0 if kind == "int" else "")
               for name, kind in COLUMNS.items()}
        row.update(task_key=key, task_rows=n, task_run=run, wrench=i, status=status,
                   found=True, timing=False, optimum=float(i) / 3, message="a, \"quoted\"\nline")
        rows.append(row)
    return rows


def _sorted(frame: pd.DataFrame) -> pd.DataFrame:
    return frame[ACCURACY].sort_values(["case", "model", "method", "J", "K", "wrench"]) \
        .reset_index(drop=True)


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_append_and_read_round_trip(tmp_path, suffix):
    store = ResultStore(tmp_path / f"r{suffix}")
    store.append(_rows("a", 3))
    store.append(_rows("b", 2))
    frame = store.read()
    assert list(frame.columns) == list(COLUMNS)
    assert len(frame) == 5
    assert store.done_keys() == {"a", "b"}
    np.testing.assert_array_equal(frame.loc[frame.task_key == "a", "optimum"], [0, 1 / 3, 2 / 3])
    assert frame["message"].iloc[0] == 'a, "quoted" line'  # kept on one line
    assert frame["found"].dtype == bool


def test_a_task_is_one_write(tmp_path, monkeypatch):
    calls = []
    real_write = os.write

    def spy(fd, data):
        calls.append(len(data))
        return real_write(fd, data)

    store = ResultStore(tmp_path / "r.csv")
    monkeypatch.setattr(os, "write", spy)
    store.append(_rows("a", 50))
    assert len(calls) == 1


def test_torn_last_line_is_ignored_then_recomputed(tmp_path):
    path = tmp_path / "r.csv"
    store = ResultStore(path)
    store.append(_rows("a", 3))
    whole = path.read_bytes()
    store.append(_rows("b", 3))
    data = path.read_bytes()
    # a crash in the middle of task b's write: keep a, a few lines and half a line of b
    torn = data[: len(whole) + (len(data) - len(whole)) // 2]
    assert not torn.endswith(b"\n")
    path.write_bytes(torn)
    assert store.done_keys() == {"a"}
    assert set(store.read()["task_key"]) == {"a"}
    # resume: the torn line is cut before the next append; b written again in full
    store.append(_rows("b", 3, run="r2"))
    frame = store.read()
    assert store.done_keys() == {"a", "b"}
    assert len(frame) == 6
    assert set(frame.loc[frame.task_key == "b", "task_run"]) == {"r2"}


def test_partial_task_is_not_done(tmp_path):
    store = ResultStore(tmp_path / "r.csv")
    store.append(_rows("a", 4)[:2])  # only 2 of its 4 rows reached the disk
    assert store.done_keys() == set()
    assert store.read().empty
    store.append(_rows("a", 4, run="r2"))
    assert len(store.read()) == 4


def test_failed_tasks_are_retried_on_resume(tmp_path):
    store = ResultStore(tmp_path / "r.parquet")
    store.append(_rows("a", 1, status="error"))
    store.append(_rows("b", 2))
    assert store.done_keys() == {"b"}
    assert store.done_keys(include_failed=True) == {"a", "b"}
    (tmp_path / "r.parquet" / ".tmp-half-written.parquet").write_bytes(b"PAR1garbage")
    assert len(store.read()) == 3


def test_other_columns_are_refused(tmp_path):
    path = tmp_path / "r.csv"
    path.write_text("x,y\n1,2\n")
    with pytest.raises(ValueError, match="new file"):
        ResultStore(path).read()


def _config() -> SweepConfig:
    return SweepConfig(
        (ScenarioSpec.make("random", m=[3], n_grasps=40, n_wrenches=4, models=["linear"]),),
        J=(4, 8), K=(1,), methods=(Method("primal_lp", "highs"),),
        reference=Method("socp", "clarabel"), timing=False, seed=5,
    )


_CHILD = textwrap.dedent(
    """
    import sys
    from gripbench.harness.sweep import ScenarioSpec, SweepConfig, run_sweep
    from gripbench.harness.tasks import Method
    cfg = SweepConfig(
        (ScenarioSpec.make("random", m=[3], n_grasps=40, n_wrenches=4, models=["linear"]),),
        J=(4, 8), K=(1,), methods=(Method("primal_lp", "highs"),),
        reference=Method("socp", "clarabel"), timing=False, seed=5,
    )
    run_sweep(cfg, sys.argv[1], progress=False)
    """
)


@pytest.mark.slow
@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_sigkilled_sweep_resumes_without_loss(tmp_path, suffix):
    path = tmp_path / f"results{suffix}"
    store = ResultStore(path)
    child = subprocess.Popen([sys.executable, "-c", _CHILD, str(path)])
    deadline = time.monotonic() + 120
    try:
        while len(store.done_keys()) < 3:
            assert child.poll() is None, "the sweep finished before it could be interrupted"
            assert time.monotonic() < deadline
            time.sleep(0.005)
        child.send_signal(signal.SIGKILL)
    finally:
        child.wait()
    assert child.returncode == -signal.SIGKILL
    kept = store.done_keys()
    assert 3 <= len(kept) < 40
    runs_before = store.read().groupby("task_key")["task_run"].first()
    resumed = run_sweep(_config(), path, progress=False)
    # every task finished before the kill was kept, not recomputed
    runs_after = store.read().groupby("task_key")["task_run"].first()
    pd.testing.assert_series_equal(runs_after[runs_before.index], runs_before)
    reference = run_sweep(_config(), None, progress=False)
    assert len(resumed) == len(reference) == 40 * 4 * 2
    pd.testing.assert_frame_equal(_sorted(resumed), _sorted(reference))


# -- the store: one corrupt record is an error naming it; a torn header resumes -------------
def _store_rows(key: str, n: int) -> list[dict]:
    rows = []
    for i in range(n):
        row = {name: (0.5 if kind == "float" else 0 if kind == "int" else "")
               for name, kind in COLUMNS.items()}
        row.update(task_key=key, task_rows=n, task_run="r1", wrench=i, status="optimal",
                   found=True, timing=False, optimum=float(i))
        rows.append(row)
    return rows


def test_junk_in_a_numeric_csv_cell_names_the_file_line_and_column(tmp_path):
    store = ResultStore(tmp_path / "r.csv")
    store.append(_store_rows("a", 2))
    lines = store.path.read_text().splitlines(keepends=True)
    header = lines[0].rstrip("\n").split(",")
    cells = lines[2].rstrip("\n").split(",")
    cells[header.index("optimum")] = "0.5x"
    lines[2] = ",".join(cells) + "\n"
    store.path.write_text("".join(lines))
    with pytest.raises(gb.InputError, match=r"r\.csv line 3: column 'optimum' holds '0\.5x'"):
        store.read()


def test_a_csv_torn_inside_its_header_is_resumed(tmp_path):
    path = tmp_path / "r.csv"
    path.write_text(",".join(COLUMNS)[:25])  # a crash while the first task was written
    store = ResultStore(path)
    assert store.read().empty and store.done_keys() == set()
    store.append(_store_rows("a", 2))
    assert len(store.read()) == 2 and store.done_keys() == {"a"}


def test_a_truncated_parquet_part_is_an_error_naming_it(tmp_path):
    store = ResultStore(tmp_path / "r.parquet")
    store.append(_store_rows("a", 2))
    part = next(store.path.glob("part-*.parquet"))
    part.write_bytes(part.read_bytes()[:40])
    with pytest.raises(gb.InputError, match=re.escape(part.name)):
        store.read()


def test_a_foreign_part_file_is_refused(tmp_path):
    store = ResultStore(tmp_path / "r.parquet")
    store.append(_store_rows("a", 2))
    pd.DataFrame({"x": [1, 2]}).to_parquet(store.path / "part-foreign.parquet")
    with pytest.raises(gb.InputError, match=r"part-foreign\.parquet is not a part"):
        store.read()
