"""``gripbench compare A B``: two runs (machines, versions) side by side.

``A`` and ``B`` are report folders (their ``results.csv``) or results tables of
``gripbench bench``. Per (scenario, case, model, method, J, K, mode): the ratio of median
per-wrench times (B over A), and the change of the median optimum and of the median
relative error; an optimum that moved by more than ``rtol`` (relative) is flagged.
No solver is imported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from gripbench.errors import GripbenchError
from gripbench.report.markdown import dash_exact, markdown_table, title

__all__ = [
    "KEYS",
    "RunInfo",
    "check_rtol",
    "compare_command",
    "compare_markdown",
    "compare_results",
    "compare_runs",
    "config_differences",
    "load_results",
    "run_info",
]

KEYS = ["scenario", "case", "model", "method", "J", "K", "mode"]
"""What a compared row is."""


def load_results(source: str | Path) -> pd.DataFrame:
    """Load the result rows of a report folder or of a results table (CSV or Parquet)."""
    from gripbench.report.sources import read_results, results_path

    return read_results(results_path(source))


@dataclass
class RunInfo:
    """What a run recorded besides its rows: its sweeps' configurations and environment."""

    path: Path
    sweeps: dict[str, Any] = field(default_factory=dict)
    environment: dict[str, Any] = field(default_factory=dict)


def run_info(source: str | Path) -> RunInfo:
    """Read the configurations (by sweep label) and the environment of a run."""
    from gripbench.harness.store import ResultStore
    from gripbench.report.sources import is_results_table, load_manifest, results_path

    table = results_path(source)
    store = ResultStore(table)
    envs = store.environments()
    env: dict[str, Any] = max(envs.values(), key=lambda e: str(e.get("date", "")), default={})
    if not env and not is_results_table(source):
        env = load_manifest(source).get("environment", {})
    return RunInfo(table, store.sweeps(), env)


def config_differences(a: RunInfo, b: RunInfo) -> list[str]:
    """One line per setting that differs between the sweeps both runs hold (by label)."""
    lines = []
    for label in sorted(set(a.sweeps) & set(b.sweeps)):
        da, db = a.sweeps[label], b.sweeps[label]
        if not isinstance(da, dict) or not isinstance(db, dict):
            continue
        lines += [f"sweep {label!r}: {key} {da.get(key)!r} in A, {db.get(key)!r} in B"
                  for key in dict.fromkeys([*da, *db]) if da.get(key) != db.get(key)]
    return lines


def check_rtol(rtol: Any) -> float:
    """Return ``rtol`` as a float, or raise :class:`GripbenchError` unless finite and >= 0."""
    try:
        value = float(rtol)
    except (TypeError, ValueError):
        raise GripbenchError(f"rtol must be a number, got {rtol!r}") from None
    if isinstance(rtol, bool) or not math.isfinite(value) or value < 0:
        raise GripbenchError(f"rtol must be a finite number >= 0, got {rtol!r}")
    return value


def _medians(rows: pd.DataFrame) -> pd.DataFrame:
    rows = rows[rows["wrench"] >= 0]
    timed = rows["solve_time"].where(rows["timing"].astype(bool))
    found = rows["found"].astype(bool)
    work = rows.assign(us=timed * 1e6, opt=rows["optimum"].where(found),
                       err=rows["rel_error"].where(found))
    return work.groupby(KEYS, dropna=False).agg(
        n=("wrench", "size"), found=("found", "sum"), median_us=("us", "median"),
        optimum=("opt", "median"), rel_error=("err", "median"))


def compare_results(a: pd.DataFrame, b: pd.DataFrame, rtol: float = 1e-6) -> pd.DataFrame:
    """Per (case, method, mode): time ratio B / A, optimum and error changes, flags.

    Columns: the keys, ``n_a``/``n_b``, ``us_a``/``us_b`` (median per-wrench us),
    ``time_ratio`` (B over A), ``optimum_a``/``optimum_b``, ``optimum_rel_change``,
    ``rel_error_change`` (B minus A) and ``optimum_flag`` (the optimum moved by more than
    ``rtol`` relative, or a side found fewer solutions).
    """
    rtol = check_rtol(rtol)
    ma, mb = _medians(a), _medians(b)
    both = ma.merge(mb, left_index=True, right_index=True, how="inner", suffixes=("_a", "_b"))
    if both.empty:
        raise GripbenchError("the two runs share no (case, method, J, K, mode)")
    out = pd.DataFrame({
        "n_a": both["n_a"].astype(int), "n_b": both["n_b"].astype(int),
        "us_a": both["median_us_a"], "us_b": both["median_us_b"],
        "time_ratio": both["median_us_b"] / both["median_us_a"],
        "optimum_a": both["optimum_a"], "optimum_b": both["optimum_b"],
    })
    scale = np.maximum(np.abs(both["optimum_a"]), 1e-300)
    out["optimum_rel_change"] = (both["optimum_b"] - both["optimum_a"]) / scale
    out["rel_error_change"] = both["rel_error_b"] - both["rel_error_a"]
    out["optimum_flag"] = (out["optimum_rel_change"].abs() > rtol) | (
        both["found_a"] != both["found_b"])
    return out.reset_index()


def compare_markdown(table: pd.DataFrame, name_a: str, name_b: str, rtol: float,
                     info: tuple[RunInfo, RunInfo] | None = None) -> str:
    """Render the comparison as Markdown: a summary per method and mode, then the flagged rows.

    With ``info`` (the two runs' :class:`RunInfo`), the settings and the environment that
    differ come first.
    """
    per = table.groupby(["scenario", "method", "mode"], dropna=False).agg(
        rows=("time_ratio", "size"), median_time_ratio=("time_ratio", "median"),
        max_optimum_change=("optimum_rel_change", lambda x: float(np.nanmax(np.abs(x)))
                            if x.notna().any() else np.nan),
        flagged=("optimum_flag", "sum")).reset_index()
    per["flagged"] = per["flagged"].astype(int)
    flagged = table[table["optimum_flag"]]
    lines = [f"# gripbench compare: {name_b} against {name_a}", "",
             f"{len(table)} (case, method, J, K, mode) rows in common; time_ratio = median "
             f"per-wrench time of {name_b} over {name_a} (like against like: same mode); "
             f"optima flagged when they moved by more than {rtol:g} relative.", "",
             title("Per scenario, method and mode: median time ratio, largest optimum change, "
                   "flagged rows"), markdown_table(per, ".4g"), ""]
    if flagged.empty:
        lines.append("No optimum changed beyond the tolerance.")
    else:
        lines += [title(f"Rows whose optimum changed beyond {rtol:g} (relative)"),
                  markdown_table(dash_exact(flagged), ".6g")]
    if info is not None:
        lines[2:2] = _run_differences(*info, name_a, name_b)
    return "\n".join(lines)


def _run_differences(a: RunInfo, b: RunInfo, name_a: str, name_b: str) -> list[str]:
    from gripbench.harness.environment import environment_differences

    lines = []
    configs = config_differences(a, b)
    if configs:
        lines += [title("The two runs' configurations differ (compared with --force)")
                  + "\n".join(f"- {line}" for line in configs), ""]
    if not a.environment or not b.environment:
        missing = [n for n, i in ((name_a, a), (name_b, b)) if not i.environment]
        lines += [f"Environment not recorded for {', '.join(missing)}.", ""]
        return lines
    env = environment_differences(a.environment, b.environment)
    if env:
        frame = pd.DataFrame(env, columns=["", name_a, name_b])
        lines += [title("Environment: what differs between the two runs"),
                  markdown_table(frame), ""]
    else:
        lines += ["Same environment (machine, Python, package versions; dates aside).", ""]
    return lines


def compare_runs(a: str | Path, b: str | Path, *, rtol: float = 1e-6,
                 force: bool = False) -> str:
    """Compare two runs and return the Markdown of :func:`compare_markdown`.

    Raises
    ------
    GripbenchError
        If the sweeps both runs hold were run with other settings (unless ``force``), or
        a run cannot be read.
    """
    rtol = check_rtol(rtol)
    info = run_info(a), run_info(b)
    configs = config_differences(*info)
    if configs and not force:
        raise GripbenchError(
            f"{a} and {b} ran their sweeps with other settings, so their rows may not "
            "measure the same thing: " + "; ".join(configs)
            + ". Pass --force to compare them anyway (the differences head the comparison)"
        )
    table = compare_results(load_results(a), load_results(b), rtol=rtol)
    return compare_markdown(table, str(a), str(b), rtol, info)


def compare_command(a: str | Path, b: str | Path, out: str | Path, *, rtol: float = 1e-6,
                    force: bool = False) -> str:
    """``gripbench compare A B --out OUT``: write the comparison to ``out``, return it.

    ``out`` is checked first: never one of the inputs (their results tables included),
    and writable (not a folder, not under a file).
    """
    from gripbench.harness.output_paths import check_not_an_input, check_writable_file
    from gripbench.report.sources import results_path

    out = Path(out)
    inputs = [Path(a), Path(b), *(results_path(p) for p in (a, b))]
    check_not_an_input(out, inputs, "the comparison")
    check_writable_file(out, "comparison file")  # before reading anything
    text = compare_runs(a, b, rtol=rtol, force=force)
    try:
        out.write_text(text + "\n")
    except OSError as exc:
        raise GripbenchError(f"cannot write {out}: {exc.strerror or exc}") from None
    return text
