"""The Findings at the top of the report: the paper's claims apart from gripbench's observations.

Two lists, each rendered as one table from the stored tables of the studies (no number is
typed):

* **the paper's claims** (:mod:`.claims`): a short sentence of the paper, quoted, with its
  section or equation; what this run measured; a **verdict** computed from those numbers
  (:data:`SUPPORTED`, :data:`PARTLY`, :data:`CONTRADICTED`, or :data:`NOT_TESTED` where
  this run cannot test it); the table the numbers come from;
* **gripbench's observations** (:mod:`.observations`): what the paper does not claim
  (exact against linearized speed, the bicone plateau, refusals, smoothness, objectives,
  the epsilon ranking), each with its measurement and source table.

:func:`findings` returns :class:`Finding` objects whose ``values`` hold the numbers the
sentence states; the report stores them in ``findings.csv`` (columns :data:`CSV_COLUMNS`,
one row per number) so that they can be checked against the study tables. A finding's
measurement is at most :data:`MAX_WORDS` words: the sections and tables hold the rest.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from gripbench.report.claims import nesting_check, paper_claims
from gripbench.report.headings import anchor
from gripbench.report.markdown import markdown_table, title
from gripbench.report.observations import observations
from gripbench.report.verdict import (
    CLAIM,
    CONTRADICTED,
    CSV_COLUMNS,
    MAX_WORDS,
    NOT_TESTED,
    OBSERVATION,
    PARTLY,
    SUPPORTED,
    VERDICTS,
    Finding,
    word_count,
)

__all__ = [
    "CLAIM",
    "CONTRADICTED",
    "CSV_COLUMNS",
    "MAX_WORDS",
    "NOT_TESTED",
    "OBSERVATION",
    "PARTLY",
    "SUPPORTED",
    "VERDICTS",
    "Finding",
    "anchor",
    "findings",
    "findings_markdown",
    "findings_table",
    "nesting_check",
    "word_count",
]

def findings(tables: dict[str, dict[str, pd.DataFrame]]) -> list[Finding]:
    """List the claims, then the observations, that the stored studies support.

    ``tables`` maps a study's name to its tables; a study not run gives no finding, except
    the claims this run cannot test, which are listed whatever ran.
    """
    return [*paper_claims(tables), *observations(tables)]


def _source(f: Finding) -> str:
    links = ", ".join(f"[{name}.csv]({name}.csv)" for name in f.source)
    section = f"[section]({anchor(f.section)})" if f.section else ""
    return "; ".join(p for p in (links, section) if p)


def findings_markdown(found: list[Finding]) -> str:
    """Render the two Findings tables: the paper's claims, then gripbench's observations."""
    claims = [f for f in found if f.kind == CLAIM]
    seen = [f for f in found if f.kind == OBSERVATION]
    lines = ["## Findings", "",
             "The paper's claims, quoted, with what this run measured and a verdict computed "
             "from those numbers; then what gripbench observed that the paper does not claim. "
             "Numbers come from the stored tables ([findings.csv](findings.csv) lists each "
             "one by name).", ""]
    if claims:
        table = pd.DataFrame({
            "the paper says": [f'"{f.quote}"' for f in claims],
            "where": [f.where for f in claims],
            "measured here": [f.measured for f in claims],
            "verdict": [f"**{f.verdict}**" for f in claims],
            "source": [_source(f) for f in claims]})
        counts = ", ".join(f"{sum(f.verdict == v for f in claims)} {v}" for v in VERDICTS
                           if any(f.verdict == v for f in claims))
        lines += [title(f"The paper's claims ({counts})"), markdown_table(table), ""]
    if seen:
        table = pd.DataFrame({
            "gripbench observed": [f.claim for f in seen],
            "measured here": [f.measured for f in seen],
            "source": [_source(f) for f in seen]})
        lines += [title("gripbench's observations (not claims of the paper)"),
                  markdown_table(table), ""]
    if not found:
        lines.append("No study that supports a finding was run.")
    return "\n".join(lines).rstrip()


def findings_table(found: list[Finding]) -> pd.DataFrame:
    """One row per stated number, with the finding's kind, quote, verdict and source."""
    rows = []
    for f in found:
        head = {"kind": f.kind, "claim": f.claim, "quote": f.quote, "where": f.where,
                "verdict": f.verdict, "source": " ".join(f.source)}
        numbers = [(k, float(v)) for k, v in f.values.items()
                   if isinstance(v, (int, float, np.integer, np.floating))
                   and not isinstance(v, bool)]
        if not numbers:
            rows.append({**head, "name": "", "value": float("nan")})
        rows += [{**head, "name": k, "value": v} for k, v in numbers]
    return pd.DataFrame(rows, columns=CSV_COLUMNS)
