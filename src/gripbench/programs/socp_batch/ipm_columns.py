"""The columns of one output row of the compiled interior-point kernels (no numba here).

:func:`.ipm_kernel.hsde_kernel` writes one row per wrench, :func:`.ipm_single.solve_packed`
one row: the code (0 optimal, 1 unbalanceable, 2 failed), the Newton steps, the objective,
the relative primal and dual residuals, the gap (the Farkas ratio of an unbalanceable
wrench), and from :data:`OUT_U` on the variables of :class:`.conic_form.ConeSplit`: the
cones (q, d) row-major, then the orthant entries (p).
"""

from __future__ import annotations

__all__ = ["OUT_CODE", "OUT_DRES", "OUT_GAP", "OUT_ITER", "OUT_OBJ", "OUT_PRES", "OUT_U"]

OUT_CODE, OUT_ITER, OUT_OBJ, OUT_PRES, OUT_DRES, OUT_GAP, OUT_U = range(7)
