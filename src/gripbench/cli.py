"""The ``gripbench`` command line: ``report``, ``compare``, ``bench``, and the study commands.

The commands that run one study (``flask``, ``speed``, ``batch-speed``, ``matrix``) are in
:mod:`gripbench.study_commands`; they store their tables as ``report`` does.

Examples::

    gripbench report --out reports            # run the studies, render (a few minutes)
    gripbench report --quick --out /tmp/r     # small settings (seconds)
    gripbench report --from reports --out r2  # render again from stored tables (seconds)
    gripbench report --from results.csv       # a report of any bench sweep
    gripbench compare reports r_other         # two runs: time ratios, optimum changes
    gripbench bench --scenario flask --J 4 8 16 --K 1 2 --out results.csv
    gripbench bench --config sweep.toml --out results.parquet
    gripbench bench --scenario random --m 3 10 --no-timing --executor processes --workers 2
    gripbench bench --plugin my_backend.py --scenario flask --methods polar_lp/mine socp
    gripbench flask --out reports             # the paper's Fig. 3 (PNG + CSV)
    gripbench solvers                         # installed solvers per formulation
    gripbench matrix --out reports            # the solver matrix (CSV + findings)
    gripbench speed --quick                   # the speed study on the flask, printed
    gripbench batch-speed --quick             # socp/batch against socp/clarabel
    gripbench warmup                          # compile the numba kernels ahead (minutes, once)

``bench`` resumes: run the same command again into the same ``--out`` and the tasks
already stored are skipped.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from gripbench.errors import GripbenchError

__all__ = ["build_parser", "main"]


def _add_progress(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")


def _sub(sub: Any, name: str, text: str, example: str, **kwargs: Any
         ) -> argparse.ArgumentParser:
    """Add a subcommand with its one-line help and an example (the end of its --help)."""
    return sub.add_parser(name, help=text, description=text[:1].upper() + text[1:] + ".",
                          epilog=f"example:\n  {example}",
                          formatter_class=argparse.RawDescriptionHelpFormatter, **kwargs)


def _rtol(text: str) -> float:
    """Parse ``--rtol``: a finite number >= 0."""
    from gripbench.report.compare import check_rtol

    try:
        return check_rtol(text)
    except GripbenchError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _study_names() -> list[str]:
    from gripbench.report import studies

    return [s.name for s in studies()]


def _report_parser(sub: Any) -> None:
    rep = _sub(sub, "report", "run the studies and render the Markdown report, or render one "
               "from stored tables (--from)", "gripbench report --quick --out /tmp/r")
    rep.add_argument("--out", default=None, help="output folder (default: reports, or the "
                                                 "--from folder)")
    rep.add_argument("--from", dest="source", default=None,
                     help="render only, from a report folder or a results .csv/.parquet")
    rep.add_argument("--quick", action="store_true", help="small settings (seconds)")
    rep.add_argument("--fresh", action="store_true",
                     help="replace the studies stored in --out (default: resume those with "
                          "the same configuration, refuse others)")
    rep.add_argument("--resume", action="store_true",
                     help="resume stored studies (the default; kept for old scripts)")
    rep.add_argument("--only", nargs="+", metavar="STUDY",
                     help="run only these studies: " + ", ".join(_study_names()))
    rep.add_argument("--force", action="store_true",
                     help="with --from: replace another report's files in --out (refused "
                          "by default, with the list of what would be replaced)")
    rep.add_argument("--plugin", action="append", dest="plugins", default=[],
                     metavar="MODULE_OR_FILE",
                     help="import a module or .py file first (repeatable): the backends it "
                          "registers run in every sweep of the report and in the "
                          "side-by-side comparison")
    rep.add_argument("--objects", type=int, default=None, metavar="N",
                     help="catalogue objects of the real-objects study (default 20; more "
                          "than the catalogue holds: all of it)")
    rep.add_argument("--format", dest="formats", default=None, metavar="FORMATS",
                     help="plot formats for print, comma-separated from png, pdf, svg, e.g. "
                          "png,pdf (then every plot at 300 dpi; default: PNG for the screen)")
    _add_progress(rep)


def _compare_parser(sub: Any) -> None:
    cmp = _sub(sub, "compare", "compare two runs (report folders or results tables)",
               "gripbench compare reports r_other --out compare.md")
    cmp.add_argument("a", help="first run (the reference): a report folder or a results "
                               ".csv/.parquet")
    cmp.add_argument("b", help="second run (same kinds)")
    cmp.add_argument("--out", default=None, help="Markdown file (default: compare.md); never "
                                                 "one of the inputs")
    cmp.add_argument("--rtol", type=_rtol, default=1e-6,
                     help="flag optima that moved by more than this (relative, finite, >= 0)")
    cmp.add_argument("--force", action="store_true",
                     help="compare runs whose sweeps ran with other settings (refused by "
                          "default; the differences head the comparison)")


def _bench_parser(sub: Any) -> None:
    bench = _sub(sub, "bench", "run a sweep and append its rows to a CSV/Parquet",
                 "gripbench bench --scenario flask --J 4 8 16 --K 1 2 --out results.csv")
    bench.add_argument("--config", type=Path, help="sweep TOML file (flags below override)")
    bench.add_argument("--plugin", action="append", dest="plugins", default=[],
                       metavar="MODULE_OR_FILE",
                       help="import a module or .py file first, here and in every worker "
                            "(repeatable; adds backends, scenarios, metrics)")
    bench.add_argument("--scenario", action="append", dest="scenarios",
                       help="scenario name (repeatable): flask, random, random-exact, file")
    bench.add_argument("--models", nargs="+",
                       help="contact models: linear, elliptical (flask, random); a random "
                            "scenario of a --config offers hard and mixed too with its own "
                            "models = [...]")
    bench.add_argument("--J", nargs="+", type=int, help="edges per ring")
    bench.add_argument("--K", nargs="+", type=int, help="rings (soft-elliptical only)")
    bench.add_argument("--methods", nargs="+",
                       help="formulation[/backend[/solver]] (default: all registered)")
    bench.add_argument("--reference", help="exact reference method (default socp/<default>)")
    bench.add_argument("--n-points", type=int, help="flask: points over one period")
    bench.add_argument("--m", nargs="+", type=int, help="random: numbers of fingers")
    bench.add_argument("--n-grasps", type=int, help="random: grasps per number of fingers")
    bench.add_argument("--n-wrenches", type=int, help="random: wrenches per grasp")
    bench.add_argument("--grasps", help="file: JSON/TOML grasp file")
    bench.add_argument("--wrenches", help="file: CSV/.npy wrench file")
    bench.add_argument("--seed", type=int, help="seed of the random scenarios")
    bench.add_argument("--modes", nargs="+", choices=("single", "batch"),
                       help="timing modes: single (one solve per wrench), batch (solve_many)")
    bench.add_argument("--no-timing", action="store_true",
                       help="accuracy only (allows the processes and dask executors)")
    bench.add_argument("--out", default="results.csv",
                       help="results .csv or .parquet (appended to; one bench at a time)")
    bench.add_argument("--executor", default="serial", choices=("serial", "processes", "dask"),
                       help="where tasks run: serial (in this process, needed for timing), "
                            "processes (a local pool), dask (a cluster)")
    bench.add_argument("--workers", type=int, help="worker processes (processes, local dask)")
    bench.add_argument("--scheduler", help="address of a running Dask scheduler "
                                           "(tcp://host:8786)")
    _add_progress(bench)


def _other_parsers(sub: Any) -> None:
    from gripbench.study_commands import add_study_parsers

    add_study_parsers(sub, _sub)
    _sub(sub, "solvers", "list the installed solvers of each formulation/backend",
         "gripbench solvers")
    _sub(sub, "warmup", "compile the numba kernels now (once per machine and version; "
         "otherwise the first command that needs them does) and print how long it took",
         "gripbench warmup")


def build_parser() -> argparse.ArgumentParser:
    """Return the ``gripbench`` argument parser (every subcommand and option)."""
    parser = argparse.ArgumentParser(
        prog="gripbench",
        description="Force analysis of multifingered grasps: benchmark sweeps and reports.",
        epilog="examples:" + __doc__.split("Examples::", 1)[1].split("``bench`` resumes")[0]
        .rstrip() if __doc__ else None,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _report_parser(sub)
    _compare_parser(sub)
    _bench_parser(sub)
    _other_parsers(sub)
    return parser


def _cmd_bench(args: argparse.Namespace) -> int:
    from gripbench.harness.metrics import error_summary, timing_summary
    from gripbench.harness.output_paths import check_not_an_input, sweep_inputs
    from gripbench.harness.row_metrics import metric_summary
    from gripbench.harness.sweep import run_sweep
    from gripbench.harness.sweep_flags import config_from_flags

    config = config_from_flags(args)
    check_not_an_input(args.out, sweep_inputs(config), "the sweep")
    frame = run_sweep(
        config, args.out, executor=args.executor, workers=args.workers,
        scheduler=args.scheduler, progress=False if args.no_progress else None,
    )
    print(f"{len(frame)} rows in {args.out}")
    print(f"exact reference: {getattr(config.resolved_reference(), 'label', 'none')}")
    errors = error_summary(frame, by=("scenario", "model", "J", "K"))
    if not errors.empty:
        print(errors[["scenario", "model", "J", "K", "n", "median", "max"]].to_string(
            index=False))
    if config.timing:
        times = timing_summary(frame, by=("scenario", "model", "method"))
        if not times.empty:
            print(times[["scenario", "model", "method", "mode", "n", "success", "median_us",
                         "sgm_us"]].to_string(index=False))
    extra = metric_summary(frame)
    if not extra.empty:
        print("per-row metrics (mean):")
        print(extra.to_string(index=False))
    # a crashed task, or a method the sweep's own settings made impossible to build (a
    # misspelled option or solver); a grasp a method refuses (not force-closure) is a result
    bad_input = frame["message"].astype(str).str.match(
        r"(InputError|UnknownNameError|SolverNotFoundError):")
    failed = frame[(frame["status"] == "error") | ((frame["status"] == "build_error") & bad_input)]
    if not failed.empty:
        first = failed.iloc[0]
        print(f"gripbench: error: {failed['task_key'].nunique()} of {frame['task_key'].nunique()} "
              f"tasks failed (first: {first['case']} {first['model']} {first['method']}: "
              f"{first['message']})", file=sys.stderr)
        return 1
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from gripbench.harness.output_paths import check_writable_folder
    from gripbench.plugins.loading import load_plugins

    load_plugins(args.plugins)  # before the study names are checked: a plugin may add one
    _check_only(args.only)
    if args.out is not None or args.source is None:
        check_writable_folder(args.out or "reports", "report folder")
    if args.source is not None:
        from gripbench.report import render_report

        render_report(args.source, args.out, args.formats, force=args.force)
        return 0
    from gripbench.report import write_report

    if args.objects is not None:
        from gripbench.studies.real_objects import set_n_objects

        set_n_objects(args.objects)
    write_report(args.out or "reports", quick=args.quick, fresh=args.fresh,
                 progress=False if args.no_progress else None, only=args.only,
                 formats=args.formats)
    return 0


def _check_only(only: list[str] | None) -> None:
    """Every name given to ``--only`` must be a registered study."""
    names = _study_names()
    unknown = [n for n in only or [] if n not in names]
    if unknown:
        raise GripbenchError(f"no study named {', '.join(map(repr, unknown))}; the studies: "
                             f"{', '.join(names)}")


def _cmd_compare(args: argparse.Namespace) -> int:
    from gripbench.report.compare import compare_command

    out = Path(args.out or "compare.md")
    print(compare_command(args.a, args.b, out, rtol=args.rtol, force=args.force))
    print(f"\nwritten to {out}")
    return 0


#: Exit code when stdout's reader went away (``gripbench ... | head``): 128 + SIGPIPE, as
#: a shell reports a command a broken pipe stopped.
SIGPIPE_EXIT = 141


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``gripbench`` command."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        try:
            return _run(argv)
        finally:  # in here, so that a reader gone (| head) is seen here, not at exit
            sys.stdout.flush()
    except BrokenPipeError:
        _stdout_to_devnull()
        return SIGPIPE_EXIT


def _stdout_to_devnull() -> None:
    """Point stdout at ``os.devnull``: the interpreter's last flush then has no pipe to fail."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # replaced by a non-file (captured)
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, fd)
    os.close(devnull)


def _run(argv: list[str]) -> int:
    """Run one command; gripbench's errors and Ctrl-C become messages and exit codes."""
    try:
        if argv[:2] == ["speed", "--"]:  # ``gripbench speed -- --quick``: the old spelling
            argv = ["speed", *argv[2:]]
        args = build_parser().parse_args(argv)
        if args.command == "report":
            return _cmd_report(args)
        if args.command == "compare":
            return _cmd_compare(args)
        if args.command == "bench":
            return _cmd_bench(args)
        if args.command == "solvers":
            from gripbench.programs.solvers import format_solver_table

            print(format_solver_table())
            return 0
        if args.command == "warmup":
            from gripbench.kernel_warmup import warmup_command

            return warmup_command()
        from gripbench.study_commands import STUDY_COMMANDS

        return STUDY_COMMANDS[args.command](args)
    except GripbenchError as exc:
        print(f"gripbench: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("gripbench: interrupted; finished rows are kept; run the same command again "
              "to resume", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
