"""The ``gripbench`` command line: ``report``, ``compare``, ``bench``, ``flask``, ``speed``.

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

``bench`` resumes: run the same command again into the same ``--out`` and the tasks
already stored are skipped.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from .errors import GripbenchError

__all__ = ["main"]


def _add_progress(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="gripbench",
        description="Force analysis of multifingered grasps: benchmark sweeps and reports.",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    rep = sub.add_parser("report", help="run the studies and render the Markdown report, or "
                                        "render one from stored tables (--from)")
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
    rep.add_argument("--only", nargs="+", help="run only these studies")
    _add_progress(rep)

    cmp = sub.add_parser("compare", help="compare two runs (report folders or results tables)")
    cmp.add_argument("a", help="first run (the reference)")
    cmp.add_argument("b", help="second run")
    cmp.add_argument("--out", default=None, help="Markdown file (default: compare.md)")
    cmp.add_argument("--rtol", type=float, default=1e-6,
                     help="flag optima that moved by more than this (relative)")

    bench = sub.add_parser("bench", help="run a sweep and append its rows to a CSV/Parquet")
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
    bench.add_argument("--out", default="results.csv", help="results .csv or .parquet")
    bench.add_argument("--executor", default="serial", choices=("serial", "processes", "dask"))
    bench.add_argument("--workers", type=int, help="worker processes")
    bench.add_argument("--scheduler", help="address of a running Dask scheduler")
    _add_progress(bench)

    flask = sub.add_parser("flask", help="the paper's Fig. 3 (PNG + CSV), the report's figure: "
                                         "polar LP with the exact SOCP dashed")
    flask.add_argument("--out", default="reports")
    flask.add_argument("--model", choices=("linear", "elliptical"), action="append",
                       help="soft-finger model(s) (default: both)")
    flask.add_argument("--J", type=int, default=10)
    flask.add_argument("--K", type=int, default=1)
    flask.add_argument("--n-points", type=int, default=300)

    sub.add_parser("speed", help="the speed study (gripbench.speed; its own options)",
                   add_help=False)
    sub.add_parser("solvers", help="list the installed solvers of each formulation/backend")
    matrix = sub.add_parser(
        "matrix", help="objective x formulation x backend/solver matrix (solver_matrix.csv)"
    )
    matrix.add_argument("--out", default="reports")
    matrix.add_argument("--quick", action="store_true", help="fewer wrenches and grasps")
    matrix.add_argument("--J", type=int, default=8)
    matrix.add_argument("--K", type=int, default=2)
    matrix.add_argument("--kept-osqp", type=int, default=0, metavar="N",
                        help="also time qp/osqp beside qp/qpsolvers+OSQP (eps 1e-3, "
                             "polishing) along the N-point flask trajectory (elliptical, "
                             "J=16, K=4): kept_osqp.csv")
    return parser


_SCENARIO_FLAGS = {
    "flask": {"n_points": "n_points"},
    "random": {"m": "m", "n_grasps": "n_grasps", "n_wrenches": "n_wrenches"},
    "random-exact": {"m": "m", "n_grasps": "n_grasps", "n_wrenches": "n_wrenches"},
    "file": {"grasps": "grasps", "wrenches": "wrenches"},
}


def _bench_config(args: argparse.Namespace):
    from dataclasses import replace

    from .harness.sweep import (
        ScenarioSpec,
        SweepConfig,
        load_config,
        parse_methods,
    )
    from .harness.tasks import Method
    from .plugins import load_plugins

    plugins = load_plugins(args.plugins)  # first: methods and scenarios may be theirs
    config = load_config(args.config, plugins=plugins) if args.config else None
    if args.scenarios:
        specs = []
        for name in args.scenarios:
            params = {
                key: getattr(args, flag)
                for flag, key in _SCENARIO_FLAGS.get(name, {}).items()
                if getattr(args, flag) is not None
            }
            specs.append(ScenarioSpec.make(name, **params))
        scenarios = tuple(specs)
    elif config is not None:
        scenarios = config.scenarios
    else:
        raise GripbenchError("name a --scenario (flask, random, file) or give a --config")
    config = config or SweepConfig(scenarios)
    changes: dict = {"scenarios": scenarios,
                     "plugins": tuple(dict.fromkeys((*plugins, *config.plugins)))}
    if args.models:
        changes["models"] = tuple(args.models)
    if args.J:
        changes["J"] = tuple(args.J)
    if args.K:
        changes["K"] = tuple(args.K)
    if args.methods:
        changes["methods"] = parse_methods(args.methods)
    if args.reference:
        changes["reference"] = Method.parse(args.reference)
    if args.seed is not None:
        changes["seed"] = args.seed
    if args.no_timing:
        changes["timing"] = False
    if args.modes:
        changes["modes"] = tuple(args.modes)
    return replace(config, **changes)


def _cmd_bench(args: argparse.Namespace) -> int:
    from .harness.metrics import error_summary, timing_summary
    from .harness.sweep import run_sweep
    from .row_metrics import metric_summary

    config = _bench_config(args)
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


def _cmd_flask(args: argparse.Namespace) -> int:
    from .flask_figure import reproduce_fig3
    from .output_paths import check_writable_folder
    from .validation import check_resolution

    check_resolution(args.J, args.K)
    if args.n_points < 1:
        raise GripbenchError(f"--n-points must be at least 1, got {args.n_points}")
    check_writable_folder(args.out)
    for model in args.model or ["linear", "elliptical"]:
        paths = reproduce_fig3(args.out, model=model, J=args.J, K=args.K,
                               n_points=args.n_points)
        print(f"{model}: {paths['png']} {paths['csv']}")
    return 0


def _cmd_matrix(args: argparse.Namespace) -> int:
    import pandas as pd

    from .output_paths import check_writable_folder
    from .solver_matrix import kept_osqp_comparison, matrix_findings, write_solver_matrix
    from .validation import check_resolution

    check_resolution(args.J, args.K)  # before any work
    if args.kept_osqp < 0:
        raise GripbenchError(f"--kept-osqp must be >= 0, got {args.kept_osqp}")
    check_writable_folder(args.out)
    path = write_solver_matrix(args.out, quick=args.quick, J=args.J, K=args.K)
    table = pd.read_csv(path)
    print(table.to_string(index=False))
    print("\n".join(matrix_findings(table)))
    print(f"written: {path}")
    if args.kept_osqp > 0:
        kept = kept_osqp_comparison(n_points=args.kept_osqp)
        kept_path = Path(args.out) / "kept_osqp.csv"
        kept.to_csv(kept_path, index=False)
        print(kept.to_string(index=False))
        print(f"written: {kept_path}")
    return 0


def _cmd_speed(rest: list[str]) -> int:
    from .speed_report import main as speed_main

    return int(speed_main(rest) or 0)


def _cmd_report(args: argparse.Namespace) -> int:
    from .output_paths import check_writable_folder

    if args.out is not None or args.source is None:
        check_writable_folder(args.out or "reports", "report folder")
    if args.source is not None:
        from .report import render_report

        render_report(args.source, args.out)
        return 0
    from .report import write_report

    write_report(args.out or "reports", quick=args.quick, fresh=args.fresh,
                 progress=False if args.no_progress else None, only=args.only)
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    from .report.compare import compare_markdown, compare_results, load_results

    table = compare_results(load_results(args.a), load_results(args.b), rtol=args.rtol)
    text = compare_markdown(table, args.a, args.b, args.rtol)
    out = Path(args.out or "compare.md")
    out.write_text(text + "\n")
    print(text)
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
        if argv[:1] == ["speed"]:  # everything after it belongs to gripbench.speed
            return _cmd_speed(argv[1:])
        args = _parser().parse_args(argv)
        if args.command == "report":
            return _cmd_report(args)
        if args.command == "compare":
            return _cmd_compare(args)
        if args.command == "bench":
            return _cmd_bench(args)
        if args.command == "solvers":
            from .solvers import format_solver_table

            print(format_solver_table())
            return 0
        if args.command == "matrix":
            return _cmd_matrix(args)
        return _cmd_flask(args)
    except GripbenchError as exc:
        print(f"gripbench: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("gripbench: interrupted; finished rows are kept; run the same command again "
              "to resume", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
