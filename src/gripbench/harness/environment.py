"""The machine and the versions a run measured on, recorded beside every stored run.

:func:`environment` is what a report's manifest (``gripbench report``) and a sweep's
``<results>.environment.json`` (``gripbench bench``) record, and what ``gripbench compare``
sets side by side. No package is imported: versions are read with :mod:`importlib.metadata`.
"""

from __future__ import annotations

import datetime as _dt
import importlib.metadata
import os
import platform
import subprocess
from pathlib import Path
from typing import Any

__all__ = ["PACKAGES", "SOLVER_PACKAGES", "environment", "environment_differences", "flatten"]

SOLVER_PACKAGES = (
    "highspy", "clarabel", "osqp", "ecos", "scs", "qoco", "daqp", "proxsuite", "piqp",
    "quadprog",
)
"""The solvers a sweep can time (directly or through qpsolvers and cvxpy)."""

PACKAGES = (
    "gripbench", "numpy", "scipy", "pandas", "numba", "cvxpy", "qpsolvers", *SOLVER_PACKAGES,
    "matplotlib", "tqdm", "pyarrow",
)
"""Packages whose versions are recorded (numba compiles the fast paths' kernels)."""


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _git_commit() -> str | None:
    here = Path(__file__).resolve().parent
    try:
        res = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True,
                             text=True, timeout=5, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return res.stdout.strip() or None if res.returncode == 0 else None


def environment() -> dict[str, Any]:
    """Return the date, CPU, platform, Python, package versions, commit and load averages.

    The git commit when there is one; the load averages as :func:`os.getloadavg` gives
    them (other work on the machine inflates every time).
    """
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return {
        "date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC"),
        "cpu": f"{_cpu()} ({os.cpu_count()} cores)",
        "platform": platform.platform(),
        "python": platform.python_version(),
        "versions": versions,
        "git_commit": _git_commit(),
        "load_average": _load_average(),
    }


def _load_average() -> str | None:
    """Return the 1, 5 and 15 minute load averages as text (None where unknown)."""
    try:
        return ", ".join(f"{v:.2f}" for v in os.getloadavg())
    except (AttributeError, OSError):
        return None


def flatten(env: dict[str, Any]) -> dict[str, str]:
    """One level: the machine's keys, then each package's version under its name."""
    flat = {k: str(v) for k, v in env.items() if k != "versions"}
    versions = env.get("versions")
    if isinstance(versions, dict):
        flat.update({k: str(v) for k, v in versions.items()})
    return flat


def environment_differences(a: dict[str, Any], b: dict[str, Any]) -> list[tuple[str, str, str]]:
    """Return the ``(key, value in a, value in b)`` that differ, the date and load left out."""
    fa, fb = flatten(a), flatten(b)
    return [(k, fa.get(k, "-"), fb.get(k, "-")) for k in dict.fromkeys([*fa, *fb])
            if k not in ("date", "load_average") and fa.get(k, "-") != fb.get(k, "-")]
