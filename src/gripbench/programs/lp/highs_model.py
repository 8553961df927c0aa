"""A thin wrapper around a kept ``highspy.Highs`` LP model (shared by the LP backends).

HiGHS prints its banner to the process's standard output (file descriptor 1, below Python)
when the first ``Highs`` object of a process is constructed, before any option can turn
output off; :func:`silent_highs` builds that first one with descriptor 1 pointed at the null
device, so that ``gripbench bench ... | head`` and scripts that parse stdout see only what
gripbench prints.
"""

from __future__ import annotations

import os
import sys

import highspy
import numpy as np
import scipy.sparse as sp

from gripbench.errors import InputError, SolverError
from gripbench.programs.solution import Status

__all__ = ["INF", "HighsLP", "map_model_status", "silent_highs"]

INF = highspy.kHighsInf

_STATUS = {
    highspy.HighsModelStatus.kOptimal: Status.OPTIMAL,
    highspy.HighsModelStatus.kInfeasible: Status.UNBALANCEABLE,
    highspy.HighsModelStatus.kUnbounded: Status.UNBALANCEABLE,
    highspy.HighsModelStatus.kUnboundedOrInfeasible: Status.UNBALANCEABLE,
}


_banner_shown = False


def silent_highs() -> highspy.Highs:
    """Make a silent ``highspy.Highs`` (the first of the process built with stdout muted)."""
    global _banner_shown
    if _banner_shown:
        highs = highspy.Highs()
    else:
        sys.stdout.flush()
        saved = os.dup(1)
        try:
            with open(os.devnull, "w") as null:
                os.dup2(null.fileno(), 1)
                highs = highspy.Highs()
        finally:
            os.dup2(saved, 1)
            os.close(saved)
        _banner_shown = True
    highs.setOptionValue("output_flag", False)
    return highs


def map_model_status(status: highspy.HighsModelStatus) -> Status:
    """Map a HiGHS model status to a gripbench status (anything unexpected is a failure)."""
    return _STATUS.get(status, Status.SOLVER_FAILED)


class HighsLP:
    """``min c^T x  s.t.  row_lo <= A x <= row_hi,  col_lo <= x <= col_hi``, kept in HiGHS.

    The model is passed once; :meth:`set_cost` and :meth:`set_row_bounds` change only the
    data that differ between wrenches, and HiGHS re-solves from its previous basis.
    """

    def __init__(
        self,
        c: np.ndarray,
        A: np.ndarray | sp.spmatrix,
        row_lo: np.ndarray,
        row_hi: np.ndarray,
        col_lo: np.ndarray,
        col_hi: np.ndarray,
        options: dict | None = None,
    ) -> None:
        A = sp.csc_matrix(A)
        n_row, n_col = A.shape
        lp = highspy.HighsLp()
        lp.num_col_ = n_col
        lp.num_row_ = n_row
        lp.col_cost_ = np.asarray(c, dtype=float)
        lp.col_lower_ = np.asarray(col_lo, dtype=float)
        lp.col_upper_ = np.asarray(col_hi, dtype=float)
        lp.row_lower_ = np.asarray(row_lo, dtype=float)
        lp.row_upper_ = np.asarray(row_hi, dtype=float)
        lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        lp.a_matrix_.start_ = A.indptr.astype(np.int32)
        lp.a_matrix_.index_ = A.indices.astype(np.int32)
        lp.a_matrix_.value_ = A.data.astype(float)
        self.n_col, self.n_row = n_col, n_row
        self._cols = np.arange(n_col, dtype=np.int32)
        self._rows = np.arange(n_row, dtype=np.int32)
        self.highs = silent_highs()
        self.message = ""
        if options is not None and not isinstance(options, dict):
            raise InputError(f"highs_options must be a dict, got {options!r}")
        for key, value in (options or {}).items():
            try:
                ok = self.highs.setOptionValue(key, value) != highspy.HighsStatus.kError
            except (TypeError, ValueError) as exc:
                raise InputError(f"HiGHS option {key}={value!r}: {exc}") from exc
            if not ok:
                raise InputError(
                    f"HiGHS rejected the option {key}={value!r} (unknown name, or a value of "
                    "the wrong type or range; see the HiGHS options list)"
                )
        status = self.highs.passModel(lp)
        if status == highspy.HighsStatus.kError:
            raise SolverError(f"HiGHS rejected the LP model: {status}")

    def set_cost(self, c: np.ndarray) -> None:
        """Replace the whole cost vector."""
        self.highs.changeColsCost(self.n_col, self._cols, np.asarray(c, dtype=float))

    def set_row_bounds(
        self, lo: np.ndarray, hi: np.ndarray, rows: np.ndarray | None = None
    ) -> None:
        """Replace the bounds of ``rows`` (all rows by default)."""
        idx = self._rows if rows is None else np.asarray(rows, dtype=np.int32)
        self.highs.changeRowsBounds(
            len(idx), idx, np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        )

    def run(self) -> tuple[Status, str, int]:
        """Solve; returns (status, HiGHS status text, simplex iterations).

        When the status is not optimal, :attr:`message` says what HiGHS reported.
        """
        try:
            run_status = self.highs.run()
        except Exception as exc:
            self.message = f"HiGHS raised {type(exc).__name__}: {exc}"
            return Status.SOLVER_FAILED, f"exception: {exc}", 0
        model_status = self.highs.getModelStatus()
        text = self.highs.modelStatusToString(model_status)
        iters = int(self.highs.getInfo().simplex_iteration_count)
        status = map_model_status(model_status)
        self.message = "" if status is Status.OPTIMAL else (
            f"HiGHS stopped with model status {text!r} (run status "
            f"{getattr(run_status, 'name', run_status)}, {iters} simplex iterations)"
        )
        return status, text, iters

    def primal(self) -> np.ndarray:
        """Column values of the last solve."""
        return np.asarray(self.highs.getSolution().col_value)

    def row_duals(self) -> np.ndarray:
        """Row duals of the last solve (HiGHS sign convention)."""
        return np.asarray(self.highs.getSolution().row_dual)

    def run_time(self) -> float:
        """HiGHS's own run time of the last solve, seconds."""
        return float(self.highs.getRunTime())
