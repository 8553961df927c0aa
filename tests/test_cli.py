"""The gripbench command line."""

from __future__ import annotations

import subprocess
import sys

import pandas as pd
import pytest

from gripbench.cli import main


def _bench(tmp_path, *extra: str) -> list[str]:
    return ["bench", "--scenario", "flask", "--n-points", "3", "--J", "4", "8", "--K", "1",
            "--methods", "primal_lp/highs", "polar_lp/highs", "--reference", "socp/clarabel",
            "--no-progress", *extra]


@pytest.mark.slow
def test_bench_writes_and_resumes(tmp_path, capsys):
    out = tmp_path / "r.csv"
    assert main(_bench(tmp_path, "--out", str(out))) == 0
    first = pd.read_csv(out)
    assert len(first) == 2 * 3 * 2 + 1 * 3 * 2 * 2  # linear: J 4, 8; elliptical: J 4, 8, K 1
    assert main(_bench(tmp_path, "--out", str(out))) == 0  # resume: nothing left to do
    pd.testing.assert_frame_equal(pd.read_csv(out), first)
    assert "rows in" in capsys.readouterr().out


def test_bench_refuses_distributed_timing(tmp_path, capsys):
    code = main(_bench(tmp_path, "--out", str(tmp_path / "r.csv"), "--executor", "processes"))
    assert code == 2
    assert "timing" in capsys.readouterr().err


@pytest.mark.slow
def test_bench_from_a_config_file(tmp_path):
    config = tmp_path / "sweep.toml"
    config.write_text(
        'J = [4]\nK = [1, 2]\nmethods = ["primal_lp/highs"]\nreference = "socp/clarabel"\n'
        'timing = false\n[[scenarios]]\nname = "random"\nm = [3]\nn_grasps = 2\n'
        'n_wrenches = 2\nmodels = ["elliptical"]\n'
    )
    out = tmp_path / "r.parquet"
    assert main(["bench", "--config", str(config), "--out", str(out), "--no-progress"]) == 0
    frame = pd.read_parquet(out)
    assert len(frame) == 2 * 2 * 2  # grasps x wrenches x K
    assert not frame["timing"].any()


def test_bench_needs_a_scenario(capsys):
    assert main(["bench", "--no-progress"]) == 2
    assert "scenario" in capsys.readouterr().err


@pytest.mark.slow
def test_flask_figure(tmp_path):
    assert main(["flask", "--out", str(tmp_path), "--model", "linear", "--n-points", "20"]) == 0
    assert (tmp_path / "flask_fig3_linear.png").stat().st_size > 1000


@pytest.mark.slow
def test_console_script_help():
    done = subprocess.run([sys.executable, "-m", "gripbench.cli", "--help"],
                          capture_output=True, text=True, check=True)
    for command in ("report", "bench", "flask", "speed"):
        assert command in done.stdout


def test_speed_passes_its_arguments_through(capsys):
    with pytest.raises(SystemExit) as done:
        main(["speed", "--help"])
    assert done.value.code == 0
    assert "--scaling" in capsys.readouterr().out
