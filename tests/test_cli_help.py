"""The command line explains itself: help for every option, an example per subcommand."""

from __future__ import annotations

import argparse
import subprocess
import sys

import pytest

from gripbench.cli import build_parser, main
from gripbench.report import studies


def _subcommands() -> dict[str, argparse.ArgumentParser]:
    action = next(a for a in build_parser()._actions
                  if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


SUBCOMMANDS = sorted(_subcommands())


def test_every_subcommand_is_listed():
    assert {"report", "compare", "bench", "flask", "speed", "solvers", "matrix",
            "warmup"} <= set(SUBCOMMANDS)


@pytest.mark.parametrize("name", SUBCOMMANDS)
def test_every_option_of_every_subcommand_has_help(name):
    parser = _subcommands()[name]
    for action in parser._actions:
        assert action.help and action.help.strip(), (name, action.option_strings or
                                                     action.dest)


@pytest.mark.parametrize("name", SUBCOMMANDS)
def test_every_subcommand_shows_an_example(name):
    epilog = _subcommands()[name].epilog or ""
    assert f"gripbench {name}" in epilog.split("example:", 1)[1]


def test_report_help_lists_the_study_names():
    text = _subcommands()["report"].format_help()
    for study in studies():
        assert study.name in text


def test_an_unknown_study_is_an_error_listing_the_studies(tmp_path, capsys):
    assert main(["report", "--only", "geometri", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "no study named 'geometri'" in err
    assert all(s.name in err for s in studies())
    assert not any(tmp_path.iterdir())


@pytest.mark.slow
def test_the_real_command_prints_its_examples():
    done = subprocess.run([sys.executable, "-m", "gripbench.cli", "compare", "--help"],
                          capture_output=True, text=True, check=True)
    assert "example:" in done.stdout and "gripbench compare" in done.stdout
    assert "--rtol" in done.stdout and "finite" in done.stdout


@pytest.mark.slow
def test_speed_help_has_help_for_every_option_and_an_example():
    """``gripbench speed`` parses its own flags: its help is the one a user sees."""
    done = subprocess.run([sys.executable, "-m", "gripbench.cli", "speed", "--help"],
                          capture_output=True, text=True, check=True)
    options, _, example = done.stdout.partition("example:")
    assert "gripbench speed --quick" in example
    for flag in ("-J J", "-K K", "--n-points", "--repeats", "--model", "--scaling", "--out"):
        line = next(ln for ln in options.splitlines() if ln.strip().startswith(flag))
        rest = line.strip()[len(flag):].strip()
        following = options.split(line, 1)[1].splitlines()[1].strip() if not rest else rest
        assert following and not following.startswith("-"), flag
