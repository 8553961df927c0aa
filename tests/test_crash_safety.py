"""What would stop the interpreter, run in a fresh one: a native abort, a Ctrl-C inside a solver.

scipy's NNLS aborts the interpreter (``free(): double free``) when handed a matrix with no
columns, as the polar LP's recovery did on an empty active face: a crash shows as a negative
return code, not as a failed assertion inside this process. OSQP installs its own SIGINT
handler while it iterates: a Ctrl-C during a solve must still stop the process.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time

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


@pytest.mark.slow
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


_QP_LOOP = """
import signal, sys, time
signal.signal(signal.SIGINT, signal.default_int_handler)  # not inherited as ignored
import numpy as np
import gripbench as gb
rng = np.random.default_rng(3)
pos = rng.normal(size=(40, 3))
pos /= np.linalg.norm(pos, axis=1, keepdims=True)
prob = gb.compile(gb.Grasp.from_arrays(pos, -pos, gb.SoftFinger(0.3, 0.05)), "qp", "qpsolvers",
                  solver="osqp", J=32)
w = rng.normal(size=(50, 6))
try:
    prob.solve(w[0])
    print("started", flush=True)
    end, k = time.monotonic() + 120.0, 0
    while time.monotonic() < end:
        prob.solve(w[k % len(w)])
        k += 1
    print("finished", flush=True)
except KeyboardInterrupt:
    sys.exit(130)
"""


@pytest.mark.slow
def test_ctrl_c_during_an_osqp_solve_stops_the_process():
    # OSQP installs its own SIGINT handler while it iterates; most of this loop's time is
    # inside OSQP, so without passing the interrupt on the loop would run to its end.
    # A Ctrl-C landing in the instant after OSQP's last check of its flag and before it
    # restores the handler is consumed by OSQP itself (a race inside OSQP: it returns
    # "solved"; seen once in three whole-suite runs): a second Ctrl-C then stops the loop.
    # Without passing the interrupt on, both are lost (the loop runs its 120 s).
    proc = subprocess.Popen([sys.executable, "-c", _QP_LOOP], stdout=subprocess.PIPE,
                            text=True)
    try:
        assert proc.stdout.readline().strip() == "started"
        time.sleep(1.0)
        proc.send_signal(signal.SIGINT)
        try:
            out, _ = proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            proc.send_signal(signal.SIGINT)
            out, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130
    assert "finished" not in out
