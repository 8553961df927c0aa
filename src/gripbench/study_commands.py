"""The commands that run one study: ``flask``, ``speed``, ``batch-speed``, ``matrix``.

Each builds its study's configuration from its flags, checks them and the output folder
before any work, and stores the tables the way the report does
(:func:`gripbench.report.study.run_study`: CSV + LaTeX, ``manifest.json``), so that
``gripbench report --from DIR`` renders them and ``gripbench compare`` reads them. A folder
holding the same study with other settings is refused unless ``--fresh``. Each is the
study that ``gripbench report --only NAME`` runs with its default settings
(``fig3``, ``speed``, ``batch_speed``, ``solver_matrix``), with flags of its own.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from gripbench.errors import GripbenchError

__all__ = ["STUDY_COMMANDS", "add_study_parsers", "reproduce_fig3"]

Parser = Callable[..., argparse.ArgumentParser]


def _fresh(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--fresh", action="store_true",
                        help="replace the study stored in --out with other settings (refused "
                             "by default)")


def _check_out(out: str | Path | None) -> None:
    from gripbench.harness.output_paths import check_writable_folder

    if out is not None:
        check_writable_folder(out)


def _at_least_one(flag: str, value: int | None) -> None:
    if value is not None and value < 1:
        raise GripbenchError(f"{flag} must be at least 1, got {value}")


# -- flask: the fig3 study -----------------------------------------------------------------
def _flask_parser(sub: Any, new: Parser) -> None:
    flask = new(sub, "flask", "the paper's Fig. 3 (PNG + CSV), the report's figure: polar "
                "LP with the exact SOCP dashed (the fig3 study)",
                "gripbench flask --out reports --J 10 --K 1")
    flask.add_argument("--out", default="reports", help="output folder (default: reports)")
    flask.add_argument("--model", choices=("linear", "elliptical"), action="append",
                       help="soft-finger model (repeatable; default: both)")
    flask.add_argument("--J", type=int, default=10, help="edges per ring (default 10)")
    flask.add_argument("--K", type=int, default=1, help="rings (default 1)")
    flask.add_argument("--n-points", type=int, default=300,
                       help="points over one period (default 300)")
    _fresh(flask)


def reproduce_fig3(out_dir: str | Path, models: tuple[str, ...] | list[str] = ("linear",
                   "elliptical"), J: int = 10, K: int = 1, n_points: int = 300, *,
                   fresh: bool = False) -> dict[str, dict[str, Path]]:
    """Run the ``fig3`` study into ``out_dir`` and draw Fig. 3 of each model as a PNG.

    The figure is the report's: the polar LP's forces with the exact SOCP's dashed.

    Parameters
    ----------
    out_dir : str or Path
        Directory for the files (created if missing).
    models : sequence of {"linear", "elliptical"}
        Soft-finger friction models.
    J, K : int
        Linearization resolution of the polar LP.
    n_points : int
        Number of times over one period (3 s).
    fresh : bool
        Replace a ``fig3`` study stored in ``out_dir`` with other settings.

    Returns
    -------
    dict
        Per model ``{"csv": path, "png": path}``; the CSV is the study's ``fig3_forces``
        table (every model, :func:`gripbench.studies.fig3.fig3_tables`).
    """
    from gripbench.harness.plots import save_png
    from gripbench.report.sections.fig3 import fig3_title, plot_fig3
    from gripbench.report.study import run_study

    out = Path(out_dir)
    config = {"models": list(models), "J": J, "K": K, "n_points": n_points}
    forces = run_study("fig3", out, config, fresh=fresh)["fig3_forces"]
    paths = {}
    for model in models:
        png = out / f"flask_fig3_{model}.png"
        save_png(plot_fig3(forces[forces["model"] == model], fig3_title(model, J, K, n_points)),
                 png)
        paths[model] = {"csv": out / "fig3_forces.csv", "png": png}
    return paths


def _cmd_flask(args: argparse.Namespace) -> int:
    from gripbench.validation import check_resolution

    check_resolution(args.J, args.K)
    _at_least_one("--n-points", args.n_points)
    _check_out(args.out)
    paths = reproduce_fig3(args.out, tuple(args.model or ["linear", "elliptical"]), J=args.J,
                           K=args.K, n_points=args.n_points, fresh=args.fresh)
    for model, files in paths.items():
        print(f"{model}: {files['png']} {files['csv']}")
    return 0


# -- speed ---------------------------------------------------------------------------------
def _speed_parser(sub: Any, new: Parser) -> None:
    speed = new(sub, "speed", "the speed study: linearized DFD against the exact SOCP, single "
                "and batch (the flask; --scaling or --out: the scaling study too)",
                "gripbench speed --quick --model linear     # the flask, small settings"
                "\n  gripbench speed --scaling --out speed      # and the scaling study")
    speed.add_argument("--quick", action="store_true", help="short run (CI)")
    speed.add_argument("--n-points", type=int, default=None, help="flask wrenches (300)")
    speed.add_argument("--repeats", type=int, default=None, help="timed rounds (5)")
    speed.add_argument("-J", type=int, default=10, help="edges per ring (default 10)")
    speed.add_argument("-K", type=int, default=1, help="rings (default 1)")
    speed.add_argument("--model", choices=("linear", "elliptical"), action="append",
                       help="soft-finger model(s) of the flask (default: both)")
    speed.add_argument("--scaling", action="store_true", help="also the scaling study")
    speed.add_argument("--out", type=Path, default=None,
                       help="store the study here (tables, manifest.json), with speed.md and "
                            "the plots")
    _fresh(speed)


def speed_config(args: argparse.Namespace) -> dict[str, Any]:
    """Return the speed study's configuration that ``gripbench speed``'s flags ask for."""
    quick = args.quick
    scaling = None
    if args.scaling or args.out is not None:  # the report's scaling grids (quick: small)
        scaling = ({"m": [3, 10], "J": [4, 8], "K": [1, 2], "n_points": 30, "rounds": 1}
                   if quick else {"m": [3, 5, 10, 20, 50], "J": [4, 8, 16, 32],
                                  "K": [1, 2, 4, 8], "n_points": 100, "rounds": 1})
    return {"n_points": args.n_points if args.n_points is not None else (100 if quick else 300),
            "rounds": args.repeats if args.repeats is not None else (2 if quick else 5),
            "single_every": 1, "J": args.J, "K": args.K,
            "models": list(args.model or ["linear", "elliptical"]), "scaling": scaling}


def _cmd_speed(args: argparse.Namespace) -> int:
    from gripbench.validation import check_resolution

    _at_least_one("--n-points", args.n_points)
    _at_least_one("--repeats", args.repeats)
    check_resolution(args.J, args.K)
    _check_out(args.out)
    from gripbench.report.markdown import markdown_table
    from gripbench.report.sections.layer_overhead import render_speed_split
    from gripbench.report.sections.speed import format_flask, speed_markdown, speed_plots

    start = time.perf_counter()
    config = speed_config(args)
    if args.out is not None:
        from gripbench.report.study import run_study

        tables = run_study("speed", args.out, config, fresh=args.fresh)
    else:
        from gripbench.studies.speed import run

        tables = run(config, Path("."))
    print(format_flask(tables["speed_flask"]))
    if "speed_fits" in tables:
        print()
        print(markdown_table(tables["speed_fits"], ".2f"))
    if args.out is not None:
        (args.out / "speed.md").write_text(speed_markdown(tables) + "\n\n"
                                           + render_speed_split(tables, None) + "\n")
        for p in speed_plots(args.out, tables):
            print(f"wrote {p}")
        print(f"wrote {args.out / 'speed.md'} and the tables (manifest.json)")
    print(f"({time.perf_counter() - start:.1f} s)")
    return 0


# -- batch-speed ---------------------------------------------------------------------------
def _batch_speed_parser(sub: Any, new: Parser) -> None:
    batch = new(sub, "batch-speed", "the exact SOCP side by side: socp/batch against "
                "socp/clarabel, single and batch (the batch_speed study)",
                "gripbench batch-speed --quick --out /tmp/b")
    batch.add_argument("--quick", action="store_true",
                       help="60 wrenches, sizes 3 and 20, one repeat")
    batch.add_argument("--repeats", type=int, default=None, help="repeats per case (3)")
    batch.add_argument("--sizes", type=int, nargs="*", default=None,
                       help="contact counts of the random grasps (default: 3 5 10 20 50; "
                            "none: the flask only)")
    batch.add_argument("--wrenches", type=int, default=None, help="wrenches per case (300)")
    batch.add_argument("--out", type=Path, default=None,
                       help="store the study here (the batch_speed table, manifest.json)")
    _fresh(batch)


def _cmd_batch_speed(args: argparse.Namespace) -> int:
    from gripbench.studies import batch_speed

    _at_least_one("--repeats", args.repeats)
    _at_least_one("--wrenches", args.wrenches)
    _check_out(args.out)
    config = batch_speed.config(args.quick)
    for key, value in (("repeats", args.repeats), ("sizes", args.sizes),
                       ("n_wrenches", args.wrenches)):
        if value is not None:
            config[key] = list(value) if key == "sizes" else value
    if args.out is not None:
        from gripbench.report.study import run_study

        tables = run_study("batch_speed", args.out, config, fresh=args.fresh)
    else:
        tables = batch_speed.run(config, Path("."))
    import pandas as pd

    from gripbench.report.sections.batch_speed import model_gap, speed_ratios

    ratios = speed_ratios(tables["batch_speed"])
    gap = model_gap(ratios)
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(ratios.to_string(index=False, float_format=lambda v: f"{v:.3g}"))
        if len(gap):
            print()
            print(gap.to_string(index=False, float_format=lambda v: f"{v:.3g}"))
    return 0


# -- matrix: the solver_matrix study -------------------------------------------------------
def _matrix_parser(sub: Any, new: Parser) -> None:
    matrix = new(sub, "matrix", "objective x formulation x backend/solver matrix "
                 "(solver_matrix.csv; the solver_matrix study)",
                 "gripbench matrix --quick --out /tmp/m")
    matrix.add_argument("--out", default="reports", help="output folder (default: reports)")
    matrix.add_argument("--quick", action="store_true", help="fewer wrenches and grasps")
    matrix.add_argument("--J", type=int, default=8, help="edges per ring (default 8)")
    matrix.add_argument("--K", type=int, default=2, help="rings (default 2)")
    matrix.add_argument("--kept-osqp", type=int, default=0, metavar="N",
                        help="also time qp/osqp beside qp/qpsolvers+OSQP (eps 1e-3, "
                             "polishing) along the N-point flask trajectory (elliptical, "
                             "J=16, K=4): kept_osqp.csv")
    _fresh(matrix)


def _cmd_matrix(args: argparse.Namespace) -> int:
    from gripbench.report.sections.solver_matrix import matrix_findings
    from gripbench.report.study import run_study
    from gripbench.validation import check_resolution

    check_resolution(args.J, args.K)  # before any work
    if args.kept_osqp < 0:
        raise GripbenchError(f"--kept-osqp must be >= 0, got {args.kept_osqp}")
    _check_out(args.out)
    config = {"quick": args.quick, "J": args.J, "K": args.K, "seed": 2024,
              "kept": [{"n_points": args.kept_osqp}] if args.kept_osqp > 0 else []}
    tables = run_study("solver_matrix", args.out, config, fresh=args.fresh)
    table = tables["solver_matrix"]
    print(table.to_string(index=False))
    print("\n".join(matrix_findings(table)))
    print(f"written: {Path(args.out) / 'solver_matrix.csv'}")
    if "kept_osqp" in tables:
        print(tables["kept_osqp"].to_string(index=False))
        print(f"written: {Path(args.out) / 'kept_osqp.csv'}")
    return 0


STUDY_COMMANDS: dict[str, Callable[[argparse.Namespace], int]] = {
    "flask": _cmd_flask,
    "speed": _cmd_speed,
    "batch-speed": _cmd_batch_speed,
    "matrix": _cmd_matrix,
}
"""Each command that runs one study, by name: ``handler(args) -> exit code``."""


def add_study_parsers(sub: Any, new: Parser) -> None:
    """Add the parsers of :data:`STUDY_COMMANDS` to ``sub`` (``new`` makes a subcommand)."""
    _flask_parser(sub, new)
    _speed_parser(sub, new)
    _batch_speed_parser(sub, new)
    _matrix_parser(sub, new)
