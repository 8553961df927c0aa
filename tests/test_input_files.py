"""Wrench and grasp files: no input loses data, a bad one is an error that names the problem.

A first data row with a typo, or a file that starts with a UTF-8 byte-order mark (as
spreadsheet programs write), must never be taken for a header and dropped; a file that is
not six comma-separated numbers a row says what is wrong with it.
"""

from __future__ import annotations

import numpy as np
import pytest

import gripbench as gb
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


@pytest.mark.parametrize(("text", "words"), [
    ("fx,fy,fz,tx,ty\n1,2,3,4,5,6\n", "header has 5 column"),
    ("1 2 3 4 5 6\n", "separate the six numbers with commas"),
    ("1;2;3;4;5;6\n", "separate the six numbers with commas"),
    ("1,2,3,4,5,6,\n", "trailing comma"),
    ("1,2,3,4,5\n", "expected 6 comma-separated numbers, got 5"),
])
def test_wrench_csv_diagnostics_name_the_problem(tmp_path, text, words):
    path = tmp_path / "w.csv"
    path.write_text(text)
    with pytest.raises(gb.InputError, match=words):
        load_wrenches(path)


def test_npy_of_objects_is_refused(tmp_path):
    path = tmp_path / "w.npy"
    np.save(path, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    with pytest.raises(gb.InputError, match="numeric"):
        load_wrenches(path)
