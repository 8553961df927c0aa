"""Headings of the report's sections that the Findings link to, and their anchors."""

from __future__ import annotations

import re

__all__ = [
    "DEGENERATE", "DISAGREE", "FIG3", "FLASK_ERR", "GEOMETRY", "QUALITY", "SPEED", "anchor",
]

SPEED = "Speed: the linearized DFD against the exact SOCP, single and batch"
FLASK_ERR = "Linearization error on the flask"
DISAGREE = "Where the linearization says no and the exact cones say yes"
DEGENERATE = "Step 4 of the paper on a degenerate face"
GEOMETRY = "Geometry of the linearization (no grasp involved)"
QUALITY = "Grasp quality: the Ferrari-Canny epsilon, linearized and exact"
FIG3 = "The flask's contact forces over one period (the paper's Fig. 3)"


def anchor(heading: str) -> str:
    """Return the GitHub anchor of a Markdown heading."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return "#" + text.replace(" ", "-")
