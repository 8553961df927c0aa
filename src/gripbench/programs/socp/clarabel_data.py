"""Clarabel's cones and settings as gripbench builds them, for every caller of Clarabel.

The exact SOCP backend, its within-tolerance solve, the batch SOCP's fallback and the exact
force-closure test all build Clarabel problems; this module holds what they share and imports
nothing of the backend contract, so that analysis code can use it without a backend.
"""

from __future__ import annotations

import clarabel

from gripbench.errors import InputError

__all__ = ["clarabel_cones", "clarabel_settings"]


def clarabel_cones(kinds: list[tuple[str, int]]) -> list:
    """Clarabel cone objects for ``(kind, size)`` blocks (``zero``, ``nonneg``, ``soc``)."""
    make = {
        "zero": clarabel.ZeroConeT,
        "nonneg": clarabel.NonnegativeConeT,
        "soc": clarabel.SecondOrderConeT,
    }
    return [make[kind](size) for kind, size in kinds]


def clarabel_settings(options: dict | None = None) -> clarabel.DefaultSettings:
    """Quiet settings with presolve off (so that ``update`` is allowed), plus ``options``."""
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.presolve_enable = False
    settings.input_sparse_dropzeros = False
    if options is not None and not isinstance(options, dict):
        raise InputError(f"Clarabel settings must be a dict, got {options!r}")
    for key, value in (options or {}).items():
        if not isinstance(key, str) or not hasattr(settings, key):
            raise InputError(f"unknown Clarabel setting {key!r}")
        try:
            setattr(settings, key, value)
        except (TypeError, ValueError, OverflowError) as exc:  # OverflowError: max_iter < 0
            raise InputError(f"Clarabel setting {key}={value!r} is not valid: {exc}") \
                from exc
    return settings
