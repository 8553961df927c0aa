"""Group 1 of the hostile-input review: the polar LP's recovery on an empty active face.

scipy's NNLS aborts the interpreter (``free(): double free``) when handed a matrix with no
columns, so these cases run in a fresh interpreter: a crash shows as a negative return
code, not as a failed assertion inside this process.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

_SCRIPT = textwrap.dedent(
    """
    import numpy as np, gripbench as gb
    s3 = np.sqrt(3); m = gb.SoftFinger(0.2, 0.4)
    g = gb.Grasp([gb.Contact((16, 0, 105), (-1, 0, 0), (0, 0, 1), model=m),
                  gb.Contact((-8, -8 * s3, 105), (0.5, s3 / 2, 0), (0, 0, 1), model=m),
                  gb.Contact((-8, 8 * s3, 105), (0.5, -s3 / 2, 0), (0, 0, 1), model=m)])
    w = np.array({wrench})
    sol = gb.solve(g, w, "polar_lp", **{options})
    ref = gb.solve(g, w, "primal_lp")
    print(sol.found, repr(sol.total_normal_force), repr(ref.total_normal_force))
    """
)

CASES = [
    ("[0.0] * 6", {"recovery": "nnls"}),
    ("[0.0] * 6", {}),
    ("[0.0] * 6", {"recovery": "pinv"}),
    ("1e-14 * np.array([0.1, 0, -0.98, 0, -0.65, 0])", {}),
    ("1e-14 * np.array([0.1, 0, -0.98, 0, -0.65, 0])", {"recovery": "nnls"}),
]


@pytest.mark.parametrize(("wrench", "options"), CASES)
def test_empty_face_recovery_returns_instead_of_aborting(wrench, options):
    script = _SCRIPT.format(wrench=wrench, options=options)
    proc = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    found, total, ref = proc.stdout.splitlines()[-1].split()
    assert found == "True"
    # the primal LP is an independent HiGHS model of the same optimum
    assert float(total) == pytest.approx(float(ref), rel=1e-6, abs=1e-300)
