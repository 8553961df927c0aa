"""The degenerate-face study: the paper's step 4 on a face of more than six wrenches.

On :func:`square_grasp` the polar LP's supporting face holds more than six primitive
wrenches, so the paper's ``lambda_1 = -pinv(W_1) w_ext`` is the minimum-norm solution, not a
non-negative one. Table ``degenerate_face``: the pinv recovery beside gripbench's default
(``auto``) and NNLS. Section: :mod:`gripbench.report.sections.degenerate`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from gripbench.model.contact_models import SoftFinger
from gripbench.model.grasp import Grasp
from gripbench.programs import compile as compile_problem

__all__ = ["config", "run", "square_grasp"]


def config(quick: bool) -> dict[str, Any]:
    """Return the study's settings (the same quick or not: one wrench)."""
    return {"mu": 0.5, "mu_s": 0.2, "J": 8, "K": 1, "w_ext": [-1.0, -1.0, 0.0, 0.0, 0.0, -1.0]}


def square_grasp(mu: float = 0.5, mu_s: float = 0.2) -> Grasp:
    """Four soft-linear contacts at 90 degrees on the unit circle (z = 0), normals inward.

    Its supporting faces hold more than six primitive wrenches (the grasp is symmetric).
    """
    ang = np.arange(4) * np.pi / 2
    pos = np.column_stack([np.cos(ang), np.sin(ang), np.zeros(4)])
    return Grasp.from_arrays(pos, -pos, SoftFinger(mu, mu_s), tangents=[(0, 0, 1)] * 4)


def run(config: dict[str, Any], out: Path) -> dict[str, pd.DataFrame]:
    """Compare the paper's pinv recovery with gripbench's default and NNLS on the square grasp."""
    grasp = square_grasp(config["mu"], config["mu_s"])
    w_ext = np.asarray(config["w_ext"], dtype=float)
    J, K = config["J"], config["K"]
    primal = compile_problem(grasp, "primal_lp", J=J, K=K).solve(w_ext)
    rows = []
    for recovery in ("pinv", "auto", "nnls"):
        sol = compile_problem(grasp, "polar_lp", J=J, K=K, recovery=recovery).solve(w_ext)
        forces = sol.forces if sol.found else sol.extras.get("rejected_forces")
        coef = sol.coefficients if sol.found else sol.extras.get("rejected_coefficients")
        face = sol.extras.get("face_size")
        rows.append({
            "recovery": recovery,
            "used": sol.extras.get("recovery", recovery),
            "face_size": face,
            "face_rank": _face_rank(grasp, J, K, w_ext),
            "found": bool(sol.found),
            "status": sol.status.value,
            "min_coefficient": float(np.min(coef)) if coef is not None else np.nan,
            "min_normal_force": float(np.min(forces[:, 0])) if forces is not None else np.nan,
            "total_normal_force": float(forces[:, 0].sum()) if forces is not None else np.nan,
            "primal_optimum": float(primal.total_normal_force),
            "residual": float(sol.residual),
        })
    return {"degenerate_face": pd.DataFrame(rows)}


def _face_rank(grasp: Grasp, J: int, K: int, w_ext: np.ndarray) -> int:
    """Rank of the supporting face's primitive wrenches (at most 6)."""
    from gripbench.programs.lp.recovery import active_face

    lin = grasp.linearize(J, K)
    problem = compile_problem(grasp, "polar_lp", J=J, K=K)
    problem.solve(w_ext)
    u = problem.lp.primal()  # type: ignore[attr-defined]  # the polar LP's kept HiGHS model
    face = active_face(lin.W, u, problem.tolerances.active)
    return int(np.linalg.matrix_rank(lin.W[:, face]))
