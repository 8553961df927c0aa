"""Per-row metrics: extra columns computed from a sweep's result rows, registered by name.

A metric is a function of the tidy rows of a sweep (a :class:`pandas.DataFrame` with the
columns :data:`~.tasks.COLUMNS`) returning one value per row, in the rows'
order. The stored table keeps only the standard columns; metrics are derived from it when
a summary is printed (``gripbench bench`` prints the mean of each registered metric per
method) or with :func:`add_metrics`, so they can be added after the sweep ran.

>>> @register_metric("excess")
... def excess(rows):
...     return rows["optimum"] - rows["exact_optimum"]
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from gripbench.errors import GripbenchError, InputError, PluginError, UnknownNameError
from gripbench.plugins import entry_points

if TYPE_CHECKING:  # pandas is imported by the harness, not by ``import gripbench``
    import pandas as pd

__all__ = ["add_metrics", "get_metric", "metric_summary", "metrics", "register_metric"]

RowMetric = Callable[..., Any]
"""``fn(rows: DataFrame) -> one number per row`` (a Series, an array or a sequence)."""
_METRICS: dict[str, RowMetric] = {}


def register_metric(name: str) -> Callable[[RowMetric], RowMetric]:
    """Make a decorator that registers a per-row metric under ``name`` (replacing any previous one).

    The function takes the rows (DataFrame) and returns one number per row.
    """
    if not isinstance(name, str) or not name.isidentifier():
        raise InputError(f"a metric name must be an identifier (a column name), got {name!r}")

    def decorate(fn: RowMetric) -> RowMetric:
        if not callable(fn):
            raise InputError(f"metric {name!r} must be a function of the rows")
        _METRICS[name] = fn
        return fn

    return decorate


def _discover() -> None:
    entry_points.discover("metrics", _register_entry_point)


def _register_entry_point(ep: Any) -> None:
    """Register one ``gripbench.metrics`` entry point: a module or a metric function."""
    entry_points.register_named(ep, register_metric, "metric function")


def metrics() -> list[str]:
    """Names of the registered metrics (entry points of ``gripbench.metrics`` included)."""
    _discover()
    return sorted(_METRICS)


def get_metric(name: str) -> RowMetric:
    """Return the metric registered as ``name``."""
    _discover()
    if name not in _METRICS:
        raise UnknownNameError(f"unknown metric {name!r}; known: {', '.join(metrics())}")
    return _METRICS[name]


def add_metrics(rows: pd.DataFrame, names: Sequence[str] | None = None) -> pd.DataFrame:
    """Return a copy of ``rows`` with one column per metric (every registered one by default).

    Raises
    ------
    InputError
        If a metric returns the wrong number of values or something not numeric.
    PluginError
        If a metric raises (the original exception chained).
    """
    names = metrics() if names is None else list(names)
    columns = {}
    for name in names:
        try:
            values = get_metric(name)(rows)
        except GripbenchError:
            raise
        except Exception as exc:
            raise PluginError(
                f"metric {name!r} raised {type(exc).__name__}: {exc}") from exc
        try:
            array = np.asarray(values, dtype=float).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise InputError(f"metric {name!r} returned non-numeric values: {exc}") from exc
        if array.shape != (len(rows),):
            raise InputError(
                f"metric {name!r} returned {array.size} values for {len(rows)} rows"
            )
        columns[name] = array
    return rows.assign(**columns)


def metric_summary(
    rows: pd.DataFrame, by: Sequence[str] = ("scenario", "model", "method"),
    names: Sequence[str] | None = None,
) -> pd.DataFrame:
    """Mean of each metric per group (rows where the metric is NaN are left out)."""
    import pandas as pd

    names = metrics() if names is None else list(names)
    if not names or rows.empty:
        return pd.DataFrame()
    table = add_metrics(rows, names)
    return table.groupby(list(by), sort=True)[names].mean().reset_index()
