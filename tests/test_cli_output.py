"""Where the commands write: a stdout whose reader is gone, an ``--out`` that cannot be written.

``gripbench ... | head -1`` ended in a ``BrokenPipeError`` traceback once ``head`` had its
line; the commands run in a subprocess whose stdout's reader is gone before they print (what
``head`` does after its first line, without the race of when it exits). An ``--out`` that
cannot be written is an error before any work.
"""

from __future__ import annotations

import signal
import subprocess
import sys

import pytest

SIGPIPE_EXIT = 128 + signal.SIGPIPE  # what a shell reports for a command a pipe stopped

BENCH = ["bench", "--scenario", "flask", "--n-points", "2", "--J", "4", "--K", "1",
         "--methods", "polar_lp", "--no-progress"]


@pytest.mark.slow
@pytest.mark.parametrize("command", [["solvers"], BENCH], ids=["solvers", "bench"])
def test_a_reader_gone_from_stdout_ends_quietly(command, tmp_path):
    args = [*command, "--out", str(tmp_path / "r.csv")] if command is BENCH else command
    proc = subprocess.Popen([sys.executable, "-m", "gripbench.cli", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()  # the reader is gone before anything is printed
    err = proc.stderr.read()
    proc.stderr.close()
    assert proc.wait(timeout=120) == SIGPIPE_EXIT
    assert err == ""  # no traceback, no "Exception ignored"
    if command is BENCH:  # the work was done and kept: only the summary had nowhere to go
        assert (tmp_path / "r.csv").stat().st_size > 0


def _a_file(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder\n")
    return blocker


@pytest.mark.parametrize(("command", "work"), [
    (["bench", "--scenario", "flask", "--n-points", "2", "--J", "4", "--K", "1",
      "--methods", "polar_lp", "--no-progress", "--out", "{out}/r.csv"],
     "gripbench.harness.sweep.make_executor"),
    (["flask", "--n-points", "2", "--out", "{out}"],
     "gripbench.study_commands.reproduce_fig3"),
    (["report", "--quick", "--no-progress", "--out", "{out}"], "gripbench.report.write_report"),
    (["speed", "--quick", "--out", "{out}"], "gripbench.studies.speed.flask_speed_ratio"),
], ids=["bench", "flask", "report", "speed"])
def test_an_unwritable_out_is_an_error_before_any_work(command, work, tmp_path, monkeypatch,
                                                       capsys):
    from gripbench import cli

    started = []
    monkeypatch.setattr(work, lambda *a, **k: started.append(a) or pytest.fail("work began"))
    out = _a_file(tmp_path) / "sub"  # under a regular file: no one can create it
    args = [a.replace("{out}", str(out)) for a in command]
    code = cli.main(args)
    assert code == 2
    assert started == []
    err = capsys.readouterr().err
    assert "cannot write to the" in err or "is a file, not a folder" in err
