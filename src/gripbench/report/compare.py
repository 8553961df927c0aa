"""``gripbench compare A B``: two runs (machines, versions) side by side.

``A`` and ``B`` are report folders (their ``results.csv``) or results tables of
``gripbench bench``. Per (scenario, case, model, method, J, K, mode): the ratio of median
per-wrench times (B over A), and the change of the median optimum and of the median
relative error; an optimum that moved by more than ``rtol`` (relative) is flagged.
No solver is imported.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import GripbenchError
from ..markdown import dash_exact, markdown_table, title

__all__ = ["KEYS", "compare_markdown", "compare_results", "load_results"]

KEYS = ["scenario", "case", "model", "method", "J", "K", "mode"]
"""What a compared row is."""


def load_results(source: str | Path) -> pd.DataFrame:
    """Load the result rows of a report folder or of a results table."""
    from ..harness.store import ResultStore

    path = Path(source)
    if path.is_dir():
        candidates = [path / "results.csv", path / "results.parquet"]
        path = next((p for p in candidates if p.exists()), candidates[0])
    if not path.exists():
        raise GripbenchError(f"no results table at {path}")
    return ResultStore(path).read()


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


def compare_markdown(table: pd.DataFrame, name_a: str, name_b: str, rtol: float) -> str:
    """Render the comparison as Markdown: a summary per method and mode, then the flagged rows."""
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
    return "\n".join(lines)
