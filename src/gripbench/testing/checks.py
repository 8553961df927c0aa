"""The outcome of a conformance run: one :class:`Check` per rule and case, and the report.

Shared by :func:`~gripbench.testing.conformance.check_backend` and the opt-in sensitivity
rules (:mod:`~gripbench.testing.sensitivity_rules`).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Check", "ConformanceReport"]


@dataclass(frozen=True)
class Check:
    """The outcome of one rule on one case: ``ok`` is True, False, or None (not applicable)."""

    case: str
    rule: str
    ok: bool | None
    detail: str = ""

    @property
    def result(self) -> str:
        """``ok``, ``FAIL`` or ``n/a``."""
        return {True: "ok", False: "FAIL", None: "n/a"}[self.ok]


@dataclass(frozen=True)
class ConformanceReport:
    """Every check of one :func:`check_backend` run."""

    method: str
    kind: str
    rtol: float
    checks: tuple[Check, ...]

    @property
    def failures(self) -> tuple[Check, ...]:
        """The checks that failed."""
        return tuple(c for c in self.checks if c.ok is False)

    @property
    def passed(self) -> bool:
        """Whether no check failed."""
        return not self.failures

    def table(self) -> str:
        """Format the checks as an aligned text table (case, rule, result, detail)."""
        header = ("case", "rule", "result", "detail")
        rows = [header] + [(c.case, c.rule, c.result, c.detail) for c in self.checks]
        widths = [max(len(r[i]) for r in rows) for i in range(3)]
        lines = ["  ".join(r[i].ljust(widths[i]) for i in range(3)) + "  " + r[3]
                 for r in rows]
        return "\n".join(line.rstrip() for line in lines)

    def __str__(self) -> str:
        """Summarize the verdict (method, kind, rtol, how many checks failed) above the table."""
        verdict = "passes" if self.passed else f"FAILS {len(self.failures)} of"
        return (f"{self.method} ({self.kind}, rtol={self.rtol:g}) {verdict} "
                f"{len(self.checks)} checks\n{self.table()}")
