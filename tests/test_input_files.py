"""Group 6 of the hostile-input review: no input loses data or becomes unreadable.

Wrench files: a first data row with a typo, or a file that starts with a UTF-8 byte-order
mark (as spreadsheet programs write), must never be taken for a header and dropped. Result
stores: one corrupt record is an error naming the file and the record, a CSV torn inside its
header resumes, a foreign part file is refused.
"""

from __future__ import annotations

import re

import numpy as np
import pandas as pd
import pytest

import gripbench as gb
from gripbench.harness.columns import COLUMNS
from gripbench.harness.store import ResultStore
from gripbench.scenarios.files import load_wrenches

ROWS = np.array([[0.1, 0.0, -0.98, 0.0, -0.65, 0.0], [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]])


def _csv(rows: np.ndarray) -> str:
    return "".join(",".join(repr(float(v)) for v in row) + "\n" for row in rows)


def test_bom_file_keeps_its_first_row(tmp_path):
    path = tmp_path / "w.csv"
    path.write_bytes(b"\xef\xbb\xbf" + _csv(ROWS).encode())
    np.testing.assert_array_equal(load_wrenches(path), ROWS)


def test_bom_file_with_header_keeps_every_row(tmp_path):
    path = tmp_path / "w.csv"
    path.write_bytes(b"\xef\xbb\xbffx,fy,fz,tx,ty,tz\r\n" + _csv(ROWS).encode())
    np.testing.assert_array_equal(load_wrenches(path), ROWS)


def test_typo_in_the_first_row_is_an_error_not_a_header(tmp_path):
    path = tmp_path / "w.csv"
    path.write_text("0.1,0,-0.98,0,-O.65,0\n" + _csv(ROWS[1:]))
    with pytest.raises(gb.InputError, match=r"line 1: not a number: '-O.65'"):
        load_wrenches(path)


def test_quoted_cells_and_comments_are_read(tmp_path):
    path = tmp_path / "w.csv"
    path.write_text('# exported\n"fx","fy","fz","tx","ty","tz"\n'
                    + "".join(",".join(f'"{float(v)!r}"' for v in row) + "\n" for row in ROWS))
    np.testing.assert_array_equal(load_wrenches(path), ROWS)


def test_unknown_keys_in_a_grasp_file_are_refused(tmp_path):
    path = tmp_path / "g.json"
    path.write_text('{"model": {"type": "hard", "mu": 0.5}, "contacts": ['
                    '{"position": [1, 0, 0], "normal": [-1, 0, 0], "tangnet": [0, 0, 1]}]}')
    with pytest.raises(gb.InputError, match="'tangnet'"):
        gb.scenarios.files.load_grasps(path)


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
