"""What ``report --from`` and ``compare`` read and write.

Inputs are never overwritten, damaged inputs are named, Parquet is read, another report is
replaced only with ``--force``, rendered folders stand alone, environments are recorded and
compared.
"""

from __future__ import annotations

import json
import os
import re
import shutil

import pandas as pd
import pytest

from gripbench.cli import main
from gripbench.harness.environment import environment
from gripbench.report import write_report


def _bench(out, *extra: str) -> list[str]:
    return ["bench", "--scenario", "flask", "--n-points", "3", "--J", "4", "--K", "1",
            "--methods", "primal_lp/highs", "polar_lp/highs", "--reference", "socp/clarabel",
            "--no-progress", "--out", str(out), *extra]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Two small bench runs of one configuration (CSV and Parquet) and one of another."""
    root = tmp_path_factory.mktemp("runs")
    paths = {"csv": root / "a.csv", "parquet": root / "b.parquet", "other": root / "c.csv"}
    assert main(_bench(paths["csv"])) == 0
    assert main(_bench(paths["parquet"])) == 0
    assert main(_bench(paths["other"], "--J", "4", "8")) == 0
    return paths


@pytest.fixture(scope="module")
def folder(tmp_path_factory, runs):
    """Build a report folder: two cheap studies, and a sweeps study holding a bench's rows."""
    out = tmp_path_factory.mktemp("report")
    write_report(out, quick=True, only=["degenerate", "geometry"], progress=False)
    for suffix in ("", ".sweeps.json", ".environment.json"):
        shutil.copy(f"{runs['csv']}{suffix}", out / f"results.csv{suffix}")
    manifest = json.loads((out / "manifest.json").read_text())
    manifest["studies"]["sweeps"] = {"config": {"quick": True}, "complete": True,
                                     "tables": ["results"]}
    (out / "manifest.json").write_text(json.dumps(manifest))
    assert main(["report", "--from", str(out)]) == 0
    return out


def _copy(folder, tmp_path):
    dest = tmp_path / "copy"
    shutil.copytree(folder, dest)
    return dest


# -- no command writes over its input -------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("target", ["csv", "parquet", "parquet-part", "folder-results"])
def test_compare_never_writes_over_an_input(runs, folder, tmp_path, target, capsys):
    a, b = shutil.copy(runs["csv"], tmp_path / "a.csv"), runs["parquet"]
    out = {"csv": a, "parquet": b, "parquet-part": b / "compare.md",
           "folder-results": folder / "results.csv"}[target]
    second = folder if target == "folder-results" else b
    before = (folder / "results.csv").read_bytes()
    assert main(["compare", str(a), str(second), "--out", str(out)]) == 2
    assert "which the comparison reads" in capsys.readouterr().err
    assert (folder / "results.csv").read_bytes() == before
    assert pd.read_csv(a).shape[0] == 12  # the CSV still holds its rows
    assert not (b / "compare.md").exists()


def test_compare_onto_its_second_input_says_so(runs, tmp_path, capsys):
    b = shutil.copy(runs["csv"], tmp_path / "b.csv")
    assert main(["compare", str(runs["csv"]), str(b), "--out", str(b)]) == 2
    err = capsys.readouterr().err
    assert "which the comparison reads" in err and "Traceback" not in err
    assert len(pd.read_csv(b)) == 12


@pytest.mark.parametrize("where", ["folder", "under-a-file", "read-only"])
def test_compare_out_that_cannot_be_written_is_a_clear_error(runs, tmp_path, where, capsys):
    if where == "read-only" and os.geteuid() == 0:
        pytest.skip("root writes anywhere")
    locked = tmp_path / "locked"
    locked.mkdir()
    (tmp_path / "plain").write_text("x")
    out = {"folder": tmp_path, "under-a-file": tmp_path / "plain" / "c.md",
           "read-only": locked / "c.md"}[where]
    locked.chmod(0o500)
    try:
        assert main(["compare", str(runs["csv"]), str(runs["parquet"]), "--out",
                     str(out)]) == 2
    finally:
        locked.chmod(0o700)
    err = capsys.readouterr().err
    assert err.startswith("gripbench: error:") and "comparison file" in err, err


@pytest.mark.parametrize("rtol", ["-1", "nan", "inf", "-inf", "x"])
def test_compare_rtol_must_be_finite_and_not_negative(runs, rtol, capsys):
    with pytest.raises(SystemExit) as done:
        main(["compare", str(runs["csv"]), str(runs["parquet"]), f"--rtol={rtol}"])
    assert done.value.code == 2
    assert "rtol must be" in capsys.readouterr().err


def test_bench_never_appends_to_its_wrench_file(tmp_path, capsys):
    grasps = tmp_path / "g.json"
    grasps.write_text('{"model": {"type": "hard", "mu": 0.5}, "contacts": ['
                      '{"position": [1, 0, 0], "normal": [-1, 0, 0]},'
                      '{"position": [-1, 0, 0], "normal": [1, 0, 0]}]}')
    wrenches = tmp_path / "w.csv"
    wrenches.write_text("0,0,0,0,0,0\n")
    code = main(["bench", "--scenario", "file", "--grasps", str(grasps), "--wrenches",
                 str(wrenches), "--J", "4", "--K", "1", "--methods", "primal_lp/highs",
                 "--reference", "socp/clarabel", "--no-progress", "--out", str(wrenches)])
    assert code == 2
    assert "which the sweep reads" in capsys.readouterr().err
    assert wrenches.read_text() == "0,0,0,0,0,0\n"


# -- Parquet --------------------------------------------------------------------------------
def test_compare_reads_parquet_and_csv_alike(runs, tmp_path, capsys):
    out = tmp_path / "c.md"
    assert main(["compare", str(runs["csv"]), str(runs["parquet"]), "--out", str(out)]) == 0
    text = out.read_text()
    assert "4 (case, method, J, K, mode) rows in common" in text


def test_report_renders_from_a_parquet_table(runs, tmp_path):
    assert main(["report", "--from", str(runs["parquet"]), "--out", str(tmp_path)]) == 0
    text = (tmp_path / "report.md").read_text()
    assert "## The sweep in b.parquet" in text and "12 rows" in text


# -- damaged report folders -----------------------------------------------------------------
def _damage(folder, how):
    manifest = json.loads((folder / "manifest.json").read_text())
    if how == "manifest-list":
        (folder / "manifest.json").write_text("[1, 2]")
        return "manifest.json must hold a JSON object, got a list"
    if how == "study-int":
        manifest["studies"]["geometry"] = 7
        (folder / "manifest.json").write_text(json.dumps(manifest))
        return "study 'geometry' must be an object"
    if how == "binary-table":
        (folder / "geometry.csv").write_bytes(bytes(range(256)) * 8)
        return "geometry.csv"
    if how == "empty-results":
        (folder / "results.csv").write_text("")
        return "results.csv holds no result rows"
    if how == "geometry-columns":
        pd.DataFrame({"x": [1, 2]}).to_csv(folder / "geometry.csv", index=False)
        return "is missing from geometry"
    if how == "empty-table":
        (folder / "degenerate_face.csv").write_text("")
        return "degenerate_face.csv (a table of the study 'degenerate') is empty"
    raise AssertionError(how)


@pytest.mark.parametrize("how", ["manifest-list", "study-int", "binary-table",
                                 "empty-results", "geometry-columns", "empty-table"])
def test_a_damaged_report_folder_is_a_clear_error(folder, tmp_path, how, capsys):
    src = _copy(folder, tmp_path)
    words = _damage(src, how)
    assert main(["report", "--from", str(src), "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("gripbench: error:") and words in err, err


def test_a_table_cut_inside_its_first_task_names_the_task(runs, tmp_path, capsys):
    cut = tmp_path / "cut.csv"
    lines = runs["csv"].read_text().splitlines(keepends=True)
    cut.write_text("".join(lines[:3]) + lines[3][:20])  # header, two rows, a torn third
    assert main(["report", "--from", str(cut)]) == 2
    err = capsys.readouterr().err
    assert "was cut short after 2 of its 6 rows" in err and "last line is torn" in err
    task = lines[1].split(",")[0]
    assert task in err


# -- another report is replaced only with --force ---------------------------------------------
@pytest.mark.slow
def test_a_table_rendered_into_a_report_folder_needs_force(folder, runs, tmp_path, capsys):
    dest = _copy(folder, tmp_path)
    before = (dest / "report.md").read_text()
    assert main(["report", "--from", str(runs["csv"]), "--out", str(dest)]) == 2
    err = capsys.readouterr().err
    assert "would replace" in err and "report.md" in err and "manifest.json" in err
    assert "--force" in err
    assert (dest / "report.md").read_text() == before
    assert not any(p.name.startswith(".gripbench-render") for p in dest.iterdir())
    assert main(["report", "--from", str(runs["csv"]), "--out", str(dest), "--force"]) == 0
    assert "## The sweep in a.csv" in (dest / "report.md").read_text()
    # its own report now: rendered again from the same table without --force
    assert main(["report", "--from", str(runs["csv"]), "--out", str(dest)]) == 0


def test_rendering_never_writes_over_its_own_table(runs, tmp_path, capsys):
    own = tmp_path / "timing_summary.csv"  # the name of a table the report derives
    shutil.copy(runs["csv"], own)
    before = own.read_bytes()
    assert main(["report", "--from", str(own), "--force"]) == 2
    assert "which the report reads" in capsys.readouterr().err
    assert own.read_bytes() == before


@pytest.mark.slow
def test_a_folder_renders_in_place_again(folder, tmp_path):
    dest = _copy(folder, tmp_path)
    assert main(["report", "--from", str(dest)]) == 0
    assert main(["report", "--from", str(dest), "--out", str(dest)]) == 0


# -- self-contained folders, environments ---------------------------------------------------
def _links(report):
    return set(re.findall(r"\]\(([^)#\s]+)\)", report.read_text()))


@pytest.mark.slow
def test_a_folder_rendered_elsewhere_stands_alone(folder, tmp_path, capsys):
    dest = tmp_path / "r2"
    assert main(["report", "--from", str(folder), "--out", str(dest)]) == 0
    missing = [link for link in _links(dest / "report.md") if not (dest / link).exists()]
    assert not missing
    manifest = json.loads((dest / "manifest.json").read_text())
    assert manifest["rendered_from"] == str(folder.resolve())
    assert (dest / "results.csv").read_bytes() == (folder / "results.csv").read_bytes()
    assert main(["compare", str(folder), str(dest), "--out", str(tmp_path / "c.md")]) == 0
    assert main(["report", "--from", str(dest), "--out", str(tmp_path / "r3")]) == 0


@pytest.mark.slow
def test_a_report_of_a_bench_table_records_its_environment(runs, tmp_path):
    assert main(["report", "--from", str(runs["csv"]), "--out", str(tmp_path)]) == 0
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    env = manifest["environment"]
    assert env["versions"]["numba"] not in ("", None)
    assert manifest["sweeps"]["sweep"]["J"] == [4]
    text = (tmp_path / "report.md").read_text()
    head = text.split("**Studies", 1)[0]
    assert "| cpu | None |" not in head and "not recorded" not in head
    assert f"| numba | {env['versions']['numba']} |" in head
    assert not [link for link in _links(tmp_path / "report.md")
                if not (tmp_path / link).exists()]


def test_the_environment_lists_numba_and_every_solver():
    versions = environment()["versions"]
    for name in ("numba", "highspy", "clarabel", "osqp", "ecos", "scs", "qoco", "daqp",
                 "proxsuite", "piqp", "quadprog", "cvxpy", "qpsolvers"):
        assert name in versions


def test_compare_refuses_other_configurations_unless_forced(runs, tmp_path, capsys):
    out = tmp_path / "c.md"
    assert main(["compare", str(runs["csv"]), str(runs["other"]), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "J [4] in A, [4, 8] in B" in err and "--force" in err
    assert not out.exists()
    assert main(["compare", str(runs["csv"]), str(runs["other"]), "--out", str(out),
                 "--force"]) == 0
    text = out.read_text()
    assert "configurations differ" in text and "J [4] in A, [4, 8] in B" in text


def test_compare_shows_what_differs_in_the_environment(runs, tmp_path):
    other = tmp_path / "b.parquet"
    shutil.copytree(runs["parquet"], other)
    for suffix in (".sweeps.json", ".environment.json"):
        shutil.copy(f"{runs['parquet']}{suffix}", f"{other}{suffix}")
    env_path = tmp_path / "b.parquet.environment.json"
    envs = json.loads(env_path.read_text())
    envs["sweep"]["versions"]["numba"] = "0.0-other"
    envs["sweep"]["cpu"] = "another machine"
    env_path.write_text(json.dumps(envs))
    out = tmp_path / "c.md"
    assert main(["compare", str(runs["csv"]), str(other), "--out", str(out)]) == 0
    text = out.read_text()
    section = text.split("Environment: what differs", 1)[1].split("**Per scenario", 1)[0]
    assert "| numba |" in section and "0.0-other" in section
    assert "another machine" in section and "| date |" not in section
