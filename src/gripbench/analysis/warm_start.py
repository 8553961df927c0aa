"""A KKT point of the sensitivity's program from the backend's own forces, without a re-solve.

The backends do not hand back their multipliers, but the forces they return fix the
program's primal point ``x`` (where the forces determine it: the exact cones and the
linearized cones' facets; not the LP's edge coefficients, which are not unique) and its
slack ``s = b - A x``. Complementarity then says where the multipliers ``z`` can be
non-zero: nowhere on a cone whose slack is strictly inside it, along the one direction
``(s_0, -s_1)`` on a second-order cone whose slack is on its boundary, anywhere on a cone at
its apex and on the equalities. Stationarity ``P x + q + A' z = 0`` in those few unknowns is
one small least-squares problem. The point ``(x, z - s)`` is then polished by the Newton
steps of :func:`~.conic_ift.polish`; only a polish that reaches
round-off at a strictly complementary point is kept (where the multipliers are not unique
the least-squares ones may sit on a face of their set, a kink the interior-point re-solve's
central multipliers avoid, so such a point is left to the re-solve). ``F(x, v) = 0`` to
round-off with ``z = Pi(v)`` in the dual cone and ``s = z - v`` in the cone is an exact
primal-dual optimum, certified, whatever its start.
Anything else (a loose backend answer, a misread complementarity near a kink) returns None
and the caller re-solves.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.linalg import lstsq

from gripbench.analysis.conic_ift import ROUNDOFF, ConicSolution, KKTPoint, polish

__all__ = ["ACCEPT", "SLACK_TOL", "point_from_forces"]

SLACK_TOL = 1e-6
"""Relative distance from a cone's boundary below which a slack counts as on it."""
ACCEPT = 100.0
"""The polish must end within this many times :data:`~.conic_ift.ROUNDOFF`."""


def _dual_basis(cones: list[tuple[str, int]], s: np.ndarray, scale: float) -> np.ndarray:
    """Columns spanning the multipliers complementarity allows, (rows, k)."""
    rows = len(s)
    cols: list[np.ndarray] = []
    row = 0
    tol = SLACK_TOL * scale
    for kind, size in cones:
        blk = s[row: row + size]
        idx: list[int]
        if kind == "zero":
            idx = list(range(row, row + size))
        elif kind == "nonneg":
            idx = [row + int(j) for j in np.flatnonzero(blk <= tol)]
        else:
            r = float(np.linalg.norm(blk[1:]))
            if blk[0] - r > tol:  # strictly inside: no multiplier
                idx = []
            elif abs(blk[0]) <= tol and r <= tol:  # the apex: any dual direction
                idx = list(range(row, row + size))
            else:  # the boundary: z along (s_0, -s_1)
                col = np.zeros(rows)
                col[row] = blk[0]
                col[row + 1: row + size] = -blk[1:]
                cols.append(col / max(float(np.linalg.norm(col)), 1e-300))
                idx = []
        for j in idx:
            col = np.zeros(rows)
            col[j] = 1.0
            cols.append(col)
        row += size
    return np.column_stack(cols) if cols else np.zeros((rows, 0))


def point_from_forces(model: Any, forces_unit: np.ndarray
                      ) -> tuple[ConicSolution, KKTPoint] | None:
    """Return the polished KKT point started from the backend's forces, or None.

    Parameters
    ----------
    model : SensitivityModel
        With its wrench already set (``model.set_wrench``).
    forces_unit : ndarray (m, 4)
        The backend's verified forces in the wrench's unit.

    Returns
    -------
    (ConicSolution, KKTPoint) or None
        None where the forces do not fix the program's variables (the LPs' edges) or the
        polish does not reach round-off.
    """
    if model.form == "edges":
        return None
    prog = model.program
    F = model.force_map.reshape(-1, model.n)
    cols = model.n_forces_vars
    x = np.zeros(model.n)
    Fc = F[:, :cols]
    weight = np.einsum("ij,ij->j", Fc, Fc)  # each variable is one scaled force component
    x[:cols] = (Fc.T @ forces_unit.reshape(-1)) / np.where(weight > 0, weight, 1.0)
    if model.n > cols:  # max_normal's bound t on every normal force
        x[cols:] = float(forces_unit[:, 0].max())
    s = prog.b - prog.A @ x
    scale = max(1.0, float(np.abs(s).max(initial=0.0)))
    basis = _dual_basis(prog.cones, s, scale)
    grad = prog.P @ x + prog.q
    # QR with column pivoting (gelsy): numpy's SVD-based lstsq stalls on the BLAS threads
    coef = lstsq(prog.A.T @ basis, -grad, lapack_driver="gelsy", check_finite=False)[0]
    z = basis @ coef
    sol = ConicSolution(x, s, z, float(0.5 * x @ prog.P @ x + prog.q @ x), "Warm", 0)
    residual, point = polish(prog, sol, steps=4)
    v = sol.z - sol.s
    if point.kinks or not residual <= ACCEPT * ROUNDOFF * max(1.0,
                                                               float(np.abs(v).max(initial=0.0))):
        return None
    sol.status = "Solved"
    return sol, point
