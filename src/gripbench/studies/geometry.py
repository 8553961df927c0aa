"""The geometry study: how well the linearized friction cones fill the exact ones.

Table ``geometry``: per contact model, ``J`` and ``K``, the inscribed ratio rho and the
volume fraction of the linearized section (no grasp involved). Section:
:mod:`gripbench.report.sections.geometry`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd

from gripbench.model.contact_models import HardFinger, SoftFinger
from gripbench.model.linearization_geometry import geometry_table

__all__ = ["config", "run"]


def config(quick: bool) -> dict[str, Any]:
    """Return the study's settings: the ``J`` and ``K`` grids."""
    return {"J": [4, 8, 10] if quick else [4, 6, 8, 10, 12, 16, 24, 32],
            "K": [1, 2] if quick else [1, 2, 3, 4, 6, 8]}


def run(config: dict[str, Any], out: Path) -> dict[str, pd.DataFrame]:
    """Compute the inscribed ratio rho and volume fraction per model, J, K (grasp-independent)."""
    models = {
        "hard": HardFinger(0.2),
        "soft-linear": SoftFinger(0.2, 0.4, "linear"),
        "soft-elliptical": SoftFinger(0.2, 0.4, "elliptical"),
    }
    return {"geometry": geometry_table(models, config["J"], config["K"])}
