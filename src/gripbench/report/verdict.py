"""One finding of the report: a claim of the paper or an observation of gripbench.

The vocabulary (:data:`CLAIM`, :data:`OBSERVATION`, the :data:`VERDICTS`) and the
:class:`Finding` record that :mod:`.claims` and :mod:`.observations` fill and
:mod:`.findings` renders.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "CLAIM", "CONTRADICTED", "CSV_COLUMNS", "MAX_WORDS", "NOT_TESTED", "OBSERVATION",
    "PARTLY", "SUPPORTED", "VERDICTS", "Finding", "g", "word_count",
]

CLAIM, OBSERVATION = "claim", "observation"
SUPPORTED, PARTLY, CONTRADICTED, NOT_TESTED = (
    "supported", "partly", "contradicted", "not tested here")
VERDICTS = (SUPPORTED, PARTLY, CONTRADICTED, NOT_TESTED)
MAX_WORDS = 60
"""The most words a finding's measurement may have (the sections hold the details)."""
CSV_COLUMNS = ["kind", "claim", "quote", "where", "verdict", "source", "name", "value"]
"""Columns of ``findings.csv``: one row per stated number (one row with an empty ``name``
for a finding that states none)."""


def word_count(text: str) -> int:
    """Count the words of a sentence as a reader does (whitespace-separated tokens)."""
    return len(text.split())


@dataclass
class Finding:
    """One claim of the paper, or one observation of gripbench, and what was measured.

    Attributes
    ----------
    claim : str
        A short statement: for a claim of the paper, what it says in a few words; for an
        observation, what gripbench observed.
    measured : str
        What this run measured (at most :data:`MAX_WORDS` words).
    section : str
        Heading of the report section that shows it.
    values : dict
        The numbers the sentence states, by name.
    kind : {"claim", "observation"}
    quote : str
        The paper's own words (claims only).
    where : str
        The paper's section or equation (claims only).
    verdict : str
        One of :data:`VERDICTS` (claims only), computed from ``values``.
    source : tuple of str
        The stored tables the numbers come from, by name (a trailing ``.csv`` is dropped:
        the report links ``<name>.csv``).
    """

    claim: str
    measured: str
    section: str
    values: dict[str, Any] = field(default_factory=dict)
    kind: str = OBSERVATION
    quote: str = ""
    where: str = ""
    verdict: str = ""
    source: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        """Refuse a kind or verdict outside the vocabulary (a programming error)."""
        self.source = tuple(str(name).removesuffix(".csv") for name in self.source)
        if self.kind not in (CLAIM, OBSERVATION):
            raise ValueError(f"kind must be {CLAIM!r} or {OBSERVATION!r}, got {self.kind!r}")
        if self.kind == CLAIM and self.verdict not in VERDICTS:
            raise ValueError(f"a claim's verdict must be one of {VERDICTS}, got "
                             f"{self.verdict!r}")
        if self.kind == OBSERVATION and (self.verdict or self.quote):
            raise ValueError("an observation quotes nothing and has no verdict")


def g(v: float, digits: int = 3) -> str:
    """Format a number for a sentence (``digits`` significant digits)."""
    return f"{v:.{digits}g}"
